"""The NLP back-end's warm runs: the restoration stop of the self-contact loop's capped rounds and the acceptable
warm answer the cold retry must not discard (docs/jobcost.md, round 6).

References and tolerances:

* the restoration stop is checked against IPOPT's own log of the same run without it (``stats()["iterations"]``:
  the iteration where the barrier parameter jumps up is the restoration's first): a run that entered it must stop
  one iteration later, one that did not must be the same run to the last bit (the option changes nothing else);
* the kept acceptable answer is compared with the default-tolerance solve of the same problem (IPOPT tol 1e-9,
  then the polish is off): both are the same minimiser, so they agree to the default solve's accuracy (~1e-9 x0);
  1e-8 x0 leaves a factor 10.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from eqopt import Gravity, Pressure, Scene, Status
from eqopt.solvers import contact, settings
from eqopt.solvers.base import DiscreteProblem, SolveOptions
from eqopt.solvers.ipopt import RESTORATION_STOP, ipopt_status
from eqopt.solvers.nlp import NLPBackend


def _problem(h: float, segments: int = 30) -> DiscreteProblem:
    return DiscreteProblem.from_scene(Scene(1.5, (1.0, 0.0), Gravity(1) - Pressure(h), segments=segments,
                                            self_contact=False))


def _warm(backend, h):
    r = backend.solve(_problem(h), SolveOptions(polish=False))
    assert r.status is Status.SOLVED
    return r.warm.replace(nodes=r.nodes, tension=r.tension)


def _restoration_start(backend, problem, options) -> int | None:
    """The first iteration of IPOPT's restoration in the last warm run of ``problem`` (the barrier parameter
    jumps up there: the restoration starts its own barrier at max(mu, ||c||)), None if it never entered it."""
    from eqopt.solvers.nlp import structure_key
    comp = backend._cache[structure_key(problem, ())[0]]
    mu = comp.solver("warm", options).stats()["iterations"]["mu"]
    return next((k for k in range(1, len(mu)) if mu[k] > 10.0 * mu[k - 1]), None)


# warm starts from a state whose branch has ended (the arch at h/g 1.6 or 2 taken to a sag load) and from a
# continuing one (0.5 -> 0.52); at least one of them enters the restoration (asserted below)
CASES = [(1.6, 0.6), (2.0, 1.0), (0.3, 1.9), (0.5, 0.52)]


def test_a_warm_run_stops_where_ipopt_enters_its_restoration_and_is_unchanged_elsewhere():
    backend = NLPBackend()
    options = SolveOptions(max_iter=60, restart=False, polish=False)   # a capped round, no cold retry
    entered = 0
    for h_from, h_to in CASES:
        warm = _warm(backend, h_from)
        problem = _problem(h_to)
        plain = backend.solve(problem, options, warm)
        k = _restoration_start(backend, problem, options)
        stopped = backend.solve(problem, options, warm, stop_at_restoration=True)
        if k is None:   # never needed the restoration: the same run
            assert stopped.native_status == plain.native_status and stopped.iterations == plain.iterations
            assert np.array_equal(stopped.nodes, plain.nodes)
        else:
            entered += 1
            assert plain.status is not Status.SOLVED   # (every run here that entered it failed)
            assert stopped.native_status == RESTORATION_STOP and stopped.iterations == k + 1 < plain.iterations
            assert stopped.status is Status.ITERATION_LIMIT and ipopt_status(RESTORATION_STOP) is Status.ITERATION_LIMIT
    assert entered >= 1, "no case entered IPOPT's restoration: the test checks nothing"


def test_the_restoration_stop_goes_to_the_cold_retry_and_only_in_the_capped_rounds(monkeypatch):
    backend = NLPBackend()
    warm = _warm(backend, 1.6)
    res = backend.solve(_problem(0.6), SolveOptions(max_iter=60, polish=False), warm, stop_at_restoration=True)
    if res.evidence.warm_retry:   # the warm run failed (at the restoration or the cap): the cold start solved
        assert res.status is Status.SOLVED
    # the self-contact loop asks for it in the capped rounds of a warm start only, and not when the setting is off
    seen = []
    real = NLPBackend.solve

    def spy(self, problem, options, warm=None, contact_pairs=None, **kw):
        seen.append(kw.get("stop_at_restoration", False))
        return real(self, problem, options, warm, contact_pairs, **kw)
    monkeypatch.setattr(NLPBackend, "solve", spy)
    scene = Scene(1.5, (1.0, 0.0), Gravity(1) - Pressure(0.5), segments=30)
    options = SolveOptions(polish=False)
    first = contact.solve_with_contact(backend, DiscreteProblem.from_scene(scene), options)
    cold_rounds, seen[:] = list(seen), []
    nxt = DiscreteProblem.from_scene(scene.replace(load=Gravity(1) - Pressure(0.52)))
    contact.solve_with_contact(backend, nxt, options, first.warm.replace(nodes=first.nodes, tension=first.tension))
    assert not any(cold_rounds) and seen and all(seen)
    monkeypatch.setattr(settings, "CONTACT", dataclasses.replace(settings.CONTACT, stop_at_restoration=False))
    seen[:] = []
    contact.solve_with_contact(backend, nxt, options, first.warm.replace(nodes=first.nodes, tension=first.tension))
    assert seen and not any(seen)


@pytest.mark.parametrize("keep", [True, False])
def test_an_acceptable_warm_answer_is_not_traded_for_a_failed_cold_retry(monkeypatch, keep):
    # tol 1e-15 is below round-off: from a nearby warm start IPOPT ends INACCURATE (its step or its acceptable
    # tolerances), while the cold start cannot get anywhere in 10 iterations (it needs ~13 at tol 1e-9)
    monkeypatch.setattr(settings, "NLP", dataclasses.replace(settings.NLP, keep_acceptable=keep))
    backend = NLPBackend()
    warm = _warm(backend, 0.5)
    options = SolveOptions(max_iter=10, tol=1e-15, polish=False)
    warm_alone = backend.solve(_problem(0.52), options.replace(restart=False), warm)
    cold_alone = backend.solve(_problem(0.52), options)
    assert warm_alone.status is Status.INACCURATE and cold_alone.status is Status.ITERATION_LIMIT
    ref = backend.solve(_problem(0.52), SolveOptions(polish=False))
    res = backend.solve(_problem(0.52), options, warm)
    assert "retried from the cold start" in res.evidence.warm_retry
    if keep:   # the warm answer: the same minimiser as the default solve
        assert res.status is Status.INACCURATE and res.native_status == warm_alone.native_status
        assert "the warm answer is kept" in res.evidence.warm_retry
        assert np.max(np.abs(res.nodes - ref.nodes)) < 1e-8
    else:      # before round 6: the failed retry's output
        assert res.status is Status.ITERATION_LIMIT
