"""The engine's layout, declared once: per-cell columns, integrator slots, parameters,
contact diagnostics and event rows.

Everything the compiled loop stores is declared here as ``(name, width, unit, meaning)``
rows, and everything else is derived from these declarations:

* the integer column offsets the kernels use (``C_*``, ``I_*``, ``S_*``, ``R_*``, ``P_*``,
  ``D_*`` and the event offsets ``EV_*``, module constants, frozen into the compiled code);
* the parameter vector (:func:`pack_params` fills each slot from its declared function of
  :class:`~verticalization.params.ModelParams`);
* the values a newborn cell's bookkeeping columns start from (``init`` of each column);
* the checkpoint contents (:meth:`Layout.describe`: the checkpoint stores its layout, and
  a resume maps columns by name);
* the trajectory file's event columns (:data:`EVENT_COLUMNS`, read by
  :mod:`verticalization.io.layout`) and the event tables of :class:`~.simulation.Simulation`.

Adding a per-cell field, a parameter or an event column is therefore a change of one
declaration here (plus, of course, the kernel that computes it).  A :class:`Layout` may be
*extended* by appending columns (:meth:`Layout.extended`): the offsets of the declared
columns do not move, so the compiled kernels work unchanged on the wider arrays and carry
the extra columns through division (as their ``init`` value), removal and checkpoints.

The engine state travels through the compiled code as one :class:`State` (a named tuple
of arrays, which numba compiles as a record): the driver and every piece of the step loop
take it whole instead of twenty positional arrays.

Compiled caches: numba's on-disk cache key does not cover imported constants, so
:func:`verticalization._jit.kernel` adds a hash of this sub-package's sources to it; an
edit here recompiles the kernels once.

This module imports neither numba nor the kernels, so the file layer can read it cheaply.
"""

from __future__ import annotations

import hashlib
import json
import math
from typing import Any, Callable, NamedTuple

import numpy as np

__all__ = ["Column", "Layout", "ENGINE", "State", "EVENT_COLUMNS", "EVENT_KINDS",
           "PARAMETERS", "pack_params", "LAW_CODES", "SURFACE_LAW_CODES", "INTEGRATOR_CODES",
           "SUBSTRATE_CODES"]


class Column(NamedTuple):
    """One declared column: ``width`` consecutive slots named ``name``."""

    name: str
    width: int
    unit: str
    meaning: str
    init: float = 0.0      # value of a newborn cell (per-cell columns only)
    dtype: str = "f8"      # event columns: "f8" or "i8" (stored as float64 in the buffers)


# --- per-cell bookkeeping (float64 table ``cf``) ---------------------------------------------
CELL_FLOAT = (
    Column("growth_rate", 1, "1/s", "volume growth rate alpha"),
    Column("birth_time", 1, "s", "time of birth"),
    Column("division_time", 1, "s", "time at which l reaches the division length"),
    Column("peak_force", 1, "pN", "largest in-plane contact-force sum since the cell was "
           "armed (-1: none yet)", init=-1.0),
    Column("peak_time", 1, "s", "time of that peak"),
    Column("peak_position", 3, "µm", "centre at the peak"),
    Column("peak_length", 1, "µm", "cylinder length at the peak"),
    Column("peak_pressure", 1, "pN/µm", "force sum / footprint perimeter at the peak"),
    Column("peak_torque", 1, "pN µm", "contact torque |F_n,z| sqrt(1 - n_z²) at the peak"),
    Column("peak_nz", 1, "-", "|n_z| at the peak"),
    Column("external_force", 3, "pN", "external load added to F_r (set_external_force)"),
    Column("external_director_force", 3, "pN µm", "external load added to F_n"),
    Column("trace_next", 1, "s", "time of the next trace sample (recorder, .events)"),
    Column("trace_stop", 1, "s", "end of the trace after the event (-1: no trace open)",
           init=-1.0),
)

