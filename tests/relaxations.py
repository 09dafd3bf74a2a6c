"""Shared check of the batched relaxation tests: one run's outcome and probe calls against another's.

A batched or carried run (:func:`eqopt.discovery.relaxation.relax_many` / ``relax_jobs``) must end as its own
:func:`eqopt.discovery.starts.relax`: the same steps, settling, stop reason and probe result, and the same probe
calls.  Shapes are compared to 1e-12 x0, not bit for bit: the runs are bit-identical on this machine, but a
batched numpy call may round differently on another CPU's kernels; tensions to 1e-9 of their size (they are
strains times EA)."""

import numpy as np
import pytest


def assert_same_relaxation(a, b, pa, pb):
    """``b`` (a Relaxed, its probe ``pb`` with the calls it saw) ends as ``a`` (with ``pa``)."""
    assert (b.steps, b.settled, b.stopped, b.found) == (a.steps, a.settled, a.stopped, a.found)
    assert b.time == pytest.approx(a.time, abs=1e-12)
    assert np.max(np.abs(b.nodes - a.nodes)) <= 1e-12
    assert len(pb.calls) == len(pa.calls)
    for (xa, ta), (xb, tb) in zip(pa.calls, pb.calls):
        assert np.max(np.abs(xb - xa)) <= 1e-12 and np.max(np.abs(tb - ta)) <= 1e-9 * max(1.0, np.max(ta))
