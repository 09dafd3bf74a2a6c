"""Grids over (L/x0, load ratio): process pool, serial and Dask paths agree; theory ranges attached."""

from __future__ import annotations

import numpy as np
import pytest

from eqopt import builtin_scene
from eqopt.continuation.grids import grid, load_grid

_COMPARE = ("index", "value", "direction", "status", "regime", "kinks", "contacts", "branch_jump")


def _need_nlp():
    """Every back-end ships with eqopt: a missing one is a broken install and must fail, not skip."""
    from eqopt.solvers import get_backend
    get_backend("nlp")


def _scene():
    return builtin_scene("tent").replace(segments=24)


VALUES = np.linspace(0.2, 1.0, 5)
LENGTHS = [1.2, 1.5]


def _same(a, b):
    assert a.lengths == b.lengths and a.values == b.values
    for la, lb in zip(a.lines, b.lines):
        assert len(la) == len(lb)
        for ra, rb in zip(la, lb):
            for c in _COMPARE:
                assert getattr(ra, c) == getattr(rb, c), c
            # identical computations in other processes: same floats up to BLAS threading noise
            assert ra.sag == pytest.approx(rb.sag, rel=1e-9, abs=1e-12)
            assert ra.min_tension == pytest.approx(rb.min_tension, rel=1e-7, abs=1e-9)


@pytest.fixture(scope="module")
def serial():
    _need_nlp()
    return grid(_scene(), "h", VALUES, LENGTHS, method="nlp", workers=1, progress=False, exact_ranges=False)


def test_grid_matrices_and_ranges(serial):
    mat = serial.regime_matrix()
    assert mat.shape == (2, 5)
    assert all(v in ("smooth", "kinked", "self_contact") for v in mat.ravel())
    # well below the Corollary 3 range (x0/L, 1) the tent hangs free; at h/g = 1 it self-contacts
    # (smooth vs kinked at N = 24 is the kink detector's business, not asserted here)
    assert mat[1, 0] != "self_contact" and mat[1, -1] == "self_contact"
    assert serial.matrix("contacts")[1, 0] == 0 and serial.matrix("contacts")[1, -1] > 0
    assert serial.matrix("sag").shape == (2, 5) and np.isfinite(serial.matrix("sag")).all()
    for L, r in zip(serial.lengths, serial.ranges):
        # Corollary 3 (eqopt.theory): no smooth solution for x0/L < h/g < 1
        assert r["corollary"] == pytest.approx((1.0 / L, 1.0)) and r["exact"] is None


def test_process_pool_matches_serial(serial, tmp_path):
    par = grid(_scene(), "h", VALUES, LENGTHS, method="nlp", workers=2, out=tmp_path, progress=False,
               exact_ranges=False)
    assert par.backend.startswith("processes")
    _same(serial, par)
    back = load_grid(tmp_path)
    _same(par, back)
    assert (tmp_path / "grid.csv").read_text().count("\n") == 1 + 2 * 5


@pytest.mark.dask
# processes=True (a local cluster of worker processes, ~1.5 s of CPU to start) in the slow set; threads by default
@pytest.mark.parametrize("processes", [False, pytest.param(True, marks=pytest.mark.slow)])
def test_dask_matches_process_path(serial, processes):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(processes=processes, n_workers=2, threads_per_worker=1,
                                  dashboard_address=None) as cluster:
        res = grid(_scene(), "h", VALUES, LENGTHS, method="nlp", scheduler=cluster.scheduler_address,
                   progress=False, exact_ranges=False)
    assert res.backend == "dask"
    _same(serial, res)


def test_grid_rejects_bad_input():
    with pytest.raises(ValueError, match="lengths"):
        grid(_scene(), "h", VALUES, [0.5], progress=False)
    with pytest.raises(ValueError, match="workers"):
        grid(_scene(), "h", VALUES, [1.5], workers=0, progress=False)
    with pytest.raises(ValueError, match="parameter"):
        grid(_scene(), "L", VALUES, [1.5], progress=False)