# --- per-cell integers (int64 table ``ci``) --------------------------------------------------
CELL_INT = (
    Column("id", 1, "-", "stable cell id"),
    Column("parent", 1, "-", "id of the mother (-1: none)", init=-1),
    Column("reoriented", 1, "-", "0: armed, 1: reorientation logged, 2: born tilted "
           "(armed once |n_z| <= 0.25)"),
    Column("trace_head", 1, "-", "ring-buffer slot of the next trace sample"),
    Column("trace_count", 1, "-", "trace samples held in the ring buffer"),
    Column("contact_count", 1, "-", "contact records held (at the force peak)"),
    Column("stiff", 1, "-", "rkc-ms: 1 while the cell is in the stiff set (held on its "
           "Euler path in the common step and always integrated again with substeps)"),
)

# --- integrator state: integers ``ist`` and reals ``rst`` --------------------------------
INT_STATE = (
    Column("n_cells", 1, "-", "number of live cells (rows 0..n-1)"),
    Column("next_id", 1, "-", "id of the next newborn cell"),
    Column("rebuild", 1, "-", "1: the pair list must be rebuilt before the next evaluation"),
    Column("k1_valid", 1, "-", "1: k1, the noise and the diagnostics belong to the state"),
    Column("n_pairs", 1, "-", "pairs in the list (or the size needed, with NEED_PAIRS)"),
    Column("steps", 1, "-", "accepted steps"),
    Column("rejected", 1, "-", "steps rejected by the error control"),
    Column("evaluations", 1, "-", "force evaluations"),
    Column("rebuilds", 1, "-", "pair-list builds"),
    Column("n_div_rows", 1, "-", "pending rows of the division buffer"),
    Column("n_rem_rows", 1, "-", "pending rows of the removal buffer"),
    Column("n_reo_rows", 1, "-", "pending rows of the reorientation buffer"),
    Column("err_cell", 1, "-", "slot of the cell that failed (ERR_NAN)"),
    Column("err_what", 1, "-", "what failed: 0 position, 1 director"),
    Column("list_stale", 1, "-", "trial steps abandoned because a stage left the region "
           "where the pair list is complete"),
    Column("pair_checks", 1, "-", "evaluations checked against brute force (debug mode)"),
    Column("missed_pairs", 1, "-", "pairs within range missing from the list at a checked "
           "evaluation (debug mode; 0 by construction)"),
    Column("list_fresh", 1, "-", "1: the pair list was built at the current state"),
    Column("rho_age", 1, "-", "RKC: accepted steps left before the spectral radius is "
           "estimated again (0: at the next step)"),
    Column("n_trace_rows", 1, "-", "pending rows of the trace buffer"),
    Column("n_contact_rows", 1, "-", "pending rows of the contact-record buffer"),
    Column("track_pending", 1, "-", "1: event tracking of the current state not finished "
           "(it stopped to flush the trace buffers)"),
    Column("contacts_dropped", 1, "-", "contacts beyond the record's capacity, not recorded"),
    Column("refined", 1, "-", "rkc-mr: accepted steps whose fast cells were integrated "
           "again with substeps"),
    Column("subset_evaluations", 1, "-", "rkc-mr: evaluations of the fast cells alone"),
    Column("subset_cells", 1, "-", "rkc-mr: cells over all subset evaluations (over the "
           "colony size: the equivalent force evaluations)"),
    Column("widened", 1, "-", "rkc-mr: refinements repeated with a wider fast set after "
           "the halo check"),
    Column("stiff_estimates", 1, "-", "rkc-ms: estimates of the stiff set so far"),
    Column("split_steps", 1, "-", "rkc-ms: accepted steps whose common step held a stiff set "
           "on its Euler path"),
)
REAL_STATE = (
    Column("time", 1, "s", "simulated time"),
    Column("dt", 1, "s", "next trial step"),
    Column("error", 1, "-", "error ratio of the last trial step"),
    Column("spectral_radius", 1, "1/s", "RKC: estimate of the Jacobian's spectral radius"),
    Column("accepted_dt", 1, "s", "RKC: size of the last accepted step (0: none yet)"),
    Column("accepted_error", 1, "-", "RKC: error ratio of the last accepted step"),
    Column("spectral_radius_slow", 1, "1/s", "rkc-ms: estimate over the cells outside the "
           "stiff set (it sets the common step's stages)"),
)

