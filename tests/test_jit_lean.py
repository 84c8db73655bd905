"""``kernel(lean=True)``: the serial subset assembly without the per-iteration reference
counting of its inlined helpers' array aliases, with the same bits, serial, and numba's
warning about the missing prange filtered for the package's kernels only."""

from __future__ import annotations

import re
import warnings

import numpy as np
import pytest
from numba.core.errors import NumbaPerformanceWarning

from verticalization._jit import filter_lean_warning, kernel
from verticalization.abm import forces
from verticalization.abm.simulation import Simulation
from verticalization.params import preset


def _refcount_calls(dispatcher, name: str) -> int:
    """NRT_incref and NRT_decref calls in the kernel's own function (callees excluded)."""
    ir = "\n".join(dispatcher.inspect_llvm().values())
    own = [f for f in re.split(r"\ndefine ", ir)[1:]
           if re.search(rf"@_ZN\S*{len(name)}{name}B", f.split("\n", 1)[0])
           and "cpython" not in f.split("\n", 1)[0]]
    assert len(own) == 1
    return own[0].count("@NRT_incref") + own[0].count("@NRT_decref")


@pytest.fixture(scope="module")
def colony():
    sim = Simulation(preset("paper-3d"), seed=2)
    sim.advance_to(3.0 * 3600.0)
    return sim


def test_lean_subset_assembly_drops_the_aliases_and_keeps_the_bits(colony):
    st = colony.state()
    n = colony.n_cells
    idx = np.arange(0, n, 3, dtype=np.int64)
    plist = forces.subset_pairs(idx, idx.size, st.pair_start, st.pair_entry)
    source = forces.assemble_subset.py_func
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", NumbaPerformanceWarning)  # (compiled from here)
        plain = kernel(cache=False)(source)
        lean = kernel(cache=False, lean=True)(source)
        out = []
        for fn in (plain, lean):
            v = np.zeros_like(st.work[7])
            diag = np.zeros_like(st.work[9])
            buf = np.zeros_like(st.cell_buf)
            fn(st.stage_pos, st.stage_dir, st.stage_len, idx, idx.size, plist, st.pairs,
               st.pair_start, st.pair_entry, st.pair_out, st.prm, st.noise, v, diag, buf)
            out.append(np.concatenate([v[idx, :6], diag[idx], buf[idx]], axis=1))
    assert np.array_equal(out[0], out[1])
    assert np.abs(out[0][:, :6]).max() > 0.0
    arrays = 14   # the array arguments; the kernel adds one alias (the pair rows)
    n_plain = _refcount_calls(plain, "assemble_subset")
    n_lean = _refcount_calls(lean, "assemble_subset")
    # plain: the aliases of _pair_row's and _cell's arrays counted inside the loops too
    assert n_plain > 2 * (arrays + 1)
    assert n_lean <= 2 * (arrays + 1) < n_plain


def test_lean_kernel_stays_serial_with_the_serial_bits():
    def total(a, n):
        return a[:n].sum() + (a[:n] * 2.0).sum()   # a reduction and an array expression

    rng = np.random.default_rng(7)
    a = rng.normal(size=10007)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", NumbaPerformanceWarning)
        lean = kernel(cache=False, lean=True)(total)
        plain = kernel(cache=False)(total)
        assert lean(a, a.size) == plain(a, a.size)


def test_only_the_packages_no_prange_warning_is_filtered():
    text = ("\nThe keyword argument 'parallel=True' was specified but no transformation for "
            "parallel execution was possible.\n\nFile \"{}\", line 12:")
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        filter_lean_warning()   # (every compilation of a kernel does this first)
        for where in ("src/verticalization/abm/forces.py", "mine/model.py"):
            warnings.warn(NumbaPerformanceWarning(text.format(where)))
    assert [str(w.message) for w in seen] == [text.format("mine/model.py")]
