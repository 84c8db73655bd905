"""Where a trajectory's data came from: a simulation, or an import (and what it gave).

An imported trajectory stores a complete parameter set (so that every analysis that
needs R runs on it), but most of those values were never part of the source: a
segmentation table has cells, not a doubling time, a seed or a contact law.
:func:`imported_from` says which values the source (or the user, at import) supplied, so
that ``info`` and ``render`` show those and nothing else.
"""

from __future__ import annotations

from typing import Any, Mapping

__all__ = ["IMPORT_KINDS", "imported_from", "source_label"]

#: ``meta["imported"]`` -> how the commands name the source.
IMPORT_KINDS = {"segmentation-csv": "segmentation CSV", "original-program": "original program"}


def imported_from(meta: Mapping[str, Any], params: Mapping[str, Any]) -> dict[str, Any] | None:
    """None for a simulated run; else ``kind`` (``segmentation CSV`` / ``original
    program``), ``source`` (the file imported), ``given`` (the parameters the source or
    the import supplied, ``{name: value}`` in the trajectory's units: µm, s, Pa) and
    ``unknown`` (the per-cell fields the source lacks)."""
    kind = meta.get("imported")
    if not kind:
        return None
    given: dict[str, Any] = {}
    if kind == "original-program":
        conv = meta.get("conversion", {})
        given = {"radius": conv.get("radius_um", params.get("radius")),
                 "doubling_time": conv.get("doubling_time_s", params.get("doubling_time")),
                 "division_length_R": conv.get("division_length_R"),
                 "E0": conv.get("E0_Pa"), "l0": params.get("l0")}
    else:
        # Files imported before the list of given values was stored: R is always given.
        for name in meta.get("given", ["radius"]):
            if name in params:
                given[name] = params[name]
    return {"kind": IMPORT_KINDS.get(str(kind), str(kind)), "source": meta.get("source"),
            "given": {k: v for k, v in given.items() if v is not None},
            "unknown": list(meta.get("unknown", [])), "ids": meta.get("ids")}


def source_label(info: Mapping[str, Any] | None) -> str:
    """``"imported from cells.csv (segmentation CSV)"``, or ``""`` for a simulation."""
    if not info:
        return ""
    return f"imported from {info['source']} ({info['kind']})"
