"""Conservative finite-volume solver of the two-fluid model.

Equations (main text eq. 1; Supplementary Note, "Compressible, two-fluid
model", "The effect of vertical cell transport", "Growth in two spatial
dimensions"), with ``rho_tot = rho_h + xi rho_v``, ``P = (rho_tot - rho0)_+``
(the pressure over the modulus lambda) and ``gamma = lambda/eta``::

    d rho_tot/dt = gamma div grad P + [alpha - (1 - xi) beta Theta(rho_tot - rho_t)] rho_h

    no vertical transport:  d rho_v/dt = beta Theta rho_h; the horizontal cells
                            carry the whole flux J = -gamma grad P
    vertical transport:     both species move with v = J / rho_tot, i.e.
                            J_h = J rho_h/rho_tot, J_v = J rho_v/rho_tot

(``grad P = Theta(rho_tot - rho0) grad rho_tot``: transport only where cells
are close-packed).  Both variants share the equation for rho_tot.

Method (one step of length ``dt``, Strang splitting)::

    R(dt/2)   exact growth/verticalization in every cell (reaction.py): the
              Heaviside switch at rho_t is integrated as a Filippov system, so
              an isobaric interior sits exactly at rho_t instead of chattering
    T(dt)     implicit (backward Euler) transport of rho_tot on the grid: a
              tridiagonal system in rho_tot for a given set of close-packed
              cells (P = rho_tot - rho0 there, 0 elsewhere), solved with
              scipy.linalg.solve_banded; the set is updated and the system
              re-solved until it no longer changes (a semismooth Newton /
              policy iteration for the piecewise-linear P; usually 1-2 solves).
              The face fluxes then move rho_h (all of it, or its share
              rho_h/rho_tot by implicit upwinding with vertical transport).
    R(dt/2)

Every term is in flux form and the reaction is exact, so the cell number
``N = sum (rho_h + rho_v) measure`` changes by exactly the cells born,
``alpha int rho_h dt``, to round-off (tested).

The moving edge (a Stefan problem: cells below rho0 do not move, the edge
advances at ``c = -gamma grad rho_tot / rho0``) is treated as in the enthalpy
method: a cell below rho0 is a partly filled edge cell whose fill fraction
``f = rho_tot/rho0`` places the edge inside it.  With ``edge="vof"`` (default)
the flux from the last close-packed cell ``j`` into the edge cell uses the
distance from the centre of ``j`` to that sub-cell edge, ``P_j / (x_edge -
x_j)``, instead of to the centre of the edge cell (``edge="enthalpy"``, the
plain enthalpy method).  This removes the staircase in the edge position and
makes the measured speed converge at second order in ``dx`` (docs/continuum.md).

Only the cells up to the edge (plus a margin) are solved; the grid grows when
the edge approaches its end.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import solve_banded

from ..errors import IntegrationError
from .grid import Grid
from .params import ContinuumParams, SolverConfig
from .reaction import reaction_step
from .theory import maximum_wave_speed

__all__ = ["ContinuumSolver", "ContinuumSolution", "solve"]


@dataclass
class ContinuumSolution:
    """Result of :meth:`ContinuumSolver.run`.

    Time series (``n_steps + 1`` entries, one per step): ``times`` [T],
    ``front`` edge position [L], ``cell_number`` N = integral of rho_h + rho_v,
    ``horizontal_number`` H = integral of rho_h, ``born`` = alpha times the
    integral of H dt (cumulative, from the exact reaction).  The integrals are
    over the whole biofilm (both sides of x = 0 in planar geometry, per unit
    length in y; over the disc in radial geometry).

    Profiles (``n_snapshots`` rows on ``grid.centres``): ``snapshot_times``,
    ``rho_h``, ``rho_v`` [1/L^2], ``active_time`` (cumulative time each cell
    spent verticalizing, theta integrated).
    """

    params: ContinuumParams
    config: SolverConfig
    grid: Grid
    dt: float
    times: np.ndarray
    front: np.ndarray
    cell_number: np.ndarray
    horizontal_number: np.ndarray
    born: np.ndarray
    snapshot_times: np.ndarray
    rho_h: np.ndarray
    rho_v: np.ndarray
    active_time: np.ndarray
    stats: dict = field(default_factory=dict)

    @property
    def rho_tot(self) -> np.ndarray:
        """``rho_h + xi rho_v`` (n_snapshots, n)."""
        return self.rho_h + self.params.xi * self.rho_v

    @property
    def x(self) -> np.ndarray:
        """Cell centres [L]."""
        return self.grid.centres

    def snapshot_front(self, k: int = -1) -> float:
        """Edge position in snapshot ``k`` [L]."""
        return self.grid.front(self.rho_tot[k], self.params.rho0)

    def nearest_snapshot(self, t: float) -> int:
        return int(np.argmin(np.abs(self.snapshot_times - t)))


class ContinuumSolver:
    """Integrates the two-fluid model from a founder patch of horizontal cells.

    Example
    -------
    >>> from verticalization.continuum import ContinuumSolver, continuum_preset, SolverConfig
    >>> sol = ContinuumSolver(continuum_preset("fig11b-isobaric"),
    ...                       SolverConfig(dx=0.05, t_end=4.0)).run()
    >>> bool(sol.front[-1] > sol.front[0])
    True
    """

    def __init__(self, params: ContinuumParams, config: SolverConfig | None = None):
        self.params = params
        self.config = (config if config is not None else SolverConfig()).resolved(params)
        cfg = self.config
        self.c_scale = maximum_wave_speed(params)
        self.n_steps = max(1, int(math.ceil(cfg.t_end / cfg.dt - 1e-9)))
        self.dt = cfg.t_end / self.n_steps

    def _conductances(self, grid: Grid, u_old: np.ndarray, s: np.ndarray, n: int,
                      vof: bool) -> np.ndarray:
        """Face conductances ``K`` (n+1,) = gamma area / distance; zero at both ends.

        With ``vof``, the face between the last close-packed cell ``j`` and the
        edge cell ``j+1`` uses the distance from ``x_j`` to the sub-cell edge at
        fill fraction ``f = u_old[j+1]/rho0`` (lagged to the start of the step).
        """
        g = self.params.gamma
        x = grid.centres[:n]
        K = np.zeros(n + 1)
        K[1:n] = g * grid.area[1:n] / (x[1:] - x[:-1])
        if vof:
            full = np.flatnonzero(s)
            if full.size:
                j = int(full[-1])
                if j + 1 < n:
                    frac = min(max(u_old[j + 1] / self.params.rho0, 0.0), 1.0)
                    x_edge = grid.position_in_cell(j + 1, frac)
                    K[j + 1] = g * grid.area[j + 1] / max(x_edge - x[j], 1e-3 * grid.dx)
        return K

    def _transport(self, grid: Grid, u_old: np.ndarray, n: int):
        """Backward-Euler transport of rho_tot on the first ``n`` cells.

        Solves ``V (u - u_old) = dt (F_left - F_right)`` with face fluxes
        ``F = -K (P_right - P_left)`` and ``P = (u - rho0)_+``: for a given set of
        close-packed cells the system is linear and tridiagonal; the set is
        updated from the solution until it no longer changes (policy iteration,
        1-2 solves per step).  If the set cycles, which can happen with the
        sub-cell edge conductance when the edge crosses more than half a cell in
        one step, the step is redone with the plain enthalpy conductance, for
        which the iteration is monotone (counted in ``stats['fallbacks']``).

        Returns ``(u (n,), F (n+1,) flux towards +x, linear solves, fell_back)``.
        """
        rho0, dt = self.params.rho0, self.dt
        V = grid.measure[:n]
        vof = self.config.edge == "vof"
        solves = 0
        for attempt in (vof, False) if vof else (False,):
            s = u_old > rho0
            seen = set()
            for _ in range(60):
                K = self._conductances(grid, u_old, s, n, attempt)
                sf = s.astype(float)
                KL, KR = K[:-1], K[1:]
                ab = np.empty((3, n))
                ab[1] = V + dt * (KL + KR) * sf
                ab[0, 0] = 0.0
                ab[0, 1:] = -dt * KR[:-1] * sf[1:]
                ab[2, :-1] = -dt * KR[:-1] * sf[:-1]
                ab[2, -1] = 0.0
                sl = np.zeros(n)
                sr = np.zeros(n)
                sl[1:] = sf[:-1]
                sr[:-1] = sf[1:]
                rhs = V * u_old + dt * rho0 * ((KL + KR) * sf - KL * sl - KR * sr)
                u = solve_banded((1, 1), ab, rhs, overwrite_ab=True, overwrite_b=True,
                                 check_finite=False)
                solves += 1
                s_new = u > rho0
                if np.array_equal(s_new, s):
                    P = np.where(s, u - rho0, 0.0)
                    F = np.zeros(n + 1)
                    F[1:n] = -K[1:n] * (P[1:] - P[:-1])
                    return u, F, solves, attempt != vof
                key = s_new.tobytes()
                if key in seen:
                    break
                seen.add(s.tobytes())
                s = s_new
        raise IntegrationError(
            f"the set of close-packed cells did not settle at dt={dt:g}: reduce dt")

    def _move_horizontal(self, grid, h_old, u_old, u_new, F, n):
        """New rho_h after transport with face fluxes ``F``."""
        if not self.config.vertical_transport:
            return h_old + (u_new - u_old)
        dt = self.dt
        V = grid.measure[:n]
        ab = np.zeros((3, n))
        ab[1] = V
        Fi = F[1:n]                     # face between cell i and i+1, i = 0..n-2
        pos = np.maximum(Fi, 0.0)
        neg = np.maximum(-Fi, 0.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            out_left = np.where(pos > 0, dt * pos / u_new[:-1], 0.0)   # i -> i+1
            out_right = np.where(neg > 0, dt * neg / u_new[1:], 0.0)   # i+1 -> i
        ab[1, :-1] += out_left
        ab[2, :-1] -= out_left           # (i+1, i)
        ab[1, 1:] += out_right
        ab[0, 1:] -= out_right           # (i, i+1)
        return solve_banded((1, 1), ab, V * h_old, check_finite=False)

    # --- the run ------------------------------------------------------------------
    def initial_state(self, grid: Grid) -> tuple[np.ndarray, np.ndarray]:
        """Founder patch: rho_h = patch density within ``patch_width``, exact coverage."""
        cfg, p = self.config, self.params
        density = p.rho0 if cfg.patch_density is None else cfg.patch_density
        h = density * grid.covered_fraction(cfg.patch_width)
        return h, np.zeros(grid.n)

    def run(self, progress=None) -> ContinuumSolution:
        """Integrate to ``t_end`` and return the :class:`ContinuumSolution`.

        Loop, per step: ``R(dt/2); T(dt); R(dt/2)``; record edge, N, H, born;
        store a profile at the snapshot steps; grow the grid when the edge nears
        its end.  ``progress``: optional callable ``(step, n_steps)``.
        """
        p, cfg, dt = self.params, self.config, self.dt
        t0 = time.perf_counter()
        reach = cfg.patch_width + 1.2 * self.c_scale * cfg.t_end + 8.0 * p.length_scale
        grid = Grid(cfg.geometry, cfg.dx, int(math.ceil(min(reach, cfg.patch_width
                                                               + 20 * p.length_scale)
                                                           / cfg.dx)) + 8)
        h, v = self.initial_state(grid)
        born_cell = np.zeros(grid.n)
        active = np.zeros(grid.n)
        pad = 3 + int(math.ceil(2.0 * self.c_scale * dt / cfg.dx))

        nS = self.n_steps
        times = np.arange(nS + 1) * dt
        front = np.empty(nS + 1)
        N = np.empty(nS + 1)
        H = np.empty(nS + 1)
        born = np.empty(nS + 1)
        snap_steps = np.unique(np.round(np.linspace(0, nS, cfg.n_snapshots)).astype(int))
        snaps_h, snaps_v, snaps_a = [], [], []
        solves = 0
        fallbacks = 0
        min_h = 0.0

        def record(k):
            u = h + p.xi * v
            front[k] = grid.front(u, p.rho0)
            N[k] = grid.measure @ (h + v)
            H[k] = grid.measure @ h
            born[k] = grid.measure @ born_cell
            if k in snap_set:
                snaps_h.append(h.copy())
                snaps_v.append(v.copy())
                snaps_a.append(active.copy())

        snap_set = set(snap_steps.tolist())
        record(0)
        a, b, xi, rt = p.alpha, p.beta, p.xi, p.rho_t
        for k in range(1, nS + 1):
            occ = np.flatnonzero(h + xi * v > 0.0)
            last = int(occ[-1]) if occ.size else 0
            n = last + 1 + pad
            if n + 1 > grid.n:
                grid, h, v, born_cell, active = _grow(grid, 2 * n, h, v, born_cell, active)
            hn, vn = h[:n], v[:n]
            reaction_step(hn, vn, 0.5 * dt, a, b, xi, rt, born_cell[:n], active[:n])
            u_old = hn + xi * vn
            u_new, F, it, fell_back = self._transport(grid, u_old, n)
            solves += it
            fallbacks += fell_back
            if u_new[-1] != 0.0:
                raise IntegrationError(
                    f"the edge moved more than {pad} cells in one step (dt={dt:g}, "
                    f"dx={cfg.dx:g}): reduce dt")
            h_new = self._move_horizontal(grid, hn, u_old, u_new, F, n)
            h[:n] = h_new
            if cfg.vertical_transport:
                v[:n] = (u_new - h_new) / xi
            min_h = min(min_h, float(h_new.min()))
            reaction_step(h[:n], v[:n], 0.5 * dt, a, b, xi, rt, born_cell[:n], active[:n])
            record(k)
            if progress is not None:
                progress(k, nS)

        n_final = grid.n
        pad_to = lambda arrs: np.array([np.pad(x, (0, n_final - x.size)) for x in arrs])  # noqa: E731
        stats = dict(wall_time=time.perf_counter() - t0, n_steps=nS, solves=solves,
                     fallbacks=fallbacks,
                     min_rho_h=min_h, cells=grid.n)
        return ContinuumSolution(
            params=p, config=cfg, grid=grid, dt=dt, times=times, front=front, cell_number=N,
            horizontal_number=H, born=born, snapshot_times=times[snap_steps],
            rho_h=pad_to(snaps_h), rho_v=pad_to(snaps_v), active_time=pad_to(snaps_a),
            stats=stats)


def _grow(grid: Grid, n: int, *arrays: np.ndarray):
    new = grid.extended(n)
    return (new, *[np.pad(a, (0, new.n - a.size)) for a in arrays])


def solve(params: ContinuumParams, config: SolverConfig | None = None, **options) -> ContinuumSolution:
    """Shorthand for ``ContinuumSolver(params, SolverConfig(**options)).run()``."""
    if config is None:
        config = SolverConfig(**options)
    elif options:
        config = config.replace(**options)
    return ContinuumSolver(params, config).run()
