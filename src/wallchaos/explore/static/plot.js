// wallchaos explorer: a small 2-D plotting layer. Every figure draws through a painter, so
// the same drawing code fills the canvas on screen and writes the SVG that is saved.
"use strict";

class CanvasPainter {
  constructor(canvas) {
    this.canvas = canvas;
    this.ctx = canvas.getContext("2d");
    this.w = canvas.width;
    this.h = canvas.height;
  }
  clear(color) { const c = this.ctx; c.fillStyle = color || "#fff"; c.fillRect(0, 0, this.w, this.h); }
  clip(x, y, w, h) { const c = this.ctx; c.save(); c.beginPath(); c.rect(x, y, w, h); c.clip(); }
  unclip() { this.ctx.restore(); }
  path(pts, o) {
    if (pts.length < 2) return;
    const c = this.ctx;
    c.beginPath();
    c.moveTo(pts[0][0], pts[0][1]);
    for (let i = 1; i < pts.length; i++) {
      if (pts[i] === null) { i++; if (i < pts.length) c.moveTo(pts[i][0], pts[i][1]); continue; }
      c.lineTo(pts[i][0], pts[i][1]);
    }
    if (o.close) c.closePath();
    if (o.fill) { c.fillStyle = o.fill; c.fill(); }
    if (o.stroke) { c.strokeStyle = o.stroke; c.lineWidth = o.width || 1; c.setLineDash(o.dash || []); c.stroke(); c.setLineDash([]); }
  }
  dots(xs, ys, color, size) {
    const c = this.ctx, s = size || 1.5, h = s / 2;
    c.fillStyle = color;
    for (let i = 0; i < xs.length; i++) c.fillRect(xs[i] - h, ys[i] - h, s, s);
  }
  circle(x, y, r, o) {
    const c = this.ctx;
    c.beginPath(); c.arc(x, y, r, 0, 2 * Math.PI);
    if (o.fill) { c.fillStyle = o.fill; c.fill(); }
    if (o.stroke) { c.strokeStyle = o.stroke; c.lineWidth = o.width || 1; c.stroke(); }
  }
  text(x, y, s, o) {
    const c = this.ctx;
    c.fillStyle = o.color || "#1d2430";
    c.font = `${o.size || 11}px system-ui, "DejaVu Sans", sans-serif`;
    c.textAlign = o.align || "left";
    c.textBaseline = o.base || "alphabetic";
    c.fillText(s, x, y);
  }
}

const esc = (s) => String(s).replace(/&/g, "&amp;").replace(/</g, "&lt;").replace(/>/g, "&gt;");
const f2 = (v) => (Math.round(v * 100) / 100).toString();

class SvgPainter {
  constructor(w, h) { this.w = w; this.h = h; this.parts = []; this.clips = 0; }
  clear(color) { this.parts.push(`<rect width="${this.w}" height="${this.h}" fill="${color || "#fff"}"/>`); }
  clip(x, y, w, h) {
    const id = `clip${this.clips++}`;
    this.parts.push(`<clipPath id="${id}"><rect x="${f2(x)}" y="${f2(y)}" width="${f2(w)}" height="${f2(h)}"/></clipPath><g clip-path="url(#${id})">`);
  }
  unclip() { this.parts.push("</g>"); }
  path(pts, o) {
    if (pts.length < 2) return;
    let d = `M${f2(pts[0][0])} ${f2(pts[0][1])}`;
    for (let i = 1; i < pts.length; i++) {
      if (pts[i] === null) { i++; if (i < pts.length) d += `M${f2(pts[i][0])} ${f2(pts[i][1])}`; continue; }
      d += `L${f2(pts[i][0])} ${f2(pts[i][1])}`;
    }
    if (o.close) d += "Z";
    const dash = o.dash ? ` stroke-dasharray="${o.dash.join(" ")}"` : "";
    this.parts.push(`<path d="${d}" fill="${o.fill || "none"}" stroke="${o.stroke || "none"}" stroke-width="${o.width || 1}"${dash}/>`);
  }
  dots(xs, ys, color, size) {
    // One path of small squares: a diagram's 10^5 points stay one element.
    const s = size || 1.5, h = s / 2;
    let d = "";
    for (let i = 0; i < xs.length; i++) d += `M${f2(xs[i] - h)} ${f2(ys[i] - h)}h${s}v${s}h-${s}z`;
    if (d) this.parts.push(`<path d="${d}" fill="${color}"/>`);
  }
  circle(x, y, r, o) {
    this.parts.push(`<circle cx="${f2(x)}" cy="${f2(y)}" r="${r}" fill="${o.fill || "none"}" stroke="${o.stroke || "none"}" stroke-width="${o.width || 1}"/>`);
  }
  text(x, y, s, o) {
    const anchor = { left: "start", center: "middle", right: "end" }[o.align || "left"];
    const base = { top: "hanging", middle: "central", alphabetic: "auto", bottom: "text-after-edge" }[o.base || "alphabetic"];
    this.parts.push(`<text x="${f2(x)}" y="${f2(y)}" font-family="DejaVu Sans, sans-serif" font-size="${o.size || 11}" fill="${o.color || "#1d2430"}" text-anchor="${anchor}" dominant-baseline="${base}">${esc(s)}</text>`);
  }
  toString() {
    return `<svg xmlns="http://www.w3.org/2000/svg" width="${this.w}" height="${this.h}" viewBox="0 0 ${this.w} ${this.h}">\n${this.parts.join("\n")}\n</svg>\n`;
  }
}

