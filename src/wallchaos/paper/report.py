"""The reproduction report: Markdown with the figures embedded, and a self-contained HTML copy.

The Markdown is converted with the ``markdown`` package (tables and fenced code), and
every local image it references is inlined as a base64 ``data:`` URI, so the HTML file
can be mailed or moved on its own. The "beyond the paper" section comes from
:func:`wallchaos.paper.beyond.beyond_the_paper`.
"""

from __future__ import annotations

import base64
import html
import math
import platform
import re
from pathlib import Path

from wallchaos.io import atomic_path
from wallchaos.model.params import ParameterError

__all__ = ["write_report", "markdown_to_html", "inline_images", "VERDICT_MARK"]

# Marks from fonts every browser has (DejaVu, Liberation, Arial): emoji are missing from
# many Linux and headless setups and show as empty boxes in the HTML report.
VERDICT_MARK = {"agrees": "✓ agrees", "differs": "✗ differs", "cannot be decided": "? cannot be decided"}

_MIME = {".png": "image/png", ".svg": "image/svg+xml", ".jpg": "image/jpeg", ".jpeg": "image/jpeg",
         ".gif": "image/gif"}

_CSS = """
body { font-family: -apple-system, "Segoe UI", Helvetica, Arial, sans-serif; max-width: 1100px;
       margin: 2em auto; padding: 0 1em; line-height: 1.45; color: #222; }
table { border-collapse: collapse; margin: 1em 0; font-size: 0.92em; }
th, td { border: 1px solid #ccc; padding: 0.35em 0.6em; vertical-align: top; }
th { background: #f3f3f3; }
img { max-width: 100%; height: auto; border: 1px solid #eee; }
code { background: #f5f5f5; padding: 0 0.2em; }
pre { background: #f5f5f5; padding: 0.6em; overflow-x: auto; }
"""