# --- contact diagnostics of an evaluation (``diag``) -----------------------------------------
DIAGNOSTICS = (
    Column("force_inplane_sum", 1, "pN", "sum over contacts of |in-plane contact force|"),
    Column("contact_force", 3, "pN", "net cell-cell force"),
    Column("contact_director_force", 3, "pN µm", "cell-cell part of F_n"),
    Column("n_contacts", 1, "-", "number of interacting pairs"),
)

# --- event rows (float64 buffers; ids stored exactly as floats) --------------------------
EVENTS = {
    "divisions": (
        Column("time", 1, "s", "time of division"),
        Column("parent", 1, "-", "id of the mother", dtype="i8"),
        Column("child_a", 1, "-", "id of the daughter at +shift n", dtype="i8"),
        Column("child_b", 1, "-", "id of the daughter at -shift n", dtype="i8"),
        Column("position", 3, "µm", "centre of the mother"),
        Column("director", 3, "-", "director of the mother"),
    ),
    "removals": (
        Column("time", 1, "s", "time of removal"),
        Column("id", 1, "-", "id of the cell", dtype="i8"),
        Column("position", 3, "µm", "centre"),
        Column("director", 3, "-", "director"),
        Column("length", 1, "µm", "cylinder length"),
    ),
    "reorientations": (
        Column("id", 1, "-", "id of the cell", dtype="i8"),
        Column("time", 1, "s", "time of the peak in-plane force"),
        Column("position", 3, "µm", "centre at the peak"),
        Column("length", 1, "µm", "cylinder length at the peak"),
        Column("force_inplane_sum", 1, "pN", "peak in-plane contact-force sum"),
        Column("pressure", 1, "pN/µm", "force sum / footprint perimeter at the peak"),
        Column("torque", 1, "pN µm", "contact torque at the peak"),
        Column("nz", 1, "-", "|n_z| at the peak"),
        Column("time_vertical", 1, "s", "when |n_z| first exceeded 0.25"),
    ),
    # The recorder (.events; settings .recording): per-event traces and contact records.
    "traces": (
        Column("id", 1, "-", "id of the reorienting cell", dtype="i8"),
        Column("time", 1, "s", "time of the sample"),
        Column("force_inplane_sum", 1, "pN", "sum over contacts of |in-plane contact force|"),
        Column("pressure", 1, "pN/µm", "force sum / footprint perimeter"),
        Column("torque", 1, "pN µm", "contact torque |F_n,z| sqrt(1 - n_z²)"),
        Column("nz", 1, "-", "|n_z|"),
    ),
    "contacts": (
        Column("id", 1, "-", "id of the reorienting cell", dtype="i8"),
        Column("neighbour", 1, "-", "id of the touching neighbour", dtype="i8"),
        Column("force", 1, "pN", "magnitude of the in-plane part of its contact force"),
        Column("angle", 1, "rad", "direction of that force from the cell's in-plane axis"),
        Column("position", 1, "µm", "point of application along the axis from the centre"),
    ),
}
EVENT_KINDS = tuple(EVENTS)

# --- model-variant codes ----------------------------------------------------------------------
#: Pair laws (parameter ``contact_law``); code 2 is the attractive test law of
#: :mod:`.forces` (not selectable from ModelParams).
LAW_CODES = {"exact": 0, "smooth": 1, "test_well": 2}
SURFACE_LAW_CODES = {"paper": 0}
INTEGRATOR_CODES = {"rkf45": 0, "rkc": 1, "rkc-mr": 2, "rkc-ms": 3}
SUBSTRATE_CODES = {"plane": 0, "sphere": 1, "cylinder": 2}


# --- parameters: slot name, unit, value from a ModelParams ----------------------------------
def _p(name: str, unit: str, value: Callable[[Any], float], meaning: str) -> tuple:
    return (Column(name, 1, unit, meaning), value)


