"""Cost of the engine's event recorder: the standard run (paper preset, l0 = 1 µm, 6 h,
seed 1, frames every 10 min) with ``--record off`` and with the default recorder, back to
back in one process (alternating, ``--repeats`` times), into trajectory files.

    python benchmarks/recorder_cost.py [--t-end 6h] [--repeats 2] [--out DIR]

Prints per run: wall time [s], accepted steps, cells, events, trace and contact rows, file
size [MB]; then the on/off ratio of the wall times per pair and the load average.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

from verticalization.runs import run


def one(spec: str, t_end: str, out: Path, k: int) -> dict:
    path = out / f"std_{spec.replace(',', '_')}_{k}.h5"
    t0 = time.perf_counter()
    with run("paper", l0=1.0, t_end=t_end, seed=1, out=str(path), overwrite=True,
             progress=False, record=spec) as traj:
        wall = time.perf_counter() - t0
        row = {"record": spec, "wall_s": wall, "cells": int(traj.n_cells[-1]),
               "events": traj.n_events("reorientations"),
               "trace_rows": traj.n_events("traces"),
               "contact_rows": traj.n_events("contacts")}
    row["size_MB"] = path.stat().st_size / 1e6
    return row


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--t-end", default="6h")
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--out", default=None)
    a = ap.parse_args()
    out = Path(a.out) if a.out else Path(tempfile.mkdtemp())
    out.mkdir(parents=True, exist_ok=True)
    one("off", "10min", out, -1)  # compile outside the timings
    rows = []
    for k in range(a.repeats):
        for spec in ("off", "2s,10min,10min"):
            r = one(spec, a.t_end, out, k)
            r["load"] = os.getloadavg()[0]
            rows.append(r)
            print(" ".join(f"{key}={val:.4g}" if isinstance(val, float) else f"{key}={val}"
                           for key, val in r.items()), flush=True)
    for k in range(a.repeats):
        off, on = rows[2 * k], rows[2 * k + 1]
        print(f"pair {k}: wall on/off = {on['wall_s'] / off['wall_s']:.3f}, size on/off = "
              f"{on['size_MB'] / off['size_MB']:.3f}")


if __name__ == "__main__":
    main()
