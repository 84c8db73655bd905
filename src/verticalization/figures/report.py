"""``verticalization reproduce``: every available figure from one sweep, and a report.

Layout of ``--out DIR``: ``runs/`` (the sweep directory every figure shares),
``figures/`` (``NAME.pdf``, ``NAME.png``, ``NAME.csv``, ``NAME.md`` per figure),
``report.md`` and ``report.html`` (self-contained: the PNGs inline).  The report holds the
provenance (package version, commit if known, parameters, seeds, wall times, machine),
every comparison table and a summary of where we agree with the paper and where not.
Rerunning the same command resumes: finished runs are kept, partial ones continue, and
the figures, the report and the provenance are written again (``reproduce`` owns ``DIR``:
unlike ``figure``, it replaces its own outputs without ``--overwrite``).
"""

from __future__ import annotations

import base64
import html
import os
import platform
import re
import socket
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from .. import __version__
from . import FIGURES, get_figure, make_figure
from .base import Context, check_size, sweep_spec

__all__ = ["reproduce", "provenance"]


def _commit() -> str | None:
    here = Path(__file__).resolve().parent
    try:
        done = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True,
                              text=True, timeout=10)
    except (OSError, subprocess.TimeoutExpired):
        return None
    if done.returncode != 0:
        return None
    dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=here,
                           capture_output=True, text=True, timeout=10).stdout.strip()
    return done.stdout.strip() + (" (with uncommitted changes)" if dirty else "")


def provenance(ctx: Context, wall: float) -> dict[str, Any]:
    from ..params import preset

    status = ctx.ensure()
    try:
        load = os.getloadavg()
    except OSError:  # pragma: no cover - not on every platform
        load = None
    return {
        "package_version": __version__, "commit": _commit(),
        "size": ctx.size, "sweep": sweep_spec(ctx.size),
        "parameters": preset("paper").to_dict(), **_runs_summary(status),
        "reproduce_wall_time_s": wall,
        # the figures' own sweeps (Supplementary Fig. 2: RUNS/s2; Fig. 4c: RUNS/4c)
        "extra_sweeps": {name: _extra(info) for name, info in ctx.extras.items()},
        "machine": {"host": socket.gethostname(), "platform": platform.platform(),
                    "python": sys.version.split()[0], "cpus": os.cpu_count(),
                    "load_average": load},
        "date": time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime()),
    }


def _runs_summary(status: dict[str, Any]) -> dict[str, Any]:
    """Seeds, run count, status counts and run wall times of a sweep status."""
    points = status["points"]
    walls = [p["wall_time"] for p in points if p["wall_time"] is not None]
    return {"seeds": sorted({p["params"]["seed"] for p in points}), "n_runs": len(points),
            "counts": status["counts"],
            "run_wall_time_s": {"sum": sum(walls), "max": max(walls, default=None),
                                "per_point": {p["name"]: p["wall_time"] for p in points}}}


def _extra(info: dict[str, Any]) -> dict[str, Any]:
    return {"directory": info["directory"], "sweep": info["spec"],
            **_runs_summary(info["status"])}


def _summary(results: list[dict[str, Any]]) -> str:
    counts = {"yes": 0, "no": 0, "unresolved": 0}
    lines = []
    for r in results:
        for s in r["statements"]:
            counts[s.agree] = counts.get(s.agree, 0) + 1
            if s.agree != "yes":
                lines.append(f"- Fig. {r['name']}: {s.statement} — **{s.agree}**: {s.ours}")
    head = (f"{counts['yes']} statements agree, {counts['no']} disagree, "
            f"{counts['unresolved']} are unresolved by these runs.\n\n")
    return head + ("Not in agreement, or unresolved:\n\n" + "\n".join(lines) + "\n"
                   if lines else "")


def _markdown(prov: dict[str, Any], results, skipped, rel) -> str:
    out = [f"# Reproduction of Beroz et al. (2018), size `{prov['size']}`", "",
           "## Summary", "", _summary(results), "## Provenance", "",
           f"- package version {prov['package_version']}, commit {prov['commit'] or 'unknown'}",
           f"- {prov['date']} on {prov['machine']['host']} ({prov['machine']['platform']}, "
           f"{prov['machine']['cpus']} CPUs, Python {prov['machine']['python']}, load average "
           f"at the end {prov['machine']['load_average']})",
           f"- ensemble: preset `paper`, l0 = {prov['sweep']['grid']['l0']} µm, seeds "
           f"{prov['seeds']}, t_end {prov['sweep']['grid']['t_end'][0]}, frames every "
           f"{prov['sweep']['run']['frame_interval']}; {prov['n_runs']} runs "
           f"({prov['counts']})",
           f"- wall time: runs {prov['run_wall_time_s']['sum']:.0f} s summed (longest "
           f"{prov['run_wall_time_s']['max'] or 0:.0f} s, of the sessions that finished "
           f"them); this reproduction {prov['reproduce_wall_time_s']:.0f} s",
           "- parameters (preset `paper`, l0 from the grid): " + ", ".join(
               f"{k} = {v}" for k, v in prov["parameters"].items() if v is not None)]
    for name, ex in prov.get("extra_sweeps", {}).items():
        grid = ex["sweep"].get("grid", {})
        out.append(f"- figure {name}'s own sweep ({os.path.basename(ex['directory'])}/): "
                   f"preset `{ex['sweep'].get('preset', 'paper')}`, "
                   + ", ".join(f"{k} = {v}" for k, v in grid.items())
                   + (f", and {len(ex['sweep'].get('points', []))} explicit points"
                      if ex["sweep"].get("points") else "")
                   + f"; {ex['n_runs']} runs ({ex['counts']}), {ex['run_wall_time_s']['sum']:.0f}"
                   f" s of run time summed")
    out.append("")
    if skipped:
        out += ["## Figures not available yet", ""]
        out += [f"- **{n}** ({FIGURES[n].title}): {FIGURES[n].unavailable}" for n in skipped]
        out.append("")
    out += ["## Figures", ""]
    for r in results:
        out.append(r["table"].replace("# Figure", "### Figure", 1))
        for f in r["files"]:
            if f.endswith(".png"):
                out.append(f"![Figure {r['name']}]({rel(f)})")
        csvs = [rel(f) for f in r["files"] if f.endswith(".csv")]
        if csvs:
            out.append("Data: " + ", ".join(f"[{c}]({c})" for c in csvs))
        out.append("")
    return "\n".join(out) + "\n"