PARAMETERS = (
    _p("radius", "µm", lambda p: p.radius, "cell radius R"),
    _p("E0", "Pa", lambda p: p.E0, "cell stiffness"),
    _p("E_cyl", "Pa", lambda p: p.E_cyl, "modulus of the cylindrical surface term"),
    _p("E_sph", "Pa", lambda p: p.E_sph, "modulus of the spherical surface term"),
    _p("sigma_cyl", "pN/µm", lambda p: p.sigma_cyl, "adhesion of the cylindrical term"),
    _p("sigma_sph", "pN/µm", lambda p: p.sigma_sph, "adhesion of the spherical term"),
    _p("adhesion_eps", "µm", lambda p: p.adhesion_cutoff * p.radius,
       "adhesion regularisation depth"),
    _p("eta0", "Pa s", lambda p: p.eta0, "ambient viscosity"),
    _p("eta1_over_R", "Pa s/µm", lambda p: p.eta1 / p.radius, "surface drag / R"),
    _p("pair_law", "-", lambda p: LAW_CODES[p.contact_law], "pair law code (LAW_CODES)"),
    _p("smooth_angle", "rad", lambda p: p.smooth_angle, "blending angle of the smooth law"),
    _p("skin", "µm", lambda p: p.skin * p.radius, "pair-list skin"),
    _p("atol", "µm", lambda p: p.atol, "absolute tolerance"),
    _p("rtol", "-", lambda p: p.rtol, "relative tolerance"),
    _p("dt_min", "s", lambda p: p.dt_min, "smallest step"),
    _p("dt_max", "s", lambda p: p.dt_max, "largest step"),
    _p("quasi_3d", "-", lambda p: 1.0 if p.quasi_3d else 0.0, "1: remove detached cells"),
    _p("l0", "µm", lambda p: p.l0, "birth length"),
    _p("division_length", "µm", lambda p: p.division_length, "division length"),
    _p("growth_rate", "1/s", lambda p: p.mean_growth_rate, "mean growth rate"),
    _p("growth_rate_sd", "1/s", lambda p: p.growth_noise * p.mean_growth_rate,
       "standard deviation of the growth rate"),
    _p("noise_force", "pN", lambda p: p.noise_force, "noise amplitude on F_r"),
    _p("noise_torque", "pN µm", lambda p: p.noise_torque, "noise amplitude on F_n"),
    _p("surface_law", "-", lambda p: SURFACE_LAW_CODES[p.surface_law],
       "surface law code (SURFACE_LAW_CODES)"),
    _p("integrator", "-", lambda p: INTEGRATOR_CODES[p.integrator],
       "stepper code (INTEGRATOR_CODES)"),
    _p("check_pairs", "-", lambda p: 0.0, "1: check the list against brute force at every "
       "evaluation (debug; Simulation.check_pairs)"),
    _p("list_guard", "-", lambda p: 1.0, "1: abandon trial steps whose stages leave the "
       "region where the list is complete (0 only to demonstrate the failure it prevents)"),
    _p("parallel_min", "-", lambda p: 128.0, "colonies of at least this many cells run the "
       "per-cell and per-pair loops as numba prange loops, on all threads (smaller ones "
       "serially: same results, less overhead)"),
    _p("reuse_end", "-", lambda p: 1.0, "1: the next step's first evaluation reuses the pair "
       "sums of the accepted step's end-point evaluation (RKC; same bits, one pair pass "
       "less per step; 0 only to check that)"),
    _p("well_depth", "pN µm", lambda p: 0.0, "depth of the attractive test law (tests only)"),
    _p("well_width", "µm", lambda p: 0.25 * p.radius, "width of the attractive test law"),
    _p("adhesion_cc", "pN/µm", lambda p: p.adhesion_cc, "cell-cell adhesion energy per "
       "contact area (0: none, the paper's model)"),
    # Run-level settings of the recorder (not model physics; set by the Simulation from
    # its recording.RecordSettings, these are placeholders).
    _p("record", "-", lambda p: 0.0, "1: record per-event traces and contact records"),
    _p("record_cadence", "s", lambda p: 2.0, "time between trace samples (0: every "
       "accepted step)"),
    _p("record_after", "s", lambda p: 600.0, "trace kept after |n_z| first exceeds 0.25"),
    _p("substrate", "-", lambda p: SUBSTRATE_CODES[p.substrate],
       "substrate shape code (SUBSTRATE_CODES; 0: the plane z = 0)"),
    _p("substrate_radius", "µm", lambda p: p.substrate_radius or 0.0,
       "radius of a curved substrate"),
    _p("substrate_side", "-", lambda p: 1.0 if p.substrate_side == "outside" else -1.0,
       "+1: cells outside the curved substrate (bead, fibre), -1: inside (droplet, tube)"),
    _p("hertz_c", "pN/µm^(3/2)", lambda p: p.E0 * math.sqrt(p.radius),
       "E0 R^(1/2), the prefactor of the Hertz pair law (derived, computed once)"),
)


