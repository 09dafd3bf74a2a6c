"""The bead step's forces against a plain transcription of the paper's bead model (issue 20: a faster step, the
same dynamics).

Reference: the forces written out directly from the model's definition (eqopt.dynamics.model's docstring):
springs ``k (r - l)^2`` between neighbours, the force-shifted repulsion ``eps (0.8 l / r)^5`` over *all* bead
pairs ``|i - j| >= 2`` closer than the contact distance (an O(N^2) loop, no neighbour list), and the loads
through :meth:`eqopt.discrete.LoadModel.forces`; the reference trajectory integrates them with the same damped
kick-drift-kick formula.  The two differ only in the order of the floating-point sums (pair order, per-bead
accumulation), a relative round-off of ~1e-16 per term on forces of order k l (springs) and the contact
forces; 1e-12 relative leaves four decades for the few terms per bead and the growth over a few hundred damped
steps, while a missed pair or a wrong sign changes the forces at order 1.
"""

import math

import numpy as np
import pytest

import eqopt
from eqopt.continuation.sweeps import scene_at
from eqopt.dynamics.model import BeadState
from eqopt.dynamics.options import DynamicsOptions

#: round-off bound of the comparison, see the module docstring
REL = 1e-12


def reference_forces(st: BeadState, X: np.ndarray, repulsion: bool = True) -> tuple[np.ndarray, float]:
    """The forces on the beads at X and the largest single term (spring, contact or load) in them: the sums'
    round-off is relative to that, not to the net forces, which nearly cancel near a rest."""
    F = st.loads.forces(X)
    big = float(np.max(np.abs(F)))
    d = X[1:] - X[:-1]
    r = np.sqrt(np.sum(d * d, axis=1))
    fs = (2.0 * st.k * (r - st.l) / r)[:, None] * d
    F[:-1] += fs
    F[1:] -= fs
    big = max(big, float(np.max(np.abs(fs))))
    if repulsion and st.repulsive:
        c = 5.0 * st.eps * (0.8 * st.l) ** 5
        i, j = np.triu_indices(X.shape[0], 2)   # every pair |i - j| >= 2
        dij = X[j] - X[i]
        rij = np.sqrt(np.sum(dij * dij, axis=1))
        on = rij < st.rc
        f = (c * (rij[on] ** -6 - st.rc ** -6) / rij[on])[:, None] * dij[on]
        np.add.at(F, j[on], f)
        np.subtract.at(F, i[on], f)
        big = max(big, float(np.max(np.abs(f), initial=0.0)))
    return F, big


def reference_step(st: BeadState, X, V, A, dt):
    c = math.exp(-0.5 * st.opt.damping * dt)   # damping integrated exactly around the kick-drift-kick
    V = c * V + 0.5 * dt * A
    X = X + dt * V
    A = reference_forces(st, X)[0] / st.mass
    A[0] = A[-1] = 0.0
    V = c * (V + 0.5 * dt * A)
    return X, V, A


def contact_state(parameter, value, N, contacts):
    """A bead state of the tent falling from the default arc into a double strand, stopped when ``contacts``
    bead pairs touch; its time step fixed (dt_adjust_every beyond the runs) so the reference can use it."""
    opt = DynamicsOptions(dt_adjust_every=10 ** 9)
    st = BeadState(scene_at(eqopt.builtin_scene("tent").replace(segments=N), parameter, value), opt)
    for _ in range(2000):
        for _ in range(10):
            st.step()
        if st.n_contacts >= contacts:
            return st
    raise AssertionError("precondition: the beads come into contact")


@pytest.fixture(scope="module")
def touching():
    """The first contacts, beads still falling fast (they cross neighbour-list rebuilds within 400 steps)."""
    return contact_state("h", 1.2, 50, 1)


@pytest.fixture(scope="module")
def contact_rich():
    return contact_state("h", 1.2, 50, 4)


def copy_state(st, options=None):
    new = BeadState(st.scene, options or st.opt, st.nodes())
    new.V = st.V.copy()
    new.A = new._accel(new.X)
    return new


