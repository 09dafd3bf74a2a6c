"""The pressure continuation's cap on a warm step (eqopt.solvers.contact, CONTACT.step_iter).

A step that reaches the cap is retried by the back-end from its cold start (as any failed warm solve) and, if that
reaches it too, run again from its start at IPOPT's default barrier with the full iteration limit.  With the cap
forced down to a few iterations every warm step hits it, so the test exercises that fallback at every step:
the continuation must still end in a clean state (no crossing, no unconstrained close pair) that the
independent check accepts as an equilibrium - the same criteria as without the cap (its own tolerances)."""

from dataclasses import replace

import numpy as np

from eqopt import Gravity, Pressure, Scene
from eqopt.check import check_equilibrium
from eqopt.options import SolveOptions
from eqopt.result import Contact, Status
from eqopt.solvers import contact as contact_mod
from eqopt.solvers.base import DiscreteProblem
from eqopt.solvers.nlp import NLPBackend


def test_continuation_with_every_warm_step_capped_still_ends_clean(monkeypatch):
    monkeypatch.setattr(contact_mod.cfg, "CONTACT", replace(contact_mod.cfg.CONTACT, step_iter=3))
    scene = Scene(1.5, (1.0, 0.0), Gravity(1) - Pressure(1.0), segments=24)
    problem = DiscreteProblem.from_scene(scene)
    history = []
    raw, pairs, clean, _ = contact_mod._continuation(NLPBackend(), problem, SolveOptions(), history)
    assert any(e["stage"].endswith("default barrier") for e in history)   # the fallback ran
    assert clean and raw.status in (Status.SOLVED, Status.INACCURATE) and pairs
    nodes, T = raw.nodes * problem.length_unit, raw.tension * problem.tension_unit
    contacts = tuple(Contact(int(i), int(j), float(f) * problem.tension_unit, (0.0, 0.0))
                     for i, j, f in np.asarray(raw.contacts).reshape(-1, 3))
    assert contacts
    assert check_equilibrium(scene, nodes, T, contacts).self_intersections == 0


def test_steps_below_the_cap_are_the_uncapped_steps(monkeypatch):
    """No step of this point needs more than ~40 iterations: a cap far above that leaves the continuation's every
    round as it is without one (the same rounds, none reaching the cap; the same state).  The scene is
    symmetric and its contact state is not: which mirror image a run reaches is round-off's choice (the
    robustness check's perturbed starts pick either), so the states are compared up to the mirror image, and
    each round's iteration count, a path, only against the cap.  Without perturbation both runs are the same
    computation; with it one is the other's mirror image to round-off (measured 1.1e-16; bound 1e-12)."""
    scene = Scene(1.5, (1.0, 0.0), Gravity(1) - Pressure(1.0), segments=40)
    problem = DiscreteProblem.from_scene(scene)
    runs = []
    for cap in (10 ** 6, 200):
        monkeypatch.setattr(contact_mod.cfg, "CONTACT", replace(contact_mod.cfg.CONTACT, step_iter=cap))
        history = []
        raw, _, clean, _ = contact_mod._continuation(NLPBackend(), problem, SolveOptions(), history)
        assert clean
        runs.append(([(e["stage"], e["iterations"]) for e in history], raw.nodes))
    assert max(it for r in runs for _, it in r[0]) < 200
    assert [s for s, _ in runs[0][0]] == [s for s, _ in runs[1][0]]
    a, b = runs[0][1], runs[1][1]
    mirror = b[::-1].copy()
    mirror[:, 0] = problem.end[0] - mirror[:, 0]
    assert min(np.max(np.abs(a - b)), np.max(np.abs(a - mirror))) < 1e-12
