"""Parameters of the continuum model measured on agent-based runs (Supplementary Fig. 13).

Supplementary "Choice of parameters for the continuum model", for each group
of replicate runs (equal parameters), over a time window (default the last 30
min of each run) and the surface cells:

* interior pressure and density: inside the interface ``r_i``
  (:func:`.profiles.interface_radius`), ``p_int`` = the mean surface pressure
  of the cells and ``phi_int`` = "the total footprint of cells in the mixed
  interior divided by the surface area of the mixed interior" (an area
  fraction);
* ``rho_0`` and ``lambda``: the linear fit ``p_int = lambda_phi (phi_int -
  phi_0)`` "for a range of initial cell lengths", one point per group (with a
  single group, one point per frame: poorly conditioned, flagged in
  ``fit_points``).  The area fraction is the quantity that is comparable
  across cell lengths; it becomes the density of main text eq. 1 (horizontal
  cells per µm², vertical ones counted with their footprint ratio) on
  division by the mean footprint A_h of the group's horizontal cells:
  ``rho = phi / A_h``, so ``rho_0 = phi_0 / A_h``, ``lambda = lambda_phi A_h``
  [pN µm] and ``rho_int = phi_int / A_h`` per group;
* ``rho_t``: "the cell density in an annular window of 2 µm centered at the
  radius of the maximum horizontal cell density" (Supplementary Fig. 13b):
  per frame, rho_h in 1-µm annuli smoothed over three annuli, its maximum,
  and ``phi / A_h`` in the 2-µm annulus there (``rho_t_count``: the plain
  number density there); ``p_t`` the mean pressure of the horizontal cells in
  that window;
* ``xi``: the mean footprint of vertical over horizontal interior cells
  (:class:`.profiles.RadialProfiles`);
* ``mu``: decay rate of rho_h into the interior, from an exponential fit of
  the shifted profile ``rho_h(r~)``, ``-decay_depth < r~ < 0``;
* ``alpha``: the mean volume growth rate <alpha> of the run's parameters (the
  Supplement's "alpha = 1.4 / hour" for l0 = 1 µm);
* ``c*``: the measured expansion speed (:class:`.expansion.ExpansionSpeed`);
* ``gamma = lambda / eta``, with eta the surface drag of one horizontal cell
  of the mean horizontal length at rest, ``eta0 l + eta1 A0 / R``
  (Supplementary "Viscosity": the friction of a translating cell; A0 its
  contact area), the continuum's ``-eta rho v = grad p`` read per cell;
* ``beta``: from mu through the non-isobaric interior root ``gamma mu² + (c -
  gamma beta xi / c) mu + alpha - beta = 0`` (Supplementary "The density of
  horizontal cells in the mixed interior ...") solved for beta with the
  measured c*.  In the isobaric phase the decay rate is ``alpha xi / (c (1 -
  xi))`` whatever beta (Supplementary eq. for mu), also reported
  (``mu_isobaric``): when the measured mu is close to it, beta is only bounded
  below by ``alpha / (1 - xi)``;
* predictions of c*: main text eq. 2, ``sqrt(2 alpha gamma) sqrt(1 - rho_0 /
  rho_t)``, and the travelling-wave speed of the full 1D problem; both from
  :mod:`verticalization.continuum.theory` when it is importable, else eq. 2
  written here.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ConfigError
from .base import (Analysis, check_fraction, check_positive, check_window, linear_fit, mean_sem,
                   new_axes, result)
from .cells import annulus_area, stadium_area
from .data import RunData, as_runs, group_labels, group_runs
from .expansion import ExpansionSpeed
from .pressure import surface_pressure
from .profiles import RadialProfiles, frame_layers

__all__ = ["ContinuumFit", "beta_from_decay", "cell_drag", "slow_limit_speed", "number_rate"]


def number_rate(run: RunData) -> float:
    """The continuum model's alpha [1/s]: the cell-number growth rate ``log 2 / t_d``
    (Supplementary "Choice of parameters for the continuum model"), with t_d the
    run's mean doubling time from Supplementary eq. td, ``t_d = log((10R + 6 l0) /
    (4R + 3 l0)) / <alpha_V>`` (alpha_V the mean volume growth rate); for imaged data
    (no parameters) the volume growth rate of its ``growth_rate`` field, else NaN."""
    params = run.params
    if params is not None:
        R, l0 = float(params.radius), float(params.l0)
        t_d = math.log((10.0 * R + 6.0 * l0) / (4.0 * R + 3.0 * l0)) / run.mean_growth_rate
        return math.log(2.0) / t_d
    return run.mean_growth_rate


def slow_limit_speed(alpha: float, gamma: float, rho_0: float, rho_t: float) -> float:
    """Main text eq. 2, ``c* = sqrt(2 alpha gamma) sqrt(1 - rho_0/rho_t)`` [µm/s].

    Uses :func:`verticalization.continuum.theory.slow_expansion_speed` when
    the continuum package is available (it is the same formula).
    """
    values = (alpha, gamma, rho_0, rho_t)
    if not all(isinstance(v, (int, float)) and math.isfinite(v) for v in values) \
            or alpha <= 0 or gamma <= 0 or rho_0 <= 0 or rho_t <= rho_0:
        return math.nan
    try:
        from ..continuum import ContinuumParams
        from ..continuum.theory import slow_expansion_speed

        p = ContinuumParams(alpha=alpha, beta=2.0 * alpha, xi=0.5, gamma=gamma, rho0=rho_0,
                            rho_t=rho_t)
        return float(slow_expansion_speed(p))
    except (ImportError, AttributeError, TypeError, ConfigError):
        # the continuum package is absent or changed: the same closed form, written here
        return math.sqrt(2.0 * alpha * gamma) * math.sqrt(1.0 - rho_0 / rho_t)


def wave_speed(alpha, beta, xi, gamma, rho_0, rho_t) -> float:
    """Travelling-wave speed of the continuum model [µm/s], NaN if it cannot be computed."""
    try:
        from ..continuum import ContinuumParams
        from ..continuum.theory import travelling_wave_speed

        p = ContinuumParams(alpha=float(alpha), beta=float(beta), xi=float(xi),
                            gamma=float(gamma), rho0=float(rho_0), rho_t=float(rho_t))
        return float(travelling_wave_speed(p))
    except (ImportError, AttributeError, ConfigError, ValueError, TypeError, RuntimeError):
        return math.nan


def beta_from_decay(mu: float, c: float, alpha: float, gamma: float, xi: float) -> float:
    """beta [1/s] with ``gamma mu² + (c - gamma beta xi / c) mu + alpha - beta = 0``.

    ``mu`` [1/µm] the interior decay rate of rho_h, ``c`` [µm/s] the speed,
    ``gamma`` [µm²/s]; i.e. ``beta = (gamma mu² + c mu + alpha) / (1 + gamma xi mu / c)``.
    """
    if not all(math.isfinite(v) for v in (mu, c, alpha, gamma, xi)) or c <= 0:
        return math.nan
    return (gamma * mu**2 + c * mu + alpha) / (1.0 + gamma * xi * mu / c)


def cell_drag(params, length: float) -> float:
    """Translational friction of a horizontal cell at rest [pN s/µm]: ``eta0 l + eta1 A0/R``."""
    if params is None or not math.isfinite(length):
        return math.nan
    from ..abm.surface import contact_moments

    R = params.radius
    a0 = contact_moments(R - params.delta0, 0.0, float(length), R,
                         params.adhesion_cutoff * R)[0]
    return float(params.eta0 * length + params.eta1 * a0 / R)


def _smooth3(y: np.ndarray) -> np.ndarray:
    pad = np.concatenate(([y[0]], y, [y[-1]]))
    return (pad[:-2] + pad[1:-1] + pad[2:]) / 3.0


class ContinuumFit(Analysis):
    """rho_0, lambda, rho_t, xi, beta and the predicted c* from agent-based runs.

    Parameters
    ----------
    window, duration : time window [s] (default the last ``duration`` = 30 min).
    interface_threshold : interface detection.
    peak_window : width of the annulus around the rho_h peak for rho_t [µm].
    decay_depth : depth of the interior over which rho_h is fitted [µm].
    expansion : keyword arguments of the :class:`.expansion.ExpansionSpeed`.
    surface_tolerance : surface cells.

    Results: ``groups`` (one dict per group of replicate runs, keys as in the
    module docstring, rates in 1/s, speeds in µm/s, densities in 1/µm²,
    pressures in pN/µm, lambda in pN µm), ``lambda_phi`` [pN/µm] and
    ``lambda_phi_se``, ``phi_0`` and ``phi_0_se``, ``fit_points`` ('groups'
    or 'frames').
    """

    def __init__(self, window: tuple[float, float] | None = None,
                 duration: float = 30.0 * 60.0, interface_threshold: float = 0.2,
                 peak_window: float = 2.0, decay_depth: float = 8.0,
                 expansion: dict | None = None, surface_tolerance: float | None = 0.25,
                 durations=None, n_boot: int = 200, seed: int = 0) -> None:
        self.window = check_window("window", window)
        self.duration = check_positive("duration", duration, "s")
        self.interface_threshold = check_fraction("interface_threshold", interface_threshold)
        self.peak_window = check_positive("peak_window", peak_window, "µm")
        self.decay_depth = check_positive("decay_depth", decay_depth, "µm")
        self.expansion = dict(expansion or {})
        self.surface_tolerance = surface_tolerance
        if durations is None:
            durations = (2.0 * self.duration / 3.0, self.duration, 1.5 * self.duration)
        self.durations = tuple(sorted({check_positive("durations", float(d), "s")
                                       for d in durations} | {self.duration}))
        if isinstance(n_boot, bool) or not isinstance(n_boot, int) or n_boot < 0:
            raise ConfigError(f"n_boot={n_boot!r} must be an integer >= 0")
        self.n_boot = n_boot
        self.seed = seed

    # --- per run -------------------------------------------------------------------------
    def _frames(self, run: RunData, xi: float, duration: float) -> dict:
        """Per-frame interior and threshold-window quantities of one run."""
        p_int, phi_int, phi_t, rho_t, p_t, hl, ah, r_i_all = [], [], [], [], [], [], [], []
        window = self.window if self.window is not None and duration == self.duration \
            else run.last_window(duration)
        for k in run.frames_in(window):
            k = int(k)
            lay = frame_layers(run, k, self.surface_tolerance, 1.0, self.interface_threshold)
            cells = run.frame(k)
            sub = {n: cells[n][lay["keep"]] for n in ("length", "director")}
            r, vert = lay["r"], lay["vertical"]
            hl.append(sub["length"][~vert])
            fp = stadium_area(sub["length"], sub["director"], run.radius)
            ah.append(fp[~vert])
            has_f = "force_inplane_sum" in cells
            p = surface_pressure({**sub, "force_inplane_sum":
                                  cells["force_inplane_sum"][lay["keep"]]}, run.radius) \
                if has_f else np.full(r.size, np.nan)
            r_i = lay["interface"]
            r_i_all.append(r_i)
            if math.isfinite(r_i) and r_i > 0:
                inside = r < r_i
                area = float(annulus_area(run.substrate, 0.0, r_i))
                p_int.append(float(np.mean(p[inside])) if inside.any() else math.nan)
                phi_int.append(float(fp[inside].sum() / area))
            if not (~vert).any():
                continue
            edges = np.arange(0.0, r.max() + 1.0 + 1e-9, 1.0)
            ann = annulus_area(run.substrate, edges[:-1], edges[1:])
            rho_h = np.histogram(r[~vert], bins=edges)[0] / ann
            c = 0.5 * (edges[1:] + edges[:-1])
            r_pk = float(c[int(np.argmax(_smooth3(rho_h)))])
            lo, hi = max(r_pk - 0.5 * self.peak_window, 0.0), r_pk + 0.5 * self.peak_window
            sel = (r >= lo) & (r < hi)
            area = float(annulus_area(run.substrate, lo, hi))
            rho_t.append(((~vert & sel).sum() + xi * (vert & sel).sum()) / area)
            phi_t.append(float(fp[sel].sum() / area))
            p_t.append(float(np.mean(p[sel & ~vert])) if (sel & ~vert).any() else math.nan)
        cat = (lambda a: np.concatenate(a) if a else np.zeros(0))
        return {"p_int": np.asarray(p_int, float), "phi_int": np.asarray(phi_int, float),
                "phi_t": np.asarray(phi_t, float), "rho_t": np.asarray(rho_t, float),
                "p_t": np.asarray(p_t, float), "hl": cat(hl), "ah": cat(ah),
                "r_i": np.asarray(r_i_all, float)}

    # --- per group ----------------------------------------------------------------------
    def _group(self, runs: list[RunData], notes: list[str], label: str) -> dict:
        prof = RadialProfiles(dr=1.0, window=self.window, duration=self.duration, shift=True,
                              r_range=(-self.decay_depth - 2.0, 10.0),
                              interface_threshold=self.interface_threshold,
                              surface_tolerance=self.surface_tolerance).compute(runs)
        xi = prof.xi
        xi_used = xi if math.isfinite(xi) else 0.0
        per_run = {d: [self._frames(r, xi_used, d) for r in runs] for d in self.durations}
        main = per_run[self.duration]
        for run, fr in zip(runs, main):
            ok = np.isfinite(fr["r_i"])
            if not ok.any():
                notes.append(f"{label}: {run.name} has no mixed interior in the fit window "
                             "(run too short to verticalize): no interior point")
            elif np.nanmean(fr["r_i"]) < self.decay_depth:
                notes.append(f"{label}: {run.name}'s mixed interior (r_i = "
                             f"{np.nanmean(fr['r_i']):.1f} µm) is smaller than the "
                             f"{self.decay_depth:g} µm needed for an isobaric interior and "
                             "the decay fit")
        sel = (prof.r < 0) & (prof.r > -self.decay_depth) & np.isfinite(prof.rho_h) & \
            (prof.rho_h > 0)
        slope = linear_fit(prof.r[sel], np.log(prof.rho_h[sel]))[0] if sel.sum() >= 2 \
            else math.nan
        speed = ExpansionSpeed(**self.expansion).compute(runs)
        c = speed.mean_speed
        alpha = mean_sem([number_rate(r) for r in runs])[0]
        alpha_v = mean_sem([r.mean_growth_rate for r in runs])[0]
        params = runs[0].params
        hl = np.concatenate([fr["hl"] for fr in main])
        ah = np.concatenate([fr["ah"] for fr in main])
        l_h = float(hl.mean()) if hl.size else math.nan
        a_h = float(ah.mean()) if ah.size else math.nan
        pool = (lambda key: np.concatenate([fr[key] for fr in main]))
        mean = (lambda v: mean_sem(v)[0])
        phi_int = mean(pool("phi_int"))
        if math.isfinite(phi_int) and phi_int > 1.0:
            notes.append(f"{label}: interior footprint fraction phi_int = {phi_int:.3f} > 1 "
                         "(the footprints of the compressed soft cells overlap, or the interior is "
                         "mis-detected): not a physical area fraction")
        return {
            "l0_um": runs[0].l0, "label": label, "n_runs": len(runs), "xi": xi,
            "mu_per_um": slope,
            "mu_isobaric_per_um": (alpha * xi / (c * (1.0 - xi))
                                   if c > 0 and 0 < xi < 1 else math.nan),
            "horizontal_footprint_um2": a_h, "phi_int": phi_int,
            "rho_int": phi_int / a_h, "p_int": mean(pool("p_int")),
            "phi_t": mean(pool("phi_t")), "rho_t": mean(pool("phi_t")) / a_h,
            "rho_t_count": mean(pool("rho_t")), "p_t": mean(pool("p_t")),
            "alpha_per_s": alpha, "alpha_volume_per_s": alpha_v,
            "c_measured_um_per_s": c, "c_measured_sem_um_per_s": speed.speed_error,
            "c_measured_runs_um_per_s": np.asarray(speed.speeds, float),
            "mean_horizontal_length_um": l_h, "drag_per_cell": cell_drag(params, l_h),
            "_points": (pool("phi_int"), pool("p_int")),
            "_per_run": per_run,
        }

    def compute(self, data) -> "ContinuumFit":
        runs = [r for r in as_runs(data) if r.n_frames]
        if not runs:
            raise ConfigError("ContinuumFit needs at least one run with frames")
        notes: list[str] = []
        grouped = group_runs(runs)
        labels = group_labels(grouped)
        groups = [self._group(g, notes, lab) for g, lab in zip(grouped, labels)]
        if len(groups) >= 2:
            x = np.array([g["phi_int"] for g in groups])
            y = np.array([g["p_int"] for g in groups])
            kind = "groups"
        else:
            x, y = groups[0]["_points"]
            kind = "frames"
        lam, icpt, lam_se, icpt_se = linear_fit(x, y)
        ok = math.isfinite(lam) and lam != 0
        phi0 = -icpt / lam if ok else math.nan
        phi0_se = abs(icpt_se / lam) if ok else math.nan
        n_pts = int(np.sum(np.isfinite(x) & np.isfinite(y)))
        if kind == "groups" and n_pts == 2:
            notes.append("the pressure-density line goes through two points (two groups): "
                         "lambda and phi_0 have no error estimate; add a third l0")
        elif n_pts < 2:
            notes.append("the pressure-density fit has fewer than two points: no lambda")
        if kind == "frames":
            notes.append("one group only: lambda and phi_0 come from the scatter of single "
                         "frames of one condition (poorly conditioned); the Supplement fits "
                         "one point per l0")
        if math.isfinite(lam) and lam <= 0:
            notes.append(f"lambda_phi = {lam:.1f} pN/µm <= 0: the interior pressure does not "
                         "rise with the footprint fraction; the continuum prediction is void")
        for g in groups:
            g.update(self._predict(g, lam, phi0))
        self._bootstrap(groups, len(groups) >= 2)
        self._groups = groups
        self._notes = notes
        self._fit = (lam, lam_se, phi0, phi0_se, kind, x, y)
        return self._done()

    @staticmethod
    def _predict(g: dict, lam: float, phi0: float) -> dict:
        """Continuum quantities of one group for the line ``p = lam (phi - phi0)``."""
        a_h = g["horizontal_footprint_um2"]
        lam_g = lam * a_h
        rho0 = phi0 / a_h
        gamma = lam_g / g["drag_per_cell"] if lam_g > 0 else math.nan
        c, alpha, xi = g["c_measured_um_per_s"], g["alpha_per_s"], g["xi"]
        beta = beta_from_decay(g["mu_per_um"], c, alpha, gamma, xi)
        phi_tp = phi0 + g["p_t"] / lam if math.isfinite(lam) and lam > 0 else math.nan
        rho_tp = phi_tp / a_h
        wave = (lambda rt: wave_speed(alpha, beta, xi, gamma, rho0, rt)
                if math.isfinite(beta) and beta > 0 else math.nan)
        return {
            "lambda_pN_um": lam_g, "rho_0": rho0, "phi_0": phi0,
            "gamma_um2_per_s": gamma, "beta_per_s": beta,
            "friction_per_area_pN_s_per_um3": g["drag_per_cell"] / a_h,
            "regime": _regime(alpha, beta, xi),
            "phi_t_pressure": phi_tp, "rho_t_pressure": rho_tp,
            "c_slow_um_per_s": slow_limit_speed(alpha, gamma, rho0, g["rho_t"]),
            "c_slow_pressure_um_per_s": slow_limit_speed(alpha, gamma, rho0, rho_tp),
            "c_wave_um_per_s": wave(g["rho_t"]),
            "c_wave_pressure_um_per_s": wave(rho_tp),
        }

    def _bootstrap(self, groups: list[dict], across: bool) -> None:
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # empty windows give NaN
            self._bootstrap_inner(groups, across)

    def _bootstrap_inner(self, groups: list[dict], across: bool) -> None:
        """Bootstrap SE and 16-84% range of eq. 2's c* and of the travelling-wave speed
        (both rho_t readings): runs resampled with replacement within each group and one
        fit window drawn from ``durations`` per replicate; the line refitted each time.  The
        wave speed of a replicate also takes the replicate's gamma, rho_0 and rho_t, and beta
        from the decay rate mu (fixed: the profile is not refitted) with the mean measured
        speed of the replicate's runs; a replicate without a steady wave (beta <= alpha, or
        rho_t <= rho_0) is left out of its SE and range and counted in ``*_void_share``."""
        rng = np.random.default_rng(self.seed)
        reps = {key: [[] for _ in groups] for key in ("c_slow", "c_slow_pressure", "c_wave",
                                                       "c_wave_pressure")}
        for _ in range(self.n_boot):
            d = self.durations[int(rng.integers(len(self.durations)))]
            pts, picks, speeds = [], [], []
            for g in groups:
                fr = g["_per_run"][d]
                idx = rng.integers(len(fr), size=len(fr))
                pick = [fr[i] for i in idx]
                picks.append(pick)
                c_runs = np.asarray(g["c_measured_runs_um_per_s"], float)
                speeds.append(float(np.nanmean(c_runs[idx])) if c_runs.size == len(fr)
                              else g["c_measured_um_per_s"])
                pool = (lambda key: np.concatenate([f[key] for f in pick]))
                pts.append((pool("phi_int"), pool("p_int"), pool("phi_t"), pool("p_t")))
            if across:
                x = np.array([np.nanmean(p[0]) if p[0].size else np.nan for p in pts])
                y = np.array([np.nanmean(p[1]) if p[1].size else np.nan for p in pts])
            else:
                x, y = pts[0][0], pts[0][1]
            with np.errstate(invalid="ignore"):
                lam, icpt = linear_fit(x, y)[:2]
            phi0 = -icpt / lam if math.isfinite(lam) and lam != 0 else math.nan
            for k, (g, p) in enumerate(zip(groups, pts)):
                a_h = g["horizontal_footprint_um2"]
                lam_g = lam * a_h
                gamma = lam_g / g["drag_per_cell"] if lam_g > 0 else math.nan
                phi_t = np.nanmean(p[2]) if p[2].size else math.nan
                p_t = np.nanmean(p[3]) if p[3].size else math.nan
                rho_tp = (phi0 + p_t / lam) / a_h if lam > 0 else math.nan
                reps["c_slow"][k].append(slow_limit_speed(g["alpha_per_s"], gamma,
                                                          phi0 / a_h, phi_t / a_h))
                reps["c_slow_pressure"][k].append(slow_limit_speed(g["alpha_per_s"], gamma,
                                                                   phi0 / a_h, rho_tp))
                alpha, xi = g["alpha_per_s"], g["xi"]
                beta = beta_from_decay(g["mu_per_um"], speeds[k], alpha, gamma, xi)
                for key, rt in (("c_wave", phi_t / a_h), ("c_wave_pressure", rho_tp)):
                    ok = all(math.isfinite(x) for x in (beta, gamma, phi0, rt)) and beta > 0
                    reps[key][k].append(wave_speed(alpha, beta, xi, gamma, phi0 / a_h, rt)
                                        if ok else math.nan)
        for key, per_group in reps.items():
            for g, values in zip(groups, per_group):
                v = np.asarray(values, float)
                if key.startswith("c_slow"):
                    # eq. 2 is void (NaN) where rho_t <= rho_0: count those as c* = 0
                    v = np.where(np.isnan(v), 0.0, v)
                else:
                    v = v[np.isfinite(v)]  # no steady wave: left out, counted below
                g[f"{key}_se_um_per_s"] = float(v.std(ddof=1)) if v.size > 1 else math.nan
                g[f"{key}_lo_um_per_s"], g[f"{key}_hi_um_per_s"] = (
                    (float(np.percentile(v, 16)), float(np.percentile(v, 84))) if v.size
                    else (math.nan, math.nan))
                g[f"{key}_void_share"] = float(np.mean(np.isnan(np.asarray(values, float))))

    @result
    def groups(self) -> list[dict]:
        """Per group of replicates: the measured and derived quantities (module docstring)."""
        return [{k: v for k, v in g.items() if not k.startswith("_")} for g in self._groups]

    @result
    def notes(self) -> list[str]:
        """Unphysical or under-determined parts of the fit, one line each."""
        return list(self._notes)

    def summary(self) -> dict:
        """The fit across groups as a JSON-ready dict (lambda_phi is the Supplement's
        lambda in pN/µm: its density is the dimensionless footprint fraction)."""
        self._require()
        return {"lambda_phi_pN_per_um": self.lambda_phi, "lambda_phi_se": self.lambda_phi_se,
                "phi_0": self.phi_0, "phi_0_se": self.phi_0_se, "fit_points": self.fit_points,
                "notes": self.notes, "bootstrap": {"n": self.n_boot, "durations_min":
                                                   [d / 60.0 for d in self.durations]},
                "paper": {"lambda_chosen_pN_per_um": 360.0, "lambda_chosen_is": "Y R with "
                          "Y = 450 Pa, R = 0.8 µm (the Supplement's second, chosen value; its "
                          "fitted value is not printed)", "alpha_per_h_printed": 1.4,
                          "alpha_per_h_log2_over_35min": math.log(2.0) / (35.0 / 60.0),
                          "eta_fitted_Pa_s": 1.0e5}}

    @result
    def lambda_phi(self) -> float:
        """Slope of p_int versus the interior area fraction phi_int [pN/µm]."""
        return self._fit[0]

    @result
    def lambda_phi_se(self) -> float:
        return self._fit[1]

    @result
    def phi_0(self) -> float:
        """Area fraction at zero pressure (close packing) from the fit."""
        return self._fit[2]

    @result
    def phi_0_se(self) -> float:
        return self._fit[3]

    @result
    def fit_points(self) -> str:
        """'groups' (one point per group of runs) or 'frames' (one group: per frame)."""
        return self._fit[4]

    def plot(self, ax=None):
        """p_int versus phi_int with the linear fit (Supplementary Fig. 13a)."""
        self._require()
        ax = new_axes(ax)
        lam, _, rho0, _, kind, x, y = self._fit
        ax.plot(x, y, "o", color="k", ms=4 if kind == "groups" else 2.5,
                label="groups of runs" if kind == "groups" else "frames")
        if kind == "groups":
            for k, (g, xi_, yi) in enumerate(zip(self._groups, x, y)):
                if math.isfinite(g["l0_um"]) and math.isfinite(xi_) and math.isfinite(yi):
                    # below-right of the marker, alternating with above-left: neighbours
                    # along the line do not collide and no label sits on a marker
                    right = k % 2 == 0
                    ax.annotate(rf"$\ell_0$ = {g['l0_um']:g} µm", (xi_, yi), fontsize=7,
                                xytext=(8, -12) if right else (-8, 8),
                                textcoords="offset points", ha="left" if right else "right",
                                va="center", color="0.3")
            ax.margins(x=0.12, y=0.12)
        if math.isfinite(lam) and math.isfinite(rho0):
            xx = np.linspace(min(np.nanmin(x), rho0), np.nanmax(x), 20)
            ax.plot(xx, lam * (xx - rho0), "--", color="0.4",
                    label=rf"$\lambda_\phi$ = {lam:.0f} pN/µm, $\phi_0$ = {rho0:.2f}")
        ax.set_xlabel(r"interior footprint fraction $\phi_{int}$")
        ax.set_ylabel(r"interior pressure $p_{int}$ [pN/µm]")
        ax.legend(fontsize=7, frameon=False)
        return ax


def _regime(alpha: float, beta: float, xi: float) -> str | None:
    if not all(math.isfinite(v) for v in (alpha, beta, xi)):
        return None
    if alpha >= beta:
        return "no-steady-front"
    return "isobaric" if alpha < beta * (1.0 - xi) else "non-isobaric"
