"""The steady continuum solve's shortcuts (issue 24 goal 4) give what the long way gave, and the check still
catches a wrong engine answer.

References: ``np.linspace`` for the arc-length grids (bit for bit: the same formula); the cut matrix of the
check's previous piece construction, written out below, for the pieces built from the cuts per link (bit for
bit: the same arithmetic); the check's general piece path for its one-piece-per-link closed form (the same
integrals, other round-off: 1e-13 relative is a few hundred ulps of the O(1) quantities compared); a
freshly validated SolveOptions for the remembered copies.  A corrupted engine answer (one node slope off by
1e-7 rad, ten times the accepted mismatch CONTINUUM_CHECK_RTOL) must end CHECK_FAILED through solve().
"""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import eqopt
from eqopt import Gravity, Ground, Scene, SolveOptions, Status, Weight
from eqopt.evidence import GroundedRun
from eqopt.solvers import continuum_check as cc
from eqopt.stability import default_stability
from eqopt.theory import continuum as theory_continuum
from eqopt.geometry import arc_grid

SUSPENDED = Scene(130.0, (89.9, 59.2), Gravity(881.05), segments=100, ground=Ground(-372.7))
SEABED = Scene(500.0, (400.0, 200.0), Gravity(800.0), segments=100, ground=Ground(0.0))
U_LINE = Scene(130.0, (100.0, 0.0), Gravity(100.0), segments=100, ground=Ground(-20.0))


@pytest.mark.parametrize("length", [130.0, 1.5, 1.0 / 3.0, 7.123456789, 500.0])
@pytest.mark.parametrize("n", [2, 3, 41, 101, 1201])
def test_arc_grid_is_linspace_bit_for_bit(length, n):
    assert np.array_equal(arc_grid(length, n), np.linspace(0.0, length, n))


def test_options_are_validated_once_per_object():
    base = SolveOptions(method="continuum")
    inner = base.replace(verify=False, throw=False)
    assert inner == SolveOptions(method="continuum", verify=False, throw=False)
    assert base.replace(throw=False, verify=False) is inner          # the same changes: the remembered copy
    assert base.replace(verify=False) is not inner
    assert base.replace(stability=True).stability is True
    with pytest.raises(ValueError, match="stability must be True or False"):
        base.replace(stability=1)               # equal to True and hashed alike, but refused: not its copy
    with pytest.raises(ValueError, match="tol must be"):
        base.replace(tol=2.0)
    with pytest.raises(ValueError, match="tol must be"):
        base.replace(tol=2.0)                   # refused every time (a refusal is not remembered)
    copy = pickle.loads(pickle.dumps(base))
    assert copy == base and "_replaced" not in copy.__dict__
    # solve()'s keywords build the same options as the object would
    res = eqopt.solve(Scene(1.5, (1.0, 0.0), Gravity(1.0), segments=20), method="continuum", verify=False)
    assert res.success


def test_the_convexity_verdict_is_shared_and_read_only():
    res = eqopt.solve(SUSPENDED, method="continuum")
    st = default_stability(res, None)
    assert st is default_stability(eqopt.solve(SEABED, method="continuum"), None)
    assert st.verdict == "stable" and st.method == "convexity" and st.eigenvalues.size == 0
    assert not st.eigenvalues.flags.writeable
    assert res.stability is not None and res.stability.verdict == "stable"


def _matrix_pieces(scene, runs):
    """The previous construction of the check's pieces: the (K + 2, N) matrix of piece ends per link, padded
    with the link's end, its non-empty pieces flat, piece number by piece number."""
    N, l = scene.segments, scene.length / scene.segments
    s0 = np.arange(N) * l
    s_mid, end = s0 + 0.5 * l, s0 + l
    cuts = sorted({s for run in runs for s in (run.s_start, run.s_end)} | {k * scene.length for k in
                                                                          scene.load.sigma_kinks})
    B = np.array(cuts)
    first, last = np.searchsorted(B, s0, side="right"), np.searchsorted(B, end, side="left")
    rows = [np.where(first + j < last, B[np.minimum(first + j, B.size - 1)], end)
            for j in range(int(np.max(last - first)))]
    b = np.array([s0] + rows + [end])
    centre = 0.5 * (b[:-1] + b[1:])
    grounded = np.zeros(centre.shape, dtype=bool)
    for run in runs:
        grounded |= (centre > run.s_start) & (centre < run.s_end)
    length = b[1:] - b[:-1]
    here = (b[:-1] <= s_mid) & (s_mid <= b[1:]) & (length > 0.0)
    here &= np.cumsum(here, axis=0) == 1
    keep = length > 0.0
    counts = keep.sum(axis=1).tolist()
    ends = np.cumsum(counts).tolist()
    return {"bounds": b, "link": np.nonzero(keep)[1], "s_a": b[:-1][keep], "d": length[keep],
            "on": grounded[keep], "here": here[keep],
            "levels": [slice(e - c, e) for e, c in zip(ends, counts) if c]}


