"""``jsbadapt report``: several runs in one table and one set of overlay figures, as one HTML page.

The page is self-contained (figures embedded as PNG data), so it can be attached to a CI job or
mailed as it is.
"""

from __future__ import annotations

import base64
import html
import math
from pathlib import Path

from . import plots


def _num(v, prec=3) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    return f"{v:.{prec}f}" if abs(v) < 1e4 else f"{v:.2e}"


def table_rows(runs: list[plots.Run]) -> tuple[list[str], list[list[str]]]:
    """Header and rows: one a run, then the paper's figures of each maneuver shown."""
    names = runs[0].outputs
    header = (["run", "plant", "fc", "estimates, law", "Hz"] + [f"e_max {n} (deg)" for n in names]
              + [f"u_max {s} (deg)" for s in ("da", "dr", "de")] + ["p_max (deg/s)", "saturated (max)", "status"])
    rows, refs = [], {}
    for run in runs:
        s = run.summary
        start = "truth" if s["plant"] == "surrogate" else "identified set"
        est = f"{start} (oracle)" if s.get("oracle") else (f"{s.get('initial_wu_fraction', '?'):g} wu, "
                                                       + ("adaptive" if s.get("adapt", True) else "frozen"))
        if s.get("command_filter"):
            est += ", command filtered"

        sat = s.get("saturation")
        sat_txt = f"{max(sat['position']):.1%} pos / {max(sat['rate']):.1%} rate" if sat else "-"
        status = f"diverged at {s['diverged_at_s']:.2f} s: {s['reason']}" if s["diverged"] else "ok"
        rows.append([run.dir.name, s["plant"], s["fc"], est, f"{s.get('rate_hz', 0):g}"]
                    + [_num(v, 4) for v in s["e_max_deg"]]
                    # u_max_deg holds degrees of a surface's units: a normalised one's back to them
                    + [_num(v, 2) if unit == "rad" or v is None else f"{_num(math.radians(v), 3)} norm"
                       for v, unit in zip(s["u_max_deg"], s.get("surface_units") or ["rad"] * 3)]
                    + [_num(s["p_max_deg_s"], 1), sat_txt, status])
        if s.get("reference"):
            refs[s["maneuver"]] = s["reference"]
    for name, ref in refs.items():
        e = [_num(v) for v in ref.get("e_max_deg", [None] * 3)]
        u = [_num(v, 2) for v in ref["u_max_deg"]] if "u_max_deg" in ref else \
            ([f"< {ref['u_bound_deg']:g}"] * 3 if "u_bound_deg" in ref else ["-"] * 3)
        rows.append([f"paper: {ref.get('source', name)}", "", "", "", ""] + e + u
                    + [_num(ref.get("p_max_deg_s"), 1), "", ""])
    return header, rows


def text_table(header, rows) -> str:
    widths = [max(len(str(r[i])) for r in [header] + rows) for i in range(len(header))]
    return "\n".join("  ".join(str(c).ljust(w) for c, w in zip(r, widths)) for r in [header] + rows)


def _img(path: Path) -> str:
    data = base64.b64encode(path.read_bytes()).decode()
    return f'<figure><img alt="{html.escape(path.stem)}" src="data:image/png;base64,{data}"><figcaption>' \
           f"{html.escape(path.stem.replace('_', ' '))}</figcaption></figure>"


def write_report(run_dirs, out_dir: str | Path) -> Path:
    """Overlay figures and ``report.html`` for ``run_dirs`` into ``out_dir``; the page's path."""
    out = Path(out_dir)
    runs = [plots.Run(d) for d in run_dirs]
    overlays = plots.overlay_set(run_dirs, out)
    per_run = [(run, plots.figure_set(run.dir, out / run.dir.name)) for run in runs]
    header, rows = table_rows(runs)
    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in r) + "</tr>" for r in rows)
    sections = [f"<h2>Overlay</h2>{''.join(_img(p) for p in overlays)}"]
    for run, figs in per_run:
        sections.append(f"<h2>{html.escape(run.dir.name)}: {html.escape(run.title)}</h2>"
                        + "".join(_img(p) for p in figs))
    page = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>jsbadapt report</title>
<style>body{{font-family:sans-serif;margin:2em}}table{{border-collapse:collapse;font-size:13px}}
td,th{{border:1px solid #bbb;padding:3px 6px;text-align:right}}td:first-child{{text-align:left}}
img{{max-width:100%}}figure{{margin:1em 0}}</style></head>
<body><h1>jsbadapt report: {len(runs)} run{'s' if len(runs) != 1 else ''}</h1>
<p>Adaptive backstepping law of Singh &amp; Steinberg. e_max: largest tracking error; u_max: largest
deflection from trim; the paper's published figures are the last rows.</p>
<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>
{''.join(sections)}
</body></html>
"""
    path = out / "report.html"
    path.write_text(page)
    return path