class Layout:
    """Offsets and widths derived from column declarations.

    ``layout.offset(table, name)`` and ``layout.width(table)`` for the tables
    ``cell_float``, ``cell_int``, ``int_state``, ``real_state``, ``parameters``,
    ``diagnostics`` and each event kind.
    """

    def __init__(self, tables: dict[str, tuple[Column, ...]]) -> None:
        self.tables = {k: tuple(v) for k, v in tables.items()}
        self._offsets: dict[str, dict[str, int]] = {}
        self._widths: dict[str, int] = {}
        for table, cols in self.tables.items():
            off, pos = {}, 0
            for c in cols:
                if c.name in off:
                    raise ValueError(f"column {c.name!r} declared twice in {table}")
                off[c.name] = pos
                pos += c.width
            self._offsets[table] = off
            self._widths[table] = pos

    def offset(self, table: str, name: str) -> int:
        return self._offsets[table][name]

    def width(self, table: str) -> int:
        return self._widths[table]

    def columns(self, table: str) -> tuple[Column, ...]:
        return self.tables[table]

    def init_row(self, table: str) -> np.ndarray:
        """The row a newborn cell starts from (its declared ``init`` values)."""
        dtype = np.int64 if table == "cell_int" else np.float64
        row = np.zeros(self.width(table), dtype=dtype)
        for c in self.tables[table]:
            o = self.offset(table, c.name)
            row[o:o + c.width] = c.init
        return row

    def extended(self, **extra: tuple[Column, ...]) -> "Layout":
        """A layout with columns appended to some tables (offsets of the rest unchanged)."""
        tables = dict(self.tables)
        for table, cols in extra.items():
            tables[table] = tables[table] + tuple(cols)
        return Layout(tables)

    def extends(self, base: "Layout") -> bool:
        """Whether every table of ``base`` is a prefix of this one's."""
        return all(self.tables[t][:len(cols)] == cols for t, cols in base.tables.items())

    def describe(self) -> dict[str, list[list[Any]]]:
        """``{table: [[name, width], ...]}``: what a checkpoint stores to be read by name."""
        return {t: [[c.name, c.width] for c in cols] for t, cols in self.tables.items()}

    def fingerprint(self) -> str:
        return hashlib.sha256(json.dumps(self.describe(), sort_keys=True).encode()).hexdigest()


ENGINE = Layout({
    "cell_float": CELL_FLOAT, "cell_int": CELL_INT, "int_state": INT_STATE,
    "real_state": REAL_STATE, "parameters": tuple(c for c, _ in PARAMETERS),
    "diagnostics": DIAGNOSTICS, **EVENTS,
})

#: The trajectory file's event columns: ``{kind: {name: (trailing shape, dtype)}}``.
EVENT_COLUMNS: dict[str, dict[str, tuple[tuple[int, ...], np.dtype]]] = {
    kind: {c.name: (() if c.width == 1 else (c.width,), np.dtype(c.dtype)) for c in cols}
    for kind, cols in EVENTS.items()
}


def pack_params(p) -> np.ndarray:
    """The parameter vector (slots ``P_*``) of a :class:`~verticalization.params.ModelParams`."""
    return np.array([float(value(p)) for _, value in PARAMETERS])