def test_forces_match_the_plain_model_on_a_contact_rich_state(contact_rich):
    st = contact_rich
    ref, big = reference_forces(st, st.X)
    assert np.max(np.abs(st.forces(st.X) - ref)) <= REL * big
    # the repulsion is a real part of them here: without it the forces differ far beyond the tolerance
    plain, _ = reference_forces(st, st.X, repulsion=False)
    assert np.max(np.abs(ref - plain)) > 1e6 * REL * big


def test_trajectory_matches_the_plain_model_through_contacts_and_rebuilds(touching):
    st = copy_state(touching)
    X, V = st.X.copy(), st.V.copy()
    A = reference_forces(st, X)[0] / st.mass
    A[0] = A[-1] = 0.0
    builds, contacts = [], []
    build = st._rep.build
    st._rep.build = lambda Y: (builds.append(1), build(Y))
    for _ in range(400):
        st.step()
        X, V, A = reference_step(st, X, V, A, st.dt)
        contacts.append(st.n_contacts)
    scale = np.max(np.abs(X))
    assert np.max(np.abs(st.X - X)) <= REL * scale
    # the velocities enter the trajectory as the drift dt V: their round-off is the positions' over one step
    assert np.max(np.abs(st.V - V)) * st.dt <= REL * scale
    assert builds, "the run should cross a neighbour-list rebuild (beads moving half the skin)"
    assert max(contacts) >= 2, "the run should bring bead pairs into contact"


@pytest.mark.parametrize("skin", [1e-6, 0.05])
def test_a_thin_skin_gives_the_same_forces(touching, skin):
    """Any skin is exact: with the list rebuilt at almost every step the forces are the reference's."""
    st = copy_state(touching, DynamicsOptions(skin=skin, dt_adjust_every=10 ** 9))
    for _ in range(200):
        st.step()
    ref, big = reference_forces(st, st.X)
    assert np.max(np.abs(st.forces(st.X) - ref)) <= REL * big


def test_two_live_terms_sum_as_the_load_model(contact_rich):
    """Weight, pressure (folded into the springs as a complex link factor) and a second live term (wind,
    evaluated from its link-force expression): the step's forces are the plain model's with LoadModel.forces."""
    scene = contact_rich.scene.replace(load=contact_rich.scene.load + eqopt.Wind(0.3))
    st = BeadState(scene, contact_rich.opt, contact_rich.nodes())
    assert st._P != 0 and len(st._live) == 1   # precondition: both kinds of live term take part
    X = st.X
    F, big = reference_forces(st, X)
    assert np.max(np.abs(st.forces(X) - F)) <= REL * big


def test_pressure_link_factor_is_its_link_force():
    """The step folds pressure into the springs as ``fx + i fy = c (dx + i dy)`` with c = link_factor(); the
    reference is the term's own link-force expression, h (dy, -dx).  A complex product by (0, -h) rounds each
    component once, as the expression does, so they agree to round-off of one product (1e-15 relative)."""
    from eqopt.loads.pressure import PressureTerm
    rng = np.random.default_rng(3)
    d = rng.normal(size=(40, 2))
    term = PressureTerm(0.7)
    c = term.link_factor()
    z = c * (d[:, 0] + 1j * d[:, 1])
    ref = term.link_forces(d, 0.1)
    assert np.max(np.abs(np.column_stack([z.real, z.imag]) - ref)) <= 1e-15 * np.max(np.abs(ref))
    # terms not linear in the link vector keep their expression (None): wind, bridge
    assert eqopt.Wind(0.3).terms[0].link_factor() is None and eqopt.Bridge(0.3).terms[0].link_factor() is None


def test_positional_loads_are_counted_once(contact_rich):
    """Snow with its shadow depends on where the links are (a positional term): the step takes all the loads
    from LoadModel.forces then, the dead weight included once (the reference: the plain model with it)."""
    scene = contact_rich.scene.replace(load=contact_rich.scene.load + eqopt.Snow(0.3))
    st = BeadState(scene, contact_rich.opt, contact_rich.nodes())
    assert st.loads.is_positional   # precondition
    F, big = reference_forces(st, st.X)
    assert np.max(np.abs(st.forces(st.X) - F)) <= REL * big