def _html(markdown: str, base: Path) -> str:
    """A self-contained HTML page of the report (tables, headings, lists; PNGs inline)."""
    body, in_table, in_list = [], False, False
    for line in markdown.splitlines():
        if line.startswith("|"):
            cells = [html.escape(c.strip().replace("\\|", "|"))
                     for c in re.split(r"(?<!\\)\|", line.strip()[1:-1])]
            if set("".join(cells)) <= set("-"):
                continue
            if not in_table:
                body.append("<table>")
                in_table, tag = True, "th"
            else:
                tag = "td"
            body.append("<tr>" + "".join(f"<{tag}>{c}</{tag}>" for c in cells) + "</tr>")
            continue
        if in_table:
            body.append("</table>")
            in_table = False
        if line.startswith("- "):
            if not in_list:
                body.append("<ul>")
                in_list = True
            body.append(f"<li>{html.escape(line[2:]).replace('**', '')}</li>")
            continue
        if in_list:
            body.append("</ul>")
            in_list = False
        if line.startswith("#"):
            level = len(line) - len(line.lstrip("#"))
            body.append(f"<h{level}>{html.escape(line[level:].strip())}</h{level}>")
        elif line.startswith("!["):
            path = base / line[line.index("(") + 1:-1]
            data = base64.b64encode(path.read_bytes()).decode("ascii")
            body.append(f'<p><img alt="{html.escape(path.stem)}" style="max-width:100%" '
                        f'src="data:image/png;base64,{data}"></p>')
        elif line.strip():
            body.append(f"<p>{html.escape(line)}</p>")
    if in_table:
        body.append("</table>")
    if in_list:
        body.append("</ul>")
    style = ("body{font-family:sans-serif;max-width:70em;margin:2em auto}table{border-collapse:"
             "collapse;font-size:90%}td,th{border:1px solid #bbb;padding:3px 6px;"
             "vertical-align:top}")
    return (f"<!DOCTYPE html>\n<html><head><meta charset='utf-8'><title>verticalization "
            f"reproduction</title><style>{style}</style></head><body>\n" + "\n".join(body)
            + "\n</body></html>\n")


def reproduce(size: str, out: str | os.PathLike, *, figures: list[str] | None = None,
              scheduler: str = "local", workers: int | None = None,
              checkpoint_wall: str | None = None, progress: bool | None = None
              ) -> dict[str, Any]:
    """Make every available figure (or ``figures``) of ``size`` under ``out`` and the report;
    returns ``{"report": path, "html": path, "results": [...], "provenance": {...}}``."""
    check_size(size)
    t0 = time.perf_counter()
    from ..io.formats._source import check_new_dir

    root = check_new_dir(out, "reproduction directory")
    names = figures or [n for n, f in FIGURES.items() if f.available]
    for n in names:
        get_figure(n)
    root.mkdir(exist_ok=True)
    skipped = [n for n, f in FIGURES.items() if not f.available]
    ctx = Context(root / "runs", size, scheduler=scheduler, workers=workers,
                  progress=progress, checkpoint_wall=checkpoint_wall)
    ctx.ensure()
    # reproduce owns DIR/figures: a rerun (the resume) regenerates its figures in place
    results = [make_figure(n, root / "runs", root / "figures", size, ctx=ctx, overwrite=True)
               for n in names]
    prov = provenance(ctx, time.perf_counter() - t0)

    def rel(p):
        return os.path.relpath(p, root)

    md = _markdown(prov, results, skipped, rel)
    (root / "report.md").write_text(md, encoding="utf-8")
    (root / "report.html").write_text(_html(md, root), encoding="utf-8")
    import json

    (root / "provenance.json").write_text(json.dumps(prov, indent=2, default=str) + "\n")
    return {"report": str(root / "report.md"), "html": str(root / "report.html"),
            "results": results, "provenance": prov}