# --- the constants the kernels use (derived; do not edit by hand) -----------------------------
def _o(table: str, name: str) -> int:
    return ENGINE.offset(table, name)


C_ALPHA, C_BIRTH, C_TDIV = _o("cell_float", "growth_rate"), _o("cell_float", "birth_time"), \
    _o("cell_float", "division_time")
C_PK_F, C_PK_T, C_PK_X = _o("cell_float", "peak_force"), _o("cell_float", "peak_time"), \
    _o("cell_float", "peak_position")
C_PK_L, C_PK_P = _o("cell_float", "peak_length"), _o("cell_float", "peak_pressure")
C_PK_TAU, C_PK_NZ = _o("cell_float", "peak_torque"), _o("cell_float", "peak_nz")
C_EXT = _o("cell_float", "external_force")
C_EXT_N = _o("cell_float", "external_director_force")
C_TR_NEXT, C_TR_STOP = _o("cell_float", "trace_next"), _o("cell_float", "trace_stop")
N_CF = ENGINE.width("cell_float")
I_ID, I_PARENT, I_REORIENTED = (_o("cell_int", k) for k in ("id", "parent", "reoriented"))
I_TR_HEAD, I_TR_COUNT, I_CREC = (_o("cell_int", k) for k in ("trace_head", "trace_count",
                                                            "contact_count"))
I_STIFF = _o("cell_int", "stiff")
N_CI = ENGINE.width("cell_int")
(S_N, S_NEXT_ID, S_REBUILD, S_K1, S_NPAIRS, S_STEPS, S_REJECTED, S_EVALS, S_REBUILDS,
 S_NDIV, S_NREM, S_NREO, S_ERR_CELL, S_ERR_WHAT, S_STALE, S_CHECKS, S_MISSED,
 S_FRESH, S_RHO_AGE, S_NTRACE, S_NCONTACT, S_TRACK, S_CDROP, S_REFINED, S_SUB_EVALS,
 S_SUB_CELLS, S_WIDENED, S_STIFF_EST, S_SPLIT) = (
    _o("int_state", c.name) for c in INT_STATE)
N_ISTATE = ENGINE.width("int_state")
R_T, R_DT, R_ERR, R_RHO, R_HACC, R_EACC, R_RHO_SLOW = (_o("real_state", c.name)
                                                       for c in REAL_STATE)
N_RSTATE = ENGINE.width("real_state")
(P_R, P_E0, P_ECYL, P_ESPH, P_SCYL, P_SSPH, P_EPS, P_ETA0, P_ETA1R, P_LAW, P_PHIC, P_SKIN,
 P_ATOL, P_RTOL, P_DTMIN, P_DTMAX, P_QUASI3D, P_L0, P_LDIV, P_ALPHA, P_ALPHA_SD, P_NOISE_F,
 P_NOISE_T, P_SURFACE, P_INTEGRATOR, P_CHECK, P_GUARD, P_PARMIN, P_REUSE, P_WELL_DEPTH,
 P_WELL_WIDTH, P_ADH_CC, P_RECORD, P_REC_CADENCE, P_REC_AFTER, P_SUBSTRATE, P_SUB_R,
 P_SUB_SIDE, P_HERTZ_C) = (
    _o("parameters", c.name) for c, _ in PARAMETERS)
N_PRM = ENGINE.width("parameters")
D_FSUM, D_FORCE, D_FN, D_NCONTACT = (_o("diagnostics", c.name) for c in DIAGNOSTICS)
N_DIAG = ENGINE.width("diagnostics")
EV_DIV, EV_REM, EV_REO, EV_TRACE, EV_CONTACT = (ENGINE.width(k) for k in EVENT_KINDS)
(EVD_TIME, EVD_PARENT, EVD_A, EVD_B, EVD_POS, EVD_DIR) = (
    _o("divisions", c.name) for c in EVENTS["divisions"])
(EVR_TIME, EVR_ID, EVR_POS, EVR_DIR, EVR_LEN) = (_o("removals", c.name) for c in EVENTS["removals"])
(EVO_ID, EVO_TIME, EVO_POS, EVO_LEN, EVO_FORCE, EVO_PRESSURE, EVO_TORQUE, EVO_NZ,
 EVO_TVERT) = (_o("reorientations", c.name) for c in EVENTS["reorientations"])
