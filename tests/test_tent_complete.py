"""The tent's one-end-curled arch (studies/tent_complete.py, docs/tent_complete.md): g - h, L/x0 = 1.5.

Reference: the study's N = 50 result (a stable equilibrium, smallest reduced-Hessian eigenvalue +0.093 at
h/g = 1.2, energy -0.0745, self-contact only between the last links and the right support), which the sweep and
the trace from the known branches never reach.  Here it is constructed the way a slow load cycle reaches it:
the arch just past its symmetry-breaking branch point (h/g = L/x0), moved 0.3 link lengths along its unstable
mode and relaxed by the paper's bead model at h/g = 1.2, finished by Newton on the active set.  What is asserted
is physics, not a number: the state passes the independent equilibrium check, its contacts lie at one end only,
its reduced Hessian is positive definite (the smallest eigenvalue is compared with the reduced Hessian's own
scale: a sign, not a round-off-sized value), and its mirror image is an equilibrium of the same energy (the
scene is mirror-symmetric; Newton from the mirrored shape must not move it).
"""

from __future__ import annotations

import numpy as np
import pytest

import eqopt
from eqopt.continuation import trace
from eqopt.continuation.sweeps import scene_at
from eqopt.discovery.distance import mirror_nodes, state_distance
from eqopt.discovery.starts import BEAD_EA, relax, soft_mode_shapes, warm_start
from eqopt.options import SolveOptions

NEWTON = SolveOptions(stability=True, descend=False, verify=False, restart=False, method="equations")


def _newton(scene, nodes):
    return eqopt.solve(scene, options=NEWTON, warm_start=warm_start(scene, nodes, "start", stiffness=BEAD_EA))


@pytest.mark.slow   # a short trace, one bead relaxation (~10 s at N = 30 on the shared machine)
def test_the_one_end_curled_arch_is_a_stable_equilibrium_at_h_1_2():
    N = 30
    tent = eqopt.builtin_scene("tent").replace(segments=N)
    arch = trace(tent, "h", 2.0, 1.35, ds=0.05, ds_max=0.15, max_points=25)
    past = next(p for p in arch.points if p.row.stability == "unstable")   # below the branch point h/g = 1.5
    assert 1.35 <= past.value < 1.5
    start = soft_mode_shapes(past.equilibrium, modes=1, symmetric_scene=True, negative_only=True,
                             amplitude=0.3)[0][1]
    sc = scene_at(tent, "h", 1.2)
    bead = relax(sc, start, max_time=100.0)
    res = _newton(sc, bead.nodes)
    assert res.success and res.residuals.ok, res.message
    assert res.contacts, "the curled end touches the string"
    sides = {("left" if max(c.i, c.j) < N // 2 else "right" if min(c.i, c.j) > N // 2 else "middle")
             for c in res.contacts}
    assert len(sides) == 1 and "middle" not in sides, sides
    assert np.mean(res.nodes[:, 1]) > 0.0   # an arch: the string lies above the chord on average
    ev = np.real(res.stability.eigenvalues)
    assert ev.min() > 1e-3 * np.abs(ev).max(), ev[:3]
    image = _newton(sc, mirror_nodes(sc, res.nodes))
    assert image.success and state_distance(sc, image.nodes, mirror_nodes(sc, res.nodes)) < 1e-6
    assert abs(image.energy - res.energy) < 1e-9 * max(1.0, abs(res.energy))