def _md_escape_cell(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _num(x, digits=3) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "—"
    if isinstance(x, float):
        return f"{x:.{digits}g}"
    return str(x)


def _claims_table(claim_list, saved_by_stem) -> list[str]:
    lines = ["| # | The paper says | This project finds | Verdict | Figures |", "|---|---|---|---|---|"]
    for i, c in enumerate(claim_list, 1):
        figs = ", ".join(f"[{s[:5]}](#{s})" for s in c.figures if s in saved_by_stem)
        lines.append(f"| {i} | {_md_escape_cell(c.paper)} | {_md_escape_cell(c.finding)} | "
                     f"{VERDICT_MARK.get(c.verdict, c.verdict)} | {figs} |")
    return lines


def _rows_table(rows) -> list[str]:
    head = ("wall", "value", "Φ (paper)", "Φ/π (column)", "irregular runs", "periodic runs (periods)",
            "distinct values", "bands", "column spread", "median run spread", "attractor groups",
            "runs drifting in −x", "looping runs")
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        periods = ", ".join(str(p) for p in r["periods"][:6]) + (" …" if len(r["periods"]) > 6 else "")
        lines.append("| " + " | ".join([
            r["wall"], "θ" if r["value"] == "theta" else "y", r["paper_phi"], f"{r['phi'] / math.pi:.4f}",
            f"{r['irregular_runs']}/{r['runs']}", f"{r['periodic_runs']} ({periods})" if periods else "0",
            str(r["n_distinct"]), str(r["n_bands"]), _num(r["spread"]), _num(r["median_run_spread"]),
            str(r["n_groups"]), str(r["drifting_back"]), str(r["looping"])]) + " |")
    return lines


def write_report(out: Path, *, settings, specs, saved: dict, claim_list, rows, beyond: str | None,
                 seconds: float, flow: str | None = None) -> tuple[Path, Path]:
    """Write ``report.md`` and ``report.html`` into ``out``; returns their paths.

    ``flow`` and ``beyond`` are whole sections (each with its own level-2 heading), placed
    after the figures in that order."""
    from wallchaos._version import __version__
    from wallchaos.paper.claims import RULES

    counts = {v: sum(c.verdict == v for c in claim_list) for v in VERDICT_MARK}
    md = [
        "# Reproducing *Chaotic Transitions in Wall Following Robots*",
        "",
        f"wallchaos {__version__}, {'quick (coarse) settings' if settings.quick else 'full fidelity'}: "
        f"{settings.phi_count} Φ values per bifurcation diagram, nine initial states, T = {settings.t_max:g}; "
        f"computed in {seconds:.0f} s on {platform.machine()} / Python {platform.python_version()}.",
        "The model is MODEL.md's, unchanged: where this project differs from the paper, that is what the "
        "model gives.",
        "",
        f"**{counts['agrees']} claims agree, {counts['differs']} differ, {counts['cannot be decided']} cannot be "
        "decided.**" + (" Quick settings are coarse: read their verdicts as indicative." if settings.quick else ""),
        "",
        "## The paper's claims beside this project's measurements",
        "",
        *_claims_table(claim_list, saved),
        "",
        "### How the verdicts are reached",
        "",
        *[f"- {r}" for r in RULES],
        "",
        "## Measures of the columns the paper names",
        "",
        "Each row is the Φ column of the diagram nearest the value the paper names (values after the transient, "
        "forward crossings).",
        "",
        *_rows_table(rows),
        "",
        "## Figures",
        "",
    ]
    for spec in specs:
        res = saved.get(spec.stem)
        if res is None:
            continue
        png = next((p for p in res["figures"] if p.suffix == ".png"), res["figures"][0])
        others = ", ".join(f"[{p.suffix[1:].upper()}]({p.name})" for p in res["figures"] if p != png)
        md += [f'<a id="{spec.stem}"></a>', "", f"### {spec.stem[:5].capitalize()}: {spec.title}", "",
               f"![{spec.title}]({png.name})", "", f"*{res['caption']}*", "",
               f"Files: [PNG]({png.name}), {others}, data [{res['data'].name}]({res['data'].name}) "
               f"(`wallchaos redraw {res['data'].name}` rebuilds the figure).", ""]
    if flow:
        md += [flow.strip(), ""]    # "## Does it survive Δt → 0?" (wallchaos.paper.survive)
    if beyond:
        md += [beyond.strip(), ""]  # the section brings its own "## Beyond the paper" heading
    text = "\n".join(md)
    md_path = out / "report.md"
    html_path = out / "report.html"
    with atomic_path(md_path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    page = markdown_to_html(text, title="wallchaos: reproducing the paper", base=out)
    with atomic_path(html_path) as tmp:
        tmp.write_text(page, encoding="utf-8")
    return md_path, html_path


_IMG = re.compile(r'(<img\b[^>]*?\bsrc=")([^"]+)(")', re.IGNORECASE)


def inline_images(page: str, base: Path) -> str:
    """Replace each ``<img src="file">`` of a local file under ``base`` by a base64 data URI.

    Remote (``http:``, ``https:``) and ``data:`` sources are left alone; a missing local
    file is a ParameterError naming it, so a report never links to nothing silently.
    """
    base = Path(base)

    def repl(m):
        src = html.unescape(m.group(2))
        if re.match(r"^(https?:|data:)", src, re.IGNORECASE):
            return m.group(0)
        path = (base / src) if not Path(src).is_absolute() else Path(src)
        if not path.is_file():
            raise ParameterError(f"report image {src!r} does not exist under {str(base)!r}")
        mime = _MIME.get(path.suffix.lower(), "application/octet-stream")
        data = base64.b64encode(path.read_bytes()).decode("ascii")
        return f"{m.group(1)}data:{mime};base64,{data}{m.group(3)}"

    return _IMG.sub(repl, page)


def markdown_to_html(text: str, *, title: str = "report", base: Path | None = None) -> str:
    """A whole HTML page from Markdown (tables, fenced code), images inlined from ``base``."""
    import markdown

    body = markdown.markdown(text, extensions=["tables", "fenced_code"], output_format="html")
    if base is not None:
        body = inline_images(body, base)
    return (f"<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            f"<title>{html.escape(title)}</title>\n<style>{_CSS}</style>\n</head>\n<body>\n{body}\n</body>\n</html>\n")