function niceTicks(lo, hi, n) {
  const span = hi - lo;
  if (!(span > 0)) return [lo];
  const raw = span / (n || 5), mag = Math.pow(10, Math.floor(Math.log10(raw)));
  const step = [1, 2, 2.5, 5, 10].map((m) => m * mag).find((s) => s >= raw) || raw;
  const out = [];
  for (let v = Math.ceil(lo / step) * step; v <= hi + step * 1e-9; v += step) out.push(Math.abs(v) < step * 1e-9 ? 0 : v);
  return out;
}

function fmtTick(v) {
  const a = Math.abs(v);
  if (a !== 0 && (a < 1e-3 || a >= 1e5)) return v.toExponential(1);
  return String(Math.round(v * 1e6) / 1e6);
}

// Axes: a data rectangle [x0, x1] × [y0, y1] mapped into the painter, with ticks and labels.
class Axes {
  constructor(p, xlim, ylim, o) {
    o = o || {};
    this.p = p;
    this.m = Object.assign({ l: 46, r: 10, t: 20, b: 30 }, o.margin || {});
    this.xlim = xlim; this.ylim = ylim;
    this.pw = p.w - this.m.l - this.m.r; this.ph = p.h - this.m.t - this.m.b;
    if (o.equal) {
      // Same scale on both axes (the robot's plane): widen the shorter range.
      const sx = this.pw / (xlim[1] - xlim[0]), sy = this.ph / (ylim[1] - ylim[0]), s = Math.min(sx, sy);
      const cx = (xlim[0] + xlim[1]) / 2, cy = (ylim[0] + ylim[1]) / 2;
      this.xlim = [cx - this.pw / s / 2, cx + this.pw / s / 2];
      this.ylim = [cy - this.ph / s / 2, cy + this.ph / s / 2];
    }
    this.xlabel = o.xlabel || ""; this.ylabel = o.ylabel || "";
  }
  // Draw inside the data rectangle only (a wall or a sector may reach past it).
  clip() { this.p.clip(this.m.l, this.m.t, this.pw, this.ph); }
  unclip() { this.p.unclip(); }
  sx(x) { return this.m.l + (x - this.xlim[0]) / (this.xlim[1] - this.xlim[0]) * this.pw; }
  sy(y) { return this.m.t + (this.ylim[1] - y) / (this.ylim[1] - this.ylim[0]) * this.ph; }
  ix(px) { return this.xlim[0] + (px - this.m.l) / this.pw * (this.xlim[1] - this.xlim[0]); }
  iy(py) { return this.ylim[1] - (py - this.m.t) / this.ph * (this.ylim[1] - this.ylim[0]); }
  frame() {
    const p = this.p, L = this.m.l, T = this.m.t, R = L + this.pw, B = T + this.ph;
    for (const v of niceTicks(this.xlim[0], this.xlim[1], Math.max(3, this.pw / 90))) {
      const x = this.sx(v);
      p.path([[x, T], [x, B]], { stroke: "#eef0f4" });
      p.path([[x, B], [x, B + 4]], { stroke: "#555" });
      p.text(x, B + 6, fmtTick(v), { align: "center", base: "top", size: 10 });
    }
    for (const v of niceTicks(this.ylim[0], this.ylim[1], Math.max(3, this.ph / 50))) {
      const y = this.sy(v);
      p.path([[L, y], [R, y]], { stroke: "#eef0f4" });
      p.path([[L - 4, y], [L, y]], { stroke: "#555" });
      p.text(L - 6, y, fmtTick(v), { align: "right", base: "middle", size: 10 });
    }
    p.path([[L, T], [R, T], [R, B], [L, B]], { stroke: "#7a8291", close: true });
    if (this.xlabel) p.text(L + this.pw / 2, p.h - 3, this.xlabel, { align: "center", size: 11 });
    if (this.ylabel) p.text(L - 6, T - 6, this.ylabel, { align: "right", size: 11 });
  }
  line(xs, ys, o) {
    const pts = [];
    for (let i = 0; i < xs.length; i++) {
      if (xs[i] === null || ys[i] === null) { if (pts.length && pts[pts.length - 1] !== null) pts.push(null); continue; }
      pts.push([this.sx(xs[i]), this.sy(ys[i])]);
    }
    this.p.path(pts, o);
  }
  dots(xs, ys, color, size) {
    const px = [], py = [];
    for (let i = 0; i < xs.length; i++) {
      if (xs[i] === null || ys[i] === null) continue;
      const a = this.sx(xs[i]), b = this.sy(ys[i]);
      if (a >= this.m.l && a <= this.m.l + this.pw && b >= this.m.t && b <= this.m.t + this.ph) { px.push(a); py.push(b); }
    }
    this.p.dots(px, py, color, size);
  }
}

function extent(arrays, pad) {
  let lo = Infinity, hi = -Infinity;
  for (const a of arrays) for (const v of a) if (v !== null && isFinite(v)) { if (v < lo) lo = v; if (v > hi) hi = v; }
  if (!isFinite(lo)) return [-1, 1];
  if (hi - lo < 1e-9) { lo -= 0.5; hi += 0.5; }
  const d = (hi - lo) * (pad === undefined ? 0.05 : pad);
  return [lo - d, hi + d];
}

window.WCPlot = { CanvasPainter, SvgPainter, Axes, extent, niceTicks };
