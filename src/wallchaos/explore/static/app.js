// wallchaos explorer: the page. It owns no numbers: every run and diagram comes from the
// server, which validates each field with the same code as the command line.
"use strict";
(function () {
  const { CanvasPainter, SvgPainter, Axes, extent } = window.WCPlot;
  const $ = (id) => document.getElementById(id);
  const COLORS = ["#1f5fbf", "#d1495b", "#2a9d8f", "#e9a03b", "#6c4ab6", "#3d8c40", "#c2588f", "#6b7a8f", "#8c564b"];

  const S = {
    fields: {}, diagramFields: [], limits: {}, client: clientId(),
    run: null, frame: 0, playing: true,
    runErrors: {}, diagramErrors: {},
    diagram: { phis: [], y0: [], columns: [], ylim: null, state: "idle", value: "y" },
    sent: { run: null, diagram: null }, aborts: { run: null, diagram: null },
    timings: { page: performance.timeOrigin },
  };
  window.wcState = S;
  window.wcTimings = S.timings;

  function clientId() {
    let id = sessionStorage.getItem("wallchaos-client");
    if (!id) {
      id = Array.from(crypto.getRandomValues(new Uint8Array(12)), (b) => b.toString(16).padStart(2, "0")).join("");
      sessionStorage.setItem("wallchaos-client", id);
    }
    return id;
  }

  // --- the form, the URL ------------------------------------------------------------------

  function input(name) { return $("f-" + name); }

  function values() {
    const out = {};
    for (const name of Object.keys(S.fields)) {
      const el = input(name);
      if (el) out[name] = el.value.trim();
    }
    return out;
  }

  function query(names) {
    const v = values(), q = new URLSearchParams();
    for (const name of names) if (v[name] !== "" && v[name] !== undefined) q.set(name, v[name]);
    q.set("client", S.client);
    return q.toString();
  }

  function runFields() { return Object.keys(S.fields).filter((k) => !k.startsWith("phi_") && k !== "value" && k !== "diagram_t_max"); }

  function writeUrl() {
    // The view is the URL: only what differs from the defaults, so links stay short.
    const v = values(), q = new URLSearchParams();
    for (const [name, def] of Object.entries(S.fields)) if (v[name] !== undefined && v[name] !== def && v[name] !== "") q.set(name, v[name]);
    const url = location.pathname + (q.toString() ? "?" + q.toString() : "");
    history.replaceState(null, "", url);
    $("share").href = url;
    for (const a of document.querySelectorAll(".downloads a")) {
      const names = a.dataset.name === "diagram" ? S.diagramFields : runFields();
      a.href = `/api/download/${a.dataset.name}.${a.dataset.suffix}?${query(names)}`;
      a.setAttribute("download", `wallchaos-${a.dataset.name}.${a.dataset.suffix}`);
    }
  }

  function setField(name, value) { input(name).value = value; }

  function showErrors() {
    const all = Object.assign({}, S.diagramErrors, S.runErrors);
    for (const el of document.querySelectorAll(".err")) el.textContent = "";
    for (const el of document.querySelectorAll(".invalid")) el.classList.remove("invalid");
    for (const [field, msg] of Object.entries(all)) {
      const box = $("err-" + field) || $("err-request");
      box.textContent = msg;
      if (input(field)) input(field).classList.add("invalid");
    }
    const n = Object.keys(all).length;
    if (n) status(`${n} field${n > 1 ? "s" : ""} refused: see the message beside ${n > 1 ? "each" : "it"}`, "bad");
  }

  function status(text, kind) {
    const el = $("status");
    el.textContent = text;
    el.className = "status " + (kind || "");
  }

  function wallClass() {
    const w = input("wall").value;
    const form = $("controls");
    form.classList.toggle("wall-custom", w === "custom");
    form.classList.toggle("wall-sine", w === "sine");
  }

  // --- the run ----------------------------------------------------------------------------

  async function requestRun() {
    const q = query(runFields());
    if (q === S.sent.run) return;
    S.sent.run = q;
    if (S.aborts.run) S.aborts.run.abort();
    const ctl = new AbortController();
    S.aborts.run = ctl;
    status("computing the run…", "busy");
    let res, body;
    try {
      res = await fetch("/api/run?" + q, { signal: ctl.signal });
      body = await res.json();
    } catch (e) {
      if (e.name !== "AbortError") status("the server did not answer: " + e.message, "bad");
      return;
    }
    if (ctl !== S.aborts.run) return;
    if (res.status === 409) return;
    if (!res.ok) { S.runErrors = body.errors || { request: "error " + res.status }; showErrors(); return; }
    S.runErrors = {};
    showErrors();
    S.run = body;
    S.frame = 0;
    const p = body.params;
    $("phi-slider").value = Math.max(1, Math.round(p.phi / Math.PI * 1024));
    $("phi-value").textContent = `Φ = ${p.phi.toFixed(6)} rad = ${p.phi_text}`;
    drawRunPanels();
    measures();
    if (!S.timings.firstPicture) S.timings.firstPicture = performance.now();
    status(`run ready in ${(body.seconds * 1000).toFixed(0)} ms` + diagramNote());
  }

  function num(v, digits) { return v === null || v === undefined ? "—" : v.toFixed(digits); }

  function measures() {
    const r = S.run, reg = r.regime, ly = r.lyapunov;
    let regime = reg.name;
    if (reg.period > 1) regime += ` (period ${reg.period})`;
    else if (reg.zero_one !== null) regime += ` (0–1 test K = ${reg.zero_one.toFixed(2)})`;
    $("m-regime").textContent = regime;
    $("m-lyap-transverse").textContent = ly.error ? "—" : num(ly.transverse, 5);
    $("m-lyap-flow").textContent = ly.error ? "—" : num(ly.flow, 5);
    $("m-lyap-map").textContent = ly.error ? "—" : num(ly.map, 5);
    $("m-crossings").textContent = `${reg.n_forward} forward, ${reg.n_backward} backward (after the transient)`;
    $("m-run").textContent = `T = ${r.params.t_max.toFixed(0)} (${r.params.steps} RK4 steps), Φ = ${r.params.phi_text}`;
    $("m-note").textContent = ly.error ? ly.error : (r.cobweb.error || "");
  }

  // --- figures ----------------------------------------------------------------------------

  function wallPoints(xlo, xhi) {
    const v = S.run.wall.vertices, lam = S.run.wall.period, out = [];
    const k0 = Math.floor((xlo - v[v.length - 1][0]) / lam), k1 = Math.ceil((xhi - v[0][0]) / lam);
    for (let k = k0; k <= k1; k++) for (let i = 0; i < v.length - 1; i++) out.push([v[i][0] + k * lam, v[i][1]]);
    out.push([v[v.length - 1][0] + k1 * lam, v[v.length - 1][1]]);
    return out;
  }

  function wallLine(ax, xlo, xhi) {
    const pts = wallPoints(xlo, xhi);
    ax.line(pts.map((p) => p[0]), pts.map((p) => p[1]), { stroke: "#1d2430", width: 2 });
  }

  function legend(p, ax, items) {
    // In the top margin, so that it never hides data.
    let x = ax.m.l;
    for (const [label, color] of items) {
      p.circle(x + 4, 10, 3.5, { fill: color });
      p.text(x + 11, 14, label, { color: "#1d2430", size: 10 });
      x += 18 + 6.2 * label.length;
    }
  }

  const FIGURES = {
    robot(p) {
      p.clear();
      if (!S.run) return;
      const tr = S.run.trajectory, i = Math.min(S.frame, tr.x.length - 1), prm = S.run.params, lam = S.run.wall.period;
      const x = tr.x[i], y = tr.y[i], th = tr.theta[i];
      const wy = S.run.wall.vertices.map((v) => v[1]);
      // Tall enough for the whole sensor sector below the robot (the wall is above it).
      const ylo = Math.min(Math.min(...wy) - prm.R, y - prm.R - 0.2), yhi = Math.max(Math.max(...wy) + 1, y + 1.5);
      const ax = new Axes(p, [x - 1.5 * lam, x + 1.5 * lam], [ylo, yhi], { equal: true, xlabel: "x", ylabel: "y" });
      S.robotAxes = ax;
      ax.frame();
      ax.clip();
      wallLine(ax, ax.xlim[0], ax.xlim[1]);
      const a = i > 800 ? i - 800 : 0;
      ax.line(tr.x.slice(a, i + 1), tr.y.slice(a, i + 1), { stroke: "#8fb0e0", width: 1.2 });
      // The field of view: the sector of half angle Φ and radius R around the heading.
      const sector = [[ax.sx(x), ax.sy(y)]];
      for (let k = 0; k <= 48; k++) {
        const t = th - prm.phi + 2 * prm.phi * k / 48;
        sector.push([ax.sx(x + prm.R * Math.cos(t)), ax.sy(y + prm.R * Math.sin(t))]);
      }
      p.path(sector, { fill: "rgba(255,200,87,0.28)", stroke: "#e0a526", close: true });
      if (tr.sx[i] !== null) {
        p.path([[ax.sx(x), ax.sy(y)], [ax.sx(tr.sx[i]), ax.sy(tr.sy[i])]], { stroke: "#d1495b", width: 1, dash: [4, 3] });
        p.circle(ax.sx(tr.sx[i]), ax.sy(tr.sy[i]), 4, { fill: "#d1495b" });
      }
      const c = Math.cos(th), s = Math.sin(th), L = 0.45, W = 0.25;
      p.path([[ax.sx(x + L * c), ax.sy(y + L * s)], [ax.sx(x - L * c - W * s), ax.sy(y - L * s + W * c)],
              [ax.sx(x - L * c + W * s), ax.sy(y - L * s - W * c)]], { fill: "#1f5fbf", close: true });
      ax.unclip();
      $("robot-time").textContent = `t = ${tr.t[i].toFixed(1)}, s = ${tr.s[i] === null ? "—" : tr.s[i].toFixed(3)}`;
    },
    path(p) {
      p.clear();
      if (!S.run) return;
      const tr = S.run.trajectory, lam = S.run.wall.period, v0 = S.run.wall.vertices[0][0];
      const xs = [], ys = [];
      let prev = null;
      for (let i = 0; i < tr.x.length; i++) {
        const m = tr.x[i] - v0 - Math.floor((tr.x[i] - v0) / lam) * lam + v0;
        if (prev !== null && Math.abs(m - prev) > lam / 2) { xs.push(null); ys.push(null); }
        xs.push(m); ys.push(tr.y[i]); prev = m;
      }
      const wy = S.run.wall.vertices.map((v) => v[1]);
      const ax = new Axes(p, [v0, v0 + lam], extent([ys, wy]), { xlabel: "x mod λ", ylabel: "y" });
      ax.frame();
      const wv = S.run.wall.vertices;
      ax.line(wv.map((v) => v[0]), wv.map((v) => v[1]), { stroke: "#1d2430", width: 2 });
      ax.line(xs, ys, { stroke: "#1f5fbf", width: 1 });
    },
    section(p) {
      p.clear();
      if (!S.run) return;
      const sec = S.run.section, groups = { 1: [[], []], "-1": [[], []] }, early = [[], []];
      const count = { 1: 0, "-1": 0 }, total = { 1: 0, "-1": 0 };
      for (const d of sec.direction) total[d]++;
      for (let i = 0; i < sec.y.length; i++) {
        const d = sec.direction[i];
        const g = count[d]++ < Math.ceil(sec.transient * total[d] - 1e-9) ? early : groups[d];
        g[0].push(sec.y[i]); g[1].push(sec.theta[i]);
      }
      // Scaled to the kept points (the attractor); transient points outside it are clipped.
      const keptY = groups[1][0].concat(groups[-1][0]), keptT = groups[1][1].concat(groups[-1][1]);
      const ax = new Axes(p, extent([keptY.length ? keptY : sec.y]), extent([keptT.length ? keptT : sec.theta]),
                          { xlabel: "y", ylabel: "θ", margin: { t: 22 } });
      ax.frame();
      ax.dots(early[0], early[1], "#c9ced6", 2);
      ax.dots(groups[1][0], groups[1][1], "#1f5fbf", 2.5);
      ax.dots(groups[-1][0], groups[-1][1], "#e9a03b", 2.5);
      legend(p, ax, [["forward", "#1f5fbf"], ["backward", "#e9a03b"], ["transient (first 30 %)", "#9aa2ad"]]);
    },
    cobweb(p) {
      p.clear();
      if (!S.run) return;
      const u = S.run.cobweb.u;
      const lim = extent([u]);
      const ax = new Axes(p, lim, lim, { xlabel: "yₙ", ylabel: "yₙ₊₁" });
      ax.frame();
      ax.line(lim, lim, { stroke: "#9aa2ad", dash: [4, 3] });
      const a = Math.max(0, u.length - 40), sx = [], sy = [];
      for (let i = a; i < u.length - 1; i++) { sx.push(u[i], u[i]); sy.push(i === a ? u[i] : u[i], u[i + 1]); sx.push(u[i + 1]); sy.push(u[i + 1]); }
      ax.line(sx, sy, { stroke: "#e9a03b", width: 1 });
      ax.dots(u.slice(0, -1), u.slice(1), "#1f5fbf", 3);
    },
    diagram(p) {
      p.clear();
      const D = S.diagram;
      if (!D.phis.length) return;
      const dphi = D.phis.length > 1 ? (D.phis[D.phis.length - 1] - D.phis[0]) / (D.phis.length - 1) : 0.01;
      // x in units of π, as the paper names every Φ.
      const ax = new Axes(p, [(D.phis[0] - dphi / 2) / Math.PI, (D.phis[D.phis.length - 1] + dphi / 2) / Math.PI], D.ylim || [-1, 1],
                          { xlabel: "Φ / π", ylabel: D.value === "y" ? "y" : "θ", margin: { l: 52, t: 22 } });
      S.diagramAxes = ax;
      ax.frame();
      for (let j = 0; j < D.y0.length; j++) {
        const xs = [], ys = [];
        for (const c of D.columns) for (const v of c.values[j]) { xs.push(c.phi / Math.PI); ys.push(v); }
        ax.dots(xs, ys, COLORS[j % COLORS.length], 1.3);
      }
      if (S.run) {
        const x = ax.sx(S.run.params.phi / Math.PI);
        if (x >= ax.m.l && x <= ax.m.l + ax.pw) p.path([[x, ax.m.t], [x, ax.m.t + ax.ph]], { stroke: "#d1495b", width: 1 });
      }
      if (S.drag) p.path([[S.drag.a, ax.m.t], [S.drag.b, ax.m.t], [S.drag.b, ax.m.t + ax.ph], [S.drag.a, ax.m.t + ax.ph]],
                         { fill: "rgba(31,95,191,0.12)", stroke: "#1f5fbf", close: true });
      legend(p, ax, D.y0.map((y0, j) => [`y0 = ${y0}`, COLORS[j % COLORS.length]]));
    },
  };

  function draw(name) { FIGURES[name](new CanvasPainter($(name))); }
  function drawRunPanels() { for (const n of ["robot", "path", "section", "cobweb", "diagram"]) draw(n); }

  function save(name, fmt) {
    const a = document.createElement("a");
    a.download = `wallchaos-${name}.${fmt}`;
    if (fmt === "svg") {
      const c = $(name), p = new SvgPainter(c.width, c.height);
      FIGURES[name](p);
      a.href = URL.createObjectURL(new Blob([p.toString()], { type: "image/svg+xml" }));
      a.click();
    } else {
      $(name).toBlob((b) => { a.href = URL.createObjectURL(b); a.click(); }, "image/png");
    }
  }

  // --- the diagram, streamed ----------------------------------------------------------------

  function diagramNote() {
    const D = S.diagram;
    if (D.state === "done") return ` · diagram ${D.phis.length} × ${D.y0.length} in ${D.seconds.toFixed(1)} s (first columns in ${(D.first / 1000).toFixed(2)} s)`;
    return "";
  }

  function progress() {
    const D = S.diagram, n = D.columns.length, total = D.phis.length || 1;
    $("diagram-bar").style.width = `${100 * n / total}%`;
    const text = { running: "computing", done: "complete", cancelled: "cancelled (the view changed)", idle: "" }[D.state];
    $("diagram-progress").textContent = `${text}: ${n} of ${total} Φ columns × ${D.y0.length} initial states` +
      (D.seconds ? ` · ${D.seconds.toFixed(1)} s` : "") + (D.first ? ` · first columns ${(D.first / 1000).toFixed(2)} s` : "");
  }

  async function requestDiagram() {
    const q = query(S.diagramFields);
    if (q === S.sent.diagram) return;
    S.sent.diagram = q;
    if (S.aborts.diagram) S.aborts.diagram.abort();   // closes the stream: the server stops computing it
    const ctl = new AbortController();
    S.aborts.diagram = ctl;
    const D = S.diagram, t0 = performance.now();
    let res;
    try {
      res = await fetch("/api/diagram?" + q, { signal: ctl.signal });
    } catch (e) {
      if (e.name !== "AbortError") status("the server did not answer: " + e.message, "bad");
      return;
    }
    if (!res.ok) {
      const body = await res.json();
      S.diagramErrors = body.errors || {};
      showErrors();
      return;
    }
    S.diagramErrors = {};
    showErrors();
    const reader = res.body.getReader(), dec = new TextDecoder();
    let buf = "";
    try {
      for (;;) {
        const { value, done } = await reader.read();
        if (done) break;
        buf += dec.decode(value, { stream: true });
        let nl;
        while ((nl = buf.indexOf("\n")) >= 0) {
          const msg = JSON.parse(buf.slice(0, nl));
          buf = buf.slice(nl + 1);
          if (ctl === S.aborts.diagram) onDiagram(msg, t0);
        }
      }
    } catch (e) {
      if (e.name !== "AbortError") status("the diagram stream broke: " + e.message, "bad");
    }
    function onDiagram(msg) {
      if (msg.type === "start") {
        Object.assign(D, { phis: msg.phi, y0: msg.y0, columns: [], ylim: null, state: "running", value: msg.value, seconds: 0, first: 0 });
      } else if (msg.type === "columns") {
        D.columns.push(...msg.columns);
        if (!D.first) { D.first = performance.now() - t0; S.timings.diagramFirstColumns = D.first; }
        D.seconds = (performance.now() - t0) / 1000;
        const all = [];
        for (const c of msg.columns) for (const v of c.values) all.push(v);
        const e = extent(all, 0.04);
        D.ylim = D.ylim ? [Math.min(D.ylim[0], e[0]), Math.max(D.ylim[1], e[1])] : e;
      } else if (msg.type === "done") {
        D.state = "done";
        D.seconds = (performance.now() - t0) / 1000;
        S.timings.diagramDone = performance.now() - t0;
        status("diagram complete" + diagramNote());
      } else if (msg.type === "cancelled") {
        D.state = "cancelled";
      } else if (msg.type === "error") {
        D.state = "idle";
        S.diagramErrors = msg.errors;
        showErrors();
      }
      progress();
      draw("diagram");
    }
  }

  function diagramMouse() {
    const c = $("diagram");
    const px = (e) => (e.clientX - c.getBoundingClientRect().left) * c.width / c.getBoundingClientRect().width;
    c.addEventListener("mousedown", (e) => { S.drag = { a: px(e), b: px(e) }; });
    c.addEventListener("mousemove", (e) => { if (S.drag) { S.drag.b = px(e); draw("diagram"); } });
    window.addEventListener("mouseup", (e) => {
      if (!S.drag) return;
      const d = S.drag, ax = S.diagramAxes;
      S.drag = null;
      if (!ax) return;
      if (Math.abs(d.b - d.a) < 5) {
        // A click: load the nearest computed column's Φ everywhere.
        const phi = ax.ix(d.a) * Math.PI, cols = S.diagram.columns;
        if (!cols.length) return;
        let best = cols[0];
        for (const col of cols) if (Math.abs(col.phi - phi) < Math.abs(best.phi - phi)) best = col;
        setField("phi", String(best.phi));
        changed();
      } else {
        const a = ax.ix(d.a) * Math.PI, b = ax.ix(d.b) * Math.PI;
        const lo = Math.max(1e-9, Math.min(a, b)), hi = Math.min(Math.PI, Math.max(a, b));
        setField("phi_min", lo.toPrecision(12));
        setField("phi_max", hi.toPrecision(12));
        changed();
      }
      draw("diagram");
    });
    $("zoom-reset").addEventListener("click", () => { setField("phi_min", ""); setField("phi_max", ""); changed(); });
    $("zoom-out").addEventListener("click", () => {
      const D = S.diagram;
      if (!D.phis.length) return;
      const lo = D.phis[0], hi = D.phis[D.phis.length - 1], w = hi - lo;
      const nlo = Math.max(Math.PI / 512, lo - w / 2), nhi = Math.min(Math.PI, hi + w / 2);
      if (nlo <= Math.PI / 512 && nhi >= Math.PI) { setField("phi_min", ""); setField("phi_max", ""); }
      else { setField("phi_min", nlo.toPrecision(12)); setField("phi_max", nhi.toPrecision(12)); }
      changed();
    });
  }

  // --- wiring ---------------------------------------------------------------------------------

  let timer = null;
  function changed() {
    wallClass();
    writeUrl();
    clearTimeout(timer);
    timer = setTimeout(() => { requestRun(); requestDiagram(); }, 250);
  }

  function animate() {
    if (S.run && S.playing) {
      S.frame = (S.frame + 2) % S.run.trajectory.x.length;
      draw("robot");
    }
    requestAnimationFrame(animate);
  }

  async function start() {
    const meta = await (await fetch("/api/fields")).json();
    S.fields = meta.fields; S.diagramFields = meta.diagram_fields; S.limits = meta.limits;
    const sel = input("wall");
    for (const w of meta.walls) { const o = document.createElement("option"); o.value = w; o.textContent = w; sel.appendChild(o); }
    const url = new URLSearchParams(location.search);
    for (const [name, def] of Object.entries(S.fields)) if (input(name)) input(name).value = url.has(name) ? url.get(name) : def;
    $("controls").addEventListener("input", (e) => { if (e.target.id !== "phi-slider") changed(); });
    $("controls").addEventListener("submit", (e) => e.preventDefault());
    $("phi-slider").addEventListener("input", (e) => {
      let k = Number(e.target.value), d = 1024;
      while (k % 2 === 0 && d > 1) { k /= 2; d /= 2; }
      setField("phi", d === 1 ? `${k}pi` : `${k}/${d}pi`);
      changed();
    });
    $("robot").addEventListener("click", (e) => {
      const ax = S.robotAxes, c = $("robot");
      if (!ax) return;
      const r = c.getBoundingClientRect();
      const x = ax.ix((e.clientX - r.left) * c.width / r.width), y = ax.iy((e.clientY - r.top) * c.height / r.height);
      setField("x0", x.toFixed(3)); setField("y0", y.toFixed(3));
      changed();
    });
    $("play").addEventListener("click", () => { S.playing = !S.playing; $("play").textContent = S.playing ? "pause" : "play"; });
    for (const b of document.querySelectorAll("[data-save]")) b.addEventListener("click", () => save(b.dataset.save, b.dataset.fmt));
    diagramMouse();
    wallClass();
    writeUrl();
    requestRun();
    requestDiagram();
    requestAnimationFrame(animate);
  }

  start();
})();
