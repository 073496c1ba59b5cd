"""``wallchaos controllers``: the built-in control laws and behaviours, their parameters and memory."""

from __future__ import annotations

import json
import re

from wallchaos.cli._common import add_command
from wallchaos.model.behaviours import catalogue


def register(sub) -> None:
    p = add_command(sub, "controllers", "list the built-in control laws and behaviours",
                    "The numbered laws (compiled into the kernels; their gain is the run's α) and the library "
                    "of behaviours (controllers on the protocol of wallchaos.model.controllers): formula, "
                    "parameters with defaults and allowed values, memory (continuous, then discrete, with "
                    "initial values) and the number of sensors each reads. docs/controllers.md has each one's "
                    "formula or state diagram in full.")
    p.add_argument("--json", action="store_true", help="print the list as JSON instead of a table")
    p.set_defaults(func=_controllers)


def _g(x: float) -> str:
    return f"{x:g}"


def _collapse(names: list[str]) -> list[str]:
    """Runs of numbered slots (buf_0, buf_1, …) shown as one "buf_0…buf_31" entry."""
    out, i = [], 0
    while i < len(names):
        m = re.fullmatch(r"(.*_)(\d+)", names[i])
        j = i
        if m:
            while (j + 1 < len(names) and names[j + 1] == f"{m.group(1)}{int(m.group(2)) + j + 1 - i}"):
                j += 1
        out.append(names[i] if j - i < 2 else f"{names[i]}…{names[j]}")
        i = j + 1
    return out


def _param_text(entry: dict) -> str:
    names = list(entry["params"])
    parts = []
    for group in _collapse(names):
        if "…" in group:
            first, last = group.split("…")
            chunk = names[names.index(first):names.index(last) + 1]
            values = [entry["params"][k] for k in chunk]
            parts.append(f"{group}=" + ",".join(map(_g, values)))
        else:
            parts.append(f"{group}={_g(entry['params'][group])}")
    return " ".join(parts) or "—"


def _memory_text(entry: dict) -> str:
    parts = []
    for kind in ("memory", "discrete"):
        names, init = entry[kind], dict(zip(entry[kind], entry[f"{kind}_init"]))
        if names:
            shown = [g if "…" in g else f"{g}={_g(init[g])}" for g in _collapse(names)]
            parts.append(("continuous " if kind == "memory" else "discrete ") + ", ".join(shown))
    return "; ".join(parts) or "—"


def _controllers(a) -> int:
    entries = catalogue()
    if a.json:
        print(json.dumps(entries, indent=2, ensure_ascii=False))
        return 0
    rows = [("name", "kind", "sensors", "memory", "parameters (defaults)")]
    rows += [(e["name"], e["kind"], str(e["sensors"]), _memory_text(e), _param_text(e)) for e in entries]
    widths = [max(len(r[k]) for r in rows) for k in range(4)]
    for i, row in enumerate(rows):
        print("  ".join(cell.ljust(w) for cell, w in zip(row[:4], widths)) + "  " + row[4])
        if i:
            print("    " + entries[i - 1]["formula"])
            ranges = entries[i - 1]["ranges"]
            if ranges:
                print("    allowed: " + "; ".join(f"{k} {v}" for k, v in ranges.items()))
    return 0