(EVT_ID, EVT_TIME, EVT_FORCE, EVT_PRESSURE, EVT_TORQUE, EVT_NZ) = (
    _o("traces", c.name) for c in EVENTS["traces"])
(EVC_ID, EVC_NB, EVC_FORCE, EVC_ANGLE, EVC_POS) = (_o("contacts", c.name)
                                                   for c in EVENTS["contacts"])
#: Values of a ring-buffer sample (``State.trace[i, slot]``, float32): time since the
#: cell's birth [s], force sum [pN], pressure [pN/µm], torque [pN µm], |n_z|.
TRACE_SAMPLE = 5
#: Values of a contact record (``State.contact_rec[i, k]``): neighbour id, force [pN],
#: angle [rad], position [µm].
CONTACT_RECORD = 4
#: ``I_REORIENTED`` value of a cell born with |n_z| > 0.25.
BORN_TILTED = 2


class State(NamedTuple):
    """The engine state as the compiled loop sees it (numba compiles it as a record).

    Shapes for capacity C, pair capacity P; rows ``0..n-1`` are live.  Units: µm, s.
    """

    pos: np.ndarray       # (C, 3) centres [µm]
    dirn: np.ndarray      # (C, 3) unit directors
    length: np.ndarray    # (C,) cylinder lengths [µm]
    cf: np.ndarray        # (C, width cell_float) bookkeeping (CELL_FLOAT)
    ci: np.ndarray        # (C, width cell_int) int64 (CELL_INT)
    cf_init: np.ndarray   # (width cell_float,) a newborn cell's row
    ci_init: np.ndarray   # (width cell_int,)
    ref_pos: np.ndarray   # (C, 3) state at the last pair-list build
    ref_dir: np.ndarray   # (C, 3)
    ref_len: np.ndarray   # (C,)
    ist: np.ndarray       # (N_ISTATE,) int64 (INT_STATE)
    rst: np.ndarray       # (N_RSTATE,) (REAL_STATE)
    prm: np.ndarray       # (N_PRM,) (PARAMETERS)
    rng: np.ndarray       # (4,) uint64 xoshiro256** state
    noise: np.ndarray     # (C, 6) fixed generalized forces of the current step
    diag: np.ndarray      # (C, N_DIAG) diagnostics of the latest k1 evaluation
    pairs: np.ndarray     # (P, 2) int32 pair list
    pair_start: np.ndarray  # (C + 1,) int64: cell i's pairs are pair_entry[start[i]:start[i+1]]
    pair_entry: np.ndarray  # (2P,) int64: 2 p + side (0: i of the pair, 1: j), ascending p
    pair_out: np.ndarray  # (P, 5, 3) scratch of the parallel assembly, read flat as PAIR_ROW
    #                       (11) doubles per pair: E, F_ri, F_ni, F_nj, |F_ri| in plane
    cell_buf: np.ndarray  # (C, 4) per-cell scratch (energies, errors, displacements)
    work: np.ndarray      # (10, C, 8) stages and scratch of the stepper
    stage_pos: np.ndarray  # (C, 3) the state a stepper evaluates at (contiguous, so one
    stage_dir: np.ndarray  # (C, 3)   compiled evaluation serves every stage)
    stage_len: np.ndarray  # (C,)
    ev_div: np.ndarray    # (E, EV_DIV) pending event rows
    ev_rem: np.ndarray    # (E, EV_REM)
    ev_reo: np.ndarray    # (E, EV_REO)
    trace: np.ndarray     # (C, L, TRACE_SAMPLE) float32 per-cell ring buffers (recorder)
    contact_rec: np.ndarray  # (C, K, CONTACT_RECORD) contact records at the force peak
    ev_trace: np.ndarray  # (E_t, EV_TRACE) pending trace rows
    ev_contact: np.ndarray  # (E_c, EV_CONTACT) pending contact-record rows
