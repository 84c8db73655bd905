"""Supplementary Figs. 5 and 6 (figures/events.py) from recorded trajectory files, without a
sweep directory:

    python benchmarks/recorded_figures.py OUT_DIR L0=RUN.h5[,RUN2.h5] [L0=...]

Prints the comparison tables and, per run, the numbers of events, complete traces, trace
rows and contact rows.
"""
import sys, time
from pathlib import Path
from types import SimpleNamespace
from verticalization.figures.events import fig_s5, fig_s6
from verticalization.figures.base import markdown_table
from verticalization.analysis.probe import ProbeResult

groups = []
for arg in sys.argv[2:]:
    l0, paths = arg.split("=")
    groups.append((float(l0), [SimpleNamespace(name=p) for p in paths.split(",")], None, None))
ctx = SimpleNamespace(groups=groups)
out = Path(sys.argv[1])
for draw in (fig_s5, fig_s6):
    t0 = time.perf_counter()
    files, st = draw(ctx, out)
    print(draw.__name__, f"{time.perf_counter() - t0:.1f} s", files)
    print(markdown_table(st))
for l0, runs, _, _ in groups:
    for r in runs:
        p = ProbeResult.from_trajectory(r.name)
        print(l0, r.name, "events", len(p), "complete", int(p.events["complete"].sum()),
              "trace rows", len(p.traces["event"]), "contacts", len(p.contacts["event"]))