@pytest.mark.parametrize("scene", [SEABED, U_LINE, Scene(2.0, (1.0, 0.3), Gravity(1.0), segments=7,
                                                          ground=Ground(-0.4)),
                                   Scene(1.5, (1.0, 0.0), Weight(np.array([1.0, 3.0, 1.0, 2.0])), segments=5)],
                         ids=["seabed", "U", "short", "weight-profile"])
def test_the_pieces_from_the_cuts_per_link_are_the_cut_matrix_s(scene):
    res = eqopt.solve(scene, method="continuum")
    a_n, T_n = res.evidence.continuum_state[:2]
    rng = np.random.default_rng(7)
    l = scene.link_length
    sets = [tuple(res.evidence.continuum_state[2:3][0]) if len(res.evidence.continuum_state) > 2 else ()]
    for _ in range(30):          # random runs, some starting on a link end, some inside one link
        a, b = sorted(rng.uniform(0.0, scene.length, 2))
        if rng.random() < 0.3:
            a = l * int(rng.integers(0, scene.segments))
        if rng.random() < 0.2:
            b = a + 0.3 * l
        sets.append((GroundedRun(0, float(a), float(b), (0.0, 0.0), (0.0, 0.0), 1.0),))
    for runs in sets:
        if not runs and not scene.load.sigma_kinks:
            continue
        links = cc._Links(scene, res.nodes, a_n, T_n, runs)
        ref = _matrix_pieces(scene, runs)
        assert links.levels == ref.pop("levels")
        for name, want in ref.items():
            got = getattr(links, name)
            assert got.shape == want.shape and np.array_equal(got, want), name


def test_one_piece_per_link_reads_no_piece_arrays_and_agrees_with_the_general_path():
    res = eqopt.solve(SUSPENDED, method="continuum")
    a_n, T_n = res.evidence.continuum_state[:2]
    links = cc._Links(SUSPENDED, res.nodes, a_n, T_n, ())
    fast = cc._uniform_ends(links)
    assert links.single and not {"link", "s_a", "d", "on", "here", "bounds"} & set(vars(links))
    links.single = False                    # the same links through the general path (its arrays built on read)
    general = cc._uniform_ends(links)
    assert np.array_equal(links.d, np.full(SUSPENDED.segments, SUSPENDED.link_length))
    t_ref = float(np.max(T_n))
    assert cc._gap(fast, general, SUSPENDED.x0, t_ref) < 1e-13
    assert res.success and res.residuals.force < 1e-12


@pytest.mark.parametrize("scene", [SUSPENDED, SEABED, U_LINE], ids=["suspended", "seabed", "U"])
def test_a_corrupted_engine_answer_is_caught_through_solve(scene, monkeypatch):
    good = eqopt.solve(scene, method="continuum")
    assert good.success
    engine = theory_continuum.continuum_equilibrium

    def corrupted(sc, *args, **kwargs):
        ce = engine(sc, *args, **kwargs)
        slopes = ce.node_state[0].copy()
        slopes[scene.segments // 2] += 1e-7          # ten times the accepted mismatch
        return ce.replace(node_state=(slopes, ce.node_state[1]))

    monkeypatch.setattr(theory_continuum, "continuum_equilibrium", corrupted)
    bad = eqopt.solve(scene, method="continuum")
    assert bad.status is Status.CHECK_FAILED and "miss the next node" in bad.message
    assert bad.residuals.force == pytest.approx(1e-7, rel=1e-2)
