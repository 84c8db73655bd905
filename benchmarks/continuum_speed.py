"""Benchmark of the continuum solver: wall time to measure c* to 1%, and c* versus rho_t/rho0.

Run:  python benchmarks/continuum_speed.py [--quick]

Prints three markdown tables:

1. wall time (one core) of runs of the Supplementary Fig. 11b isobaric
   parameters at several resolutions, with the error of the measured speed
   against the travelling wave; the target is c* to 1% in under 10 s;
2. grid refinement (dt = dx/5): measured speed converging to the wave speed;
3. measured speed (at two time steps and extrapolated to dt -> 0),
   travelling-wave speed and slow-limit formula (main text eq. 2) for
   rho_t/rho0 in {1.1, 1.5, 2, 3, 5}.
"""

from __future__ import annotations

import argparse
import time

from verticalization.continuum import (
    FrontSpeed,
    SolverConfig,
    TravellingWave,
    continuum_preset,
    slow_expansion_speed,
    solve,
)


def _measure(params, **cfg):
    t0 = time.perf_counter()
    sol = solve(params, **cfg)
    fs = FrontSpeed().compute(sol)
    return fs, time.perf_counter() - t0, sol


def timing_table(quick: bool) -> list[str]:
    p = continuum_preset("fig11b-isobaric")
    c_tw = TravellingWave.solve(p).speed
    solve(p, dx=0.2, t_end=1.0)                    # compile the kernels outside the timing
    rows = ["| dx | dt | t_end | steps | cells | c* | error vs wave | fit uncertainty | wall [s] |",
            "|---|---|---|---|---|---|---|---|---|"]
    cases = [(0.2, 0.04, 12.0), (0.1, 0.02, 12.0), (0.05, 0.01, 16.0)]
    if not quick:
        cases += [(0.025, 0.005, 16.0), (0.0125, 0.0025, 16.0)]
    for dx, dt, t_end in cases:
        fs, wall, sol = _measure(p, dx=dx, dt=dt, t_end=t_end)
        rows.append(f"| {dx:g} | {dt:g} | {t_end:g} | {sol.stats['n_steps']} | "
                    f"{sol.stats['cells']} | {fs.speed:.5f} | {100 * (fs.speed / c_tw - 1):+.3f}% | "
                    f"{fs.uncertainty:.1e} | {wall:.2f} |")
    return rows


def refinement_table(quick: bool) -> list[str]:
    p = continuum_preset("fig11b-isobaric")
    c_tw = TravellingWave.solve(p).speed
    rows = [f"travelling-wave speed {c_tw:.6f}", "",
            "| dx | dt | c* (vof edge) | error | c* (plain enthalpy) | error |",
            "|---|---|---|---|---|---|"]
    for dx in ((0.2, 0.1, 0.05) if quick else (0.2, 0.1, 0.05, 0.025, 0.0125)):
        a = _measure(p, dx=dx, dt=dx / 5, t_end=16.0)[0].speed
        b = _measure(p, dx=dx, dt=dx / 5, t_end=16.0, edge="enthalpy")[0].speed
        rows.append(f"| {dx:g} | {dx / 5:g} | {a:.6f} | {100 * (a / c_tw - 1):+.3f}% | "
                    f"{b:.6f} | {100 * (b / c_tw - 1):+.3f}% |")
    return rows


def threshold_table(quick: bool) -> list[str]:
    """Speeds at dt and dt/2 and their Richardson extrapolation 2 c(dt/2) - c(dt)
    (the time error of the backward-Euler transport is first order in dt, and
    relatively larger as rho_t -> rho0)."""
    rows = ["| rho_t/rho0 | c* (dt=0.005) | c* (dt=0.0025) | c* extrapolated dt->0 | "
            "travelling wave | slow limit (eq. 2) | extrap./wave - 1 | eq. 2/wave - 1 | "
            "periphery width (wave) |",
            "|---|---|---|---|---|---|---|---|---|"]
    dx = 0.1 if quick else 0.05
    for ratio in (1.1, 1.5, 2.0, 3.0, 5.0):
        p = continuum_preset("fig11b-isobaric", rho_t=ratio)
        tw = TravellingWave.solve(p)
        # wider peripheries and slower fronts take longer to settle
        t_end = max(16.0, 12.0 * (tw.periphery_width + 2.0) / tw.speed)
        c1 = _measure(p, dx=dx, dt=0.005, t_end=t_end)[0].speed
        c2 = _measure(p, dx=dx, dt=0.0025, t_end=t_end)[0].speed
        cx = 2.0 * c2 - c1
        slow = slow_expansion_speed(p)
        rows.append(f"| {ratio:g} | {c1:.5f} | {c2:.5f} | {cx:.5f} | {tw.speed:.5f} | "
                    f"{slow:.5f} | {100 * (cx / tw.speed - 1):+.2f}% | "
                    f"{100 * (slow / tw.speed - 1):+.2f}% | {tw.periphery_width:.3f} |")
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="coarser grids only")
    args = ap.parse_args()
    print("## Wall time to measure c* (Fig. 11b isobaric: alpha=gamma=rho0=1, beta=2.5, "
          "xi=0.5, rho_t=1.5; planar)\n")
    print("\n".join(timing_table(args.quick)))
    print("\n## Grid refinement (dt = dx/5, t_end = 16, fit over the last half)\n")
    print("\n".join(refinement_table(args.quick)))
    print("\n## Front speed versus rho_t/rho0 (alpha=gamma=1, beta=2.5, xi=0.5; isobaric)\n")
    print("\n".join(threshold_table(args.quick)))
    print(f"\ndefaults: {SolverConfig()}")


if __name__ == "__main__":
    main()
