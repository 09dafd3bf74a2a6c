"""eqopt.mooring.multisegment: multi-segment elastic lines with clump weights, buoys, seabed contact and friction.

References, all written out here independently of eqopt's forms:

* the textbook elastic catenary (Irvine, *Cable Structures*, 1981, eq. 2.48-type closed forms) for every
  suspended segment, chained *forwards from end A* (eqopt marches backwards from B), with the grounded
  stretch integrated by ``scipy.integrate.quad`` of (1 + T/EA), solved by ``scipy.optimize.fsolve`` in
  unknowns of our choosing (anchor tension, or horizontal tension and grounded length) - to 1e-10;
* the elastic catenary ODE  x' = (H/T)(1 + T/EA), z' = (V/T)(1 + T/EA), V' = W  integrated by solve_ivp
  (DOP853, rtol 1e-12) across segments and point loads, from eqopt's anchor tension to end B - to 1e-9;
* eqopt's single-segment ``catenary`` (itself tested against MoorPy's suite) for lines cut into segments;
* central finite differences for the stiffness.

Tolerances: the closed forms and eqopt both solve to round-off (~1e-12 of the line's size), so 1e-10 on
forces relative to the largest force leaves two orders for the conditioning of taut lines; the ODE is
integrated to ~1e-12 per unit length, so 1e-9; central differences with h = 1e-3 m on lines hundreds of m
long have a truncation error ~ (h/L)^2 ~ 1e-11 and a round-off error ~ 1e-12 T / h ~ 1e-8 of K, so rtol 1e-6.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.integrate import quad, solve_ivp
from scipy.optimize import fsolve

from eqopt.mooring import CatenaryError, catenary
from eqopt.mooring.multiline import multisegment

# chain / wire / chain, a clump weight at joint 1 and a buoy at joint 2 (SI units: m, N/m, N)
SEGS = [(150.0, 800.0, 7.5e8), (200.0, 150.0, 2e8), (100.0, 1200.0, 5e8)]
CLUMP_BUOY = [dict(joint=1, weight=40000.0), dict(joint=2, buoyancy=30000.0)]


def irvine(H, V0, W, EA, ell):
    """Textbook elastic catenary end point of a suspended piece starting at tension (H, V0)."""
    V1 = V0 + W * ell
    if W == 0.0:
        T = math.hypot(H, V0)
        return H * ell * (1 / T + 1 / EA), V0 * ell * (1 / T + 1 / EA)
    x = H / W * (math.asinh(V1 / H) - math.asinh(V0 / H)) + H * ell / EA
    z = H / W * (math.sqrt(1 + (V1 / H) ** 2) - math.sqrt(1 + (V0 / H) ** 2)) + (V0 * ell + W * ell ** 2 / 2) / EA
    return x, z


def march_suspended(H, V, segs, P, first=0):
    """Chain suspended segments forwards from tension (H, V) at the start of segment ``first``."""
    x = z = 0.0
    for i in range(first, len(segs)):
        L, W, EA = segs[i]
        dx, dz = irvine(H, V, W, EA, L)
        x, z = x + dx, z + dz
        V += W * L
        if i < len(segs) - 1:
            V += P[i]
    return x, z, V


def ground_length(T_top, k, ell, EA):
    """Stretched length of a grounded piece whose tension falls from T_top by k per metre towards the anchor,
    never below zero (MoorPy's friction convention), by quadrature."""
    return ell + quad(lambda s: max(T_top - k * s, 0.0) / EA, 0.0, ell, limit=200, epsabs=0, epsrel=1e-13)[0]


def net_loads(points, n):
    P = [0.0] * (n - 1)
    for p in points:
        P[p["joint"] - 1] += p.get("weight", 0.0) - p.get("buoyancy", 0.0)
    return P


def rel(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return np.max(np.abs(a - b)) / np.max(np.abs(b))


# ---------------------------------------------------------------------------------------------------------
def test_suspended_multisegment_against_forward_closed_forms():
    """No seabed: unknowns (HA, VA) at the anchor, textbook pieces chained forwards; 1e-10."""
    XF, ZF = 400.0, 160.0
    P = net_loads(CLUMP_BUOY, 3)
    fAH, fAV, fBH, fBV, info = multisegment(XF, ZF, SEGS, CLUMP_BUOY, seabed=False)

    def eqs(u):
        x, z, _ = march_suspended(u[0], u[1], SEGS, P)
        return [x - XF, z - ZF]

    HA, VA = fsolve(eqs, [fAH * 0.9, fAV * 0.9 + 1000.0], xtol=1e-14)
    _, _, VB = march_suspended(HA, VA, SEGS, P)
    assert_allclose(eqs([HA, VA]), 0.0, atol=1e-9)
    assert rel([fAH, fAV, fBH, fBV], [HA, VA, -HA, -VB]) < 1e-10
    assert info["touchdown"] is None and info["LBot"] == 0.0


def test_grounded_touchdown_in_a_segment_against_closed_forms():
    """A on the seabed, friction 0.3, touchdown inside the first (chain) segment: unknowns (H, LBot); the
    suspended part starts horizontal at the touchdown; the grounded stretch by quadrature; 1e-10."""
    XF, ZF, CB = 425.0, 120.0, 0.3
    P = net_loads(CLUMP_BUOY, 3)
    fAH, fAV, fBH, fBV, info = multisegment(XF, ZF, SEGS, CLUMP_BUOY, CB=CB)
    assert info["touchdown"] == {"segment": 0, "joint": False}
    L0, W0, EA0 = SEGS[0]

    def eqs(u):
        H, LB = u
        g = ground_length(H, CB * W0, LB, EA0)
        x1, z1 = irvine(H, 0.0, W0, EA0, L0 - LB)
        x, z, _ = march_suspended(H, W0 * (L0 - LB) + P[0], SEGS, P, first=1)
        return [g + x1 + x - XF, z1 + z - ZF]

    H, LB = fsolve(eqs, [-fBH * 1.1, info["LBot"] * 0.9], xtol=1e-14)
    VB = W0 * (L0 - LB) + P[0] + SEGS[1][1] * SEGS[1][0] + P[1] + SEGS[2][1] * SEGS[2][0]
    HA = max(H - CB * W0 * LB, 0.0)
    assert rel([fAH, fAV, fBH, fBV], [HA, 0.0, -H, -VB]) < 1e-10
    assert abs(info["LBot"] - LB) < 1e-10 * sum(s[0] for s in SEGS)


def test_clump_resting_on_the_seabed_against_closed_forms():
    """Touchdown at the clump (the line above leaves the seabed at an angle): unknowns (H, V above the clump);
    the clump's normal force P - V and its friction CB (P - V); the chain below on the seabed; 1e-10."""
    segs = [(300.0, 1100.0, 7.5e8), (250.0, 200.0, 4e8), (100.0, 1100.0, 7.5e8)]
    pts = [dict(joint=1, weight=60000.0), dict(joint=2, buoyancy=120000.0)]
    XF, ZF, CB = 600.0, 130.0, 0.5
    P = net_loads(pts, 3)
    fAH, fAV, fBH, fBV, info = multisegment(XF, ZF, segs, pts, CB=CB)
    assert info["touchdown"] == {"segment": 1, "joint": True}
    L0, W0, EA0 = segs[0]

    def eqs(u):
        H, Va = u
        T0 = max(H - CB * (P[0] - Va), 0.0)
        x, z, _ = march_suspended(H, Va, segs, P, first=1)
        return [ground_length(T0, CB * W0, L0, EA0) + x - XF, z - ZF]

    H, Va = fsolve(eqs, [-fBH * 1.05, 0.5 * P[0]], xtol=1e-14)
    _, _, VB = march_suspended(H, Va, segs, P, first=1)
    HA = max(H - CB * (P[0] - Va) - CB * W0 * L0, 0.0)
    assert 0.0 < Va < P[0]
    assert rel([fAH, fAV, fBH, fBV], [HA, 0.0, -H, -VB]) < 1e-10


def test_clump_lying_on_the_grounded_part_against_closed_forms():
    """A clump on the seabed between two grounded pieces takes friction CB P: the tension falls by CB P at it;
    touchdown in the second segment, unknowns (H, LBot); 1e-10."""
    segs = [(200.0, 900.0, 6e8), (300.0, 700.0, 5e8)]
    pts = [dict(joint=1, weight=30000.0)]
    XF, ZF, CB = 430.0, 120.0, 0.05
    fAH, fAV, fBH, fBV, info = multisegment(XF, ZF, segs, pts, CB=CB)
    assert info["touchdown"] == {"segment": 1, "joint": False} and info["LBot"] > 200.0
    assert fAH > 0.0, "the tension must reach the anchor for the clump's friction to show"
    (L0, W0, EA0), (L1, W1, EA1) = segs

    def parts(H, LB):
        T1 = max(H - CB * W1 * (LB - L0), 0.0)          # tension at the clump's B side
        T0 = max(T1 - CB * 30000.0, 0.0)                 # and at its A side
        return T0, ground_length(H, CB * W1, LB - L0, EA1) + ground_length(T0, CB * W0, L0, EA0)

    def eqs(u):
        H, LB = u
        x1, z1 = irvine(H, 0.0, W1, EA1, L0 + L1 - LB)
        return [parts(H, LB)[1] + x1 - XF, z1 - ZF]

    H, LB = fsolve(eqs, [-fBH * 1.05, info["LBot"] * 0.95], xtol=1e-14)
    T0 = parts(H, LB)[0]
    HA = max(T0 - CB * W0 * L0, 0.0)
    assert rel([fAH, fBH, fBV], [HA, -H, -W1 * (L0 + L1 - LB)]) < 1e-10
    assert abs(info["LBot"] - LB) < 1e-10 * 500


def test_sloped_seabed_against_closed_forms():
    """A 4 deg slope rising towards B, friction 0.2: the suspended part leaves the seabed parallel to it
    (V = H tan(alpha)) and the grounded tension falls by W (sin(alpha) + CB) per metre; 1e-10."""
    XF, ZF, CB, al = 420.0, 150.0, 0.2, 4.0
    P = net_loads(CLUMP_BUOY, 3)
    fAH, fAV, fBH, fBV, info = multisegment(XF, ZF, SEGS, CLUMP_BUOY, CB=CB, alpha=al)
    assert info["touchdown"] is not None and not info["touchdown"]["joint"]
    a = math.radians(al)
    L0, W0, EA0 = SEGS[0]

    def eqs(u):
        H, LB = u
        g = ground_length(H / math.cos(a), W0 * (math.sin(a) + CB), LB, EA0)
        V0 = H * math.tan(a)
        x1, z1 = irvine(H, V0, W0, EA0, L0 - LB)
        x, z, _ = march_suspended(H, V0 + W0 * (L0 - LB) + P[0], SEGS, P, first=1)
        return [g * math.cos(a) + x1 + x - XF, g * math.sin(a) + z1 + z - ZF]

    H, LB = fsolve(eqs, [-fBH, info["LBot"]], xtol=1e-14)
    TA = max(H / math.cos(a) - W0 * (math.sin(a) + CB) * LB, 0.0)
    assert rel([fAH, fAV, fBH], [TA * math.cos(a), TA * math.sin(a), -H]) < 1e-10


def test_ode_integration_from_the_anchor_reaches_the_fairlead():
    """Integrate the elastic catenary ODE segment by segment (point loads as jumps of V) from eqopt's anchor
    tension (suspended line) or from its touchdown (frictionless grounded line: constant tension H on the
    seabed): it must arrive at (XF, ZF) with eqopt's VF."""
    for kw, XF, ZF in ((dict(seabed=False), 400.0, 160.0), (dict(CB=0.0), 425.0, 120.0)):
        fAH, fAV, fBH, fBV, info = multisegment(XF, ZF, SEGS, CLUMP_BUOY, **kw)
        P = net_loads(CLUMP_BUOY, 3)
        H, LB = -fBH, info["LBot"]
        assert LB < SEGS[0][0]
        y = [LB * (1.0 + H / SEGS[0][2]), 0.0, fAV]     # at the touchdown (or at A when LB = 0)
        start = 0.0
        for i, (L, W, EA) in enumerate(SEGS):
            ell = L - max(LB - start, 0.0)

            def rhs(_s, y, W=W, EA=EA):
                T = math.hypot(H, y[2])
                return [H / T * (1 + T / EA), y[2] / T * (1 + T / EA), W]

            y = solve_ivp(rhs, (0.0, ell), y, method="DOP853", rtol=1e-12, atol=1e-10).y[:, -1]
            if i < len(SEGS) - 1:
                y[2] += P[i]
            start += L
        assert abs(y[0] - XF) < 1e-9 * 450 and abs(y[1] - ZF) < 1e-9 * 450
        assert abs(y[2] - (-fBV)) < 1e-9 * abs(fBV)


@pytest.mark.parametrize("case", [
    (400, 200, 500.0, 7.51e12, 800.0, 0.1),      # MoorPy case 2: grounded with friction
    (400, 200, 500.0, 7.51e12, 200.0, -372.7),   # MoorPy case 3: raised anchor, suspended
    (89.9, 59.2, 130.0, 7.51e8, 881.05, -372.7),  # MoorPy case 4
    (246.22420940032947, 263.55766330843164, 360.63566262396927, 700e6, 3.08735, 0),   # near taut (case 7)
    (37.96888656874307, 20.49078283711694, 100.0, 7.51e8, -881.0549577007893, -1245.2679469540894),  # buoyant
])
@pytest.mark.parametrize("n", [1, 4])
def test_uniform_line_cut_into_segments_equals_catenary(case, n):
    """MoorPy's cases (tests/test_catenary.py, commit 1564ae5) through multisegment, as one segment or cut in
    four equal ones: the same line as eqopt's catenary (tested against MoorPy and Irvine) to 1e-10."""
    XF, ZF, L, EA, W, CB = case
    ref = catenary(XF, ZF, L, EA, W, CB=CB)
    got = multisegment(XF, ZF, [(L / n, W, EA)] * n, CB=CB)
    assert rel(got[:4], ref[:4]) < 1e-10
    assert abs(got[4]["LBot"] - ref[4]["LBot"]) < 1e-9 * L
    assert_allclose(got[4]["stiffnessB"], ref[4]["stiffnessB"], rtol=1e-7, atol=1e-9 * np.abs(
        ref[4]["stiffnessB"]).max())
    assert abs(got[4]["stretch"] - ref[4]["profile"].stretch) < 1e-9 * max(ref[4]["profile"].stretch, 1e-3)


STIFFNESS_CASES = {
    "suspended": (dict(seabed=False), 400.0, 160.0),
    "grounded in a segment": (dict(CB=0.3), 425.0, 120.0),
    "clump on the seabed": (dict(CB=0.5), 395.0, 120.0),
    "sloped seabed": (dict(CB=0.2, alpha=4.0), 420.0, 150.0),
    "raised anchor": (dict(CB=-5.0), 430.0, 160.0),
}


@pytest.mark.parametrize("name", sorted(STIFFNESS_CASES))
def test_stiffness_against_central_differences(name):
    kw, XF, ZF = STIFFNESS_CASES[name]
    info = multisegment(XF, ZF, SEGS, CLUMP_BUOY, **kw)[4]
    h = 1e-3

    def f(x, z):
        i = multisegment(x, z, SEGS, CLUMP_BUOY, HF0=info["HF"], VF0=info["VF"], nNodes=0, **kw)[4]
        assert i["touchdown"] == info["touchdown"], "the finite-difference step changed the profile kind"
        return np.array([i["HF"], i["VF"]])

    K = np.column_stack([(f(XF + h, ZF) - f(XF - h, ZF)) / (2 * h), (f(XF, ZF + h) - f(XF, ZF - h)) / (2 * h)])
    assert_allclose(info["stiffnessB"], K, rtol=1e-6, atol=1e-6 * np.abs(K).max())


def test_friction_range_holds_moorpys_point_and_the_other_extreme():
    """MoorPy's case 2 (CB = 0.1; expected fAH 80418.60 at rtol 1e-5, tests/test_catenary.py) is the low end of
    the admissible range; the high end has the friction fully mobilised away from the anchor: anchor tension
    HF + CB W LBot (inextensible here: EA = 7.51e12)."""
    W, CB = 800.0, 0.1
    info = multisegment(400, 200, [(500.0, W, 7.51e12)], CB=CB, friction="range")[4]
    lo, hi = info["range"]["fAH"]
    assert lo <= 80418.60434855078 * (1 + 1e-5) and abs(lo - 80418.60434855078) < 1e-5 * 80418.6
    assert abs(hi - (info["HF"] + CB * W * info["LBot"])) < 1e-6 * hi


def test_friction_extremes_balance_with_the_seabed():
    """Horizontal balance of the whole line: the seabed's friction force is HF - HA; fully mobilised it equals
    CB times the normal force (the grounded chain's weight plus the clump's part not carried by the line
    above it), in either direction, and every intermediate value is admissible."""
    segs = [(300.0, 1100.0, 7.5e8), (250.0, 200.0, 4e8), (100.0, 1100.0, 7.5e8)]
    pts = [dict(joint=1, weight=60000.0), dict(joint=2, buoyancy=120000.0)]
    CB = 0.1
    outs = {c: multisegment(600.0, 130.0, segs, pts, CB=CB, friction=c) for c in ("toward_anchor",
                                                                                  "away_from_anchor")}
    for conv, sign in (("toward_anchor", 1.0), ("away_from_anchor", -1.0)):
        fAH, fAV, fBH, fBV, info = outs[conv]
        assert info["touchdown"]["joint"]
        prof = info["profile"]
        Va = prof.components_at(300.0 + 1e-9)[1]          # vertical tension just above the clump
        normal = 1100.0 * 300.0 + (60000.0 - Va)
        assert abs((-fBH - fAH) - sign * CB * normal) < 1e-9 * normal
    rng = multisegment(600.0, 130.0, segs, pts, CB=CB, friction="range")[4]["range"]
    assert rng["fAH"] == (outs["toward_anchor"][0], outs["away_from_anchor"][0])


def test_outputs_tension_along_the_line_and_segment_stretch():
    """Tension and angle at any s; the vertical component jumps by the point load at a joint, the horizontal
    one does not; per-segment stretch equals the quadrature of T/EA over the segment; totals add up."""
    fAH, fAV, fBH, fBV, info = multisegment(400.0, 160.0, SEGS, CLUMP_BUOY, seabed=False, nNodes=31)
    prof = info["profile"]
    eps = 1e-9
    for j, P in ((150.0, 40000.0), (350.0, -30000.0)):
        (hx0, vz0), (hx1, vz1) = prof.components_at(j - eps), prof.components_at(j + eps)
        assert abs(hx1 - hx0) < 1e-9 * abs(hx0) and abs((vz1 - vz0) - P) < 1e-6 * abs(P)
    s0 = 0.0
    for i, (L, W, EA) in enumerate(SEGS):
        q = quad(lambda s: prof.tension_at(s) / EA, s0, s0 + L, epsabs=0, epsrel=1e-12, limit=200)[0]
        assert abs(info["segment_stretch"][i] - q) < 1e-9 * q
        assert info["segments"][i]["stretch"] == info["segment_stretch"][i]
        T_in = prof.tension_at(np.array([s0 + 1e-9, s0 + L - 1e-9]))
        assert_allclose([info["segments"][i]["tension_A"], info["segments"][i]["tension_B"]], T_in, rtol=1e-9)
        if i:
            x, z = prof.position_at(s0)
            assert abs(info["joints"][i - 1]["x"] - x) < 1e-9 and abs(info["joints"][i - 1]["z"] - z) < 1e-9
        s0 += L
    assert abs(info["stretch"] - prof.stretch) < 1e-12 * info["stretch"]
    assert info["Te"].shape == (31,) and abs(info["Te"][-1] - math.hypot(fBH, fBV)) < 1e-9 * info["Te"][-1]
    assert abs(prof.angle_at(0.0) - math.degrees(math.atan2(fAV, fAH))) < 1e-9
    x, z = prof.position_at(sum(s[0] for s in SEGS))
    assert abs(x - 400.0) < 1e-9 and abs(z - 160.0) < 1e-9


# ---- bad input: a clear error naming the field, before any solve -------------------------------------
@pytest.fixture
def no_solve(monkeypatch):
    import eqopt.mooring.multiline as ml

    def boom(*a, **k):
        raise AssertionError("a solve ran before the input was refused")
    monkeypatch.setattr(ml, "newton", boom)


@pytest.mark.parametrize("segs, pts, kw, match", [
    ([(100, 800, 7e8), (100, 100, -1e8)], [], {}, r"segments\[1\]\.EA must be > 0.*-100000000"),
    ([(100, 800, 0.0)], [], {}, r"segments\[0\]\.EA must be > 0"),
    ([(100, 800, 7e8), (0.0, 100, 1e8)], [], {}, r"segments\[1\]\.length"),
    ([(100, 800, 7e8), (100, 100, 1e8)], [dict(joint=1, buoyancy=1e6)], dict(CB=0.5),
     r"points\[0\]\.buoyancy.*lift the whole line"),
    ([(100, -50, 7e8), (100, 800, 1e8)], [], dict(CB=0.5), r"segments\[0\]\.weight"),
    ([(100, 800, 7e8)], [], dict(CB=0.5, seabed=False), r"CB=0\.5.*friction without a seabed"),
    ([(100, 800, 7e8), (100, 100, 1e8)], [dict(joint=2, weight=100)], {}, r"points\[0\]\.joint=2 does not connect"),
    ([(100, 800, 7e8), (100, 100, 1e8)], [dict(joint=0, weight=100)], {}, r"points\[0\]\.joint=0 does not connect"),
    ([], [], {}, r"segments is empty"),
    ([(100, 800, 7e8)], [dict(joint=1, weight=-5)], {}, r"points\[0\]\.joint=1 does not connect"),
    ([(100, 800, 7e8), (100, 100, 1e8)], [dict(joint=1, weight=-5)], {}, r"points\[0\]\.weight must be >= 0"),
    ([(100, 800, 7e8), dict(length=100, weight=100)], [], {}, r"segments\[1\]\.EA is missing"),
])
def test_bad_input_names_the_field(no_solve, segs, pts, kw, match):
    with pytest.raises(ValueError, match=match):
        multisegment(150.0, 50.0, segs, pts, **kw)


def test_unsupported_states_are_reported_not_hidden():
    """A lazy wave whose sag bend would pass below the seabed; a slack line whose buoy would push its hanging
    part up: CatenaryError saying so."""
    with pytest.raises(CatenaryError, match="below the seabed"):
        multisegment(380.0, 120.0, SEGS, CLUMP_BUOY, CB=-20.0)
    segs = [(200.0, 800.0, 7e8), (40.0, 800.0, 7e8), (60.0, 800.0, 7e8)]
    with pytest.raises(CatenaryError, match="slack.*buoy.*push"):          # buoy in the hanging part
        multisegment(100.0, 80.0, segs, [dict(joint=2, buoyancy=1e6)], CB=0.0)
    with pytest.raises(CatenaryError, match="slack and the buoy at joint 1 would rest on the seabed"):
        multisegment(100.0, 80.0, segs, [dict(joint=1, buoyancy=1e4)], CB=0.0)


# ---- slack lines (zero horizontal tension) ----------------------------------------------------------------
@pytest.mark.parametrize("XF, ZF", [(100.0, 50.0), (240.0, 55.0)])
def test_slack_uniform_line_cut_into_segments_equals_catenary(XF, ZF):
    """catenary's slack line (MoorPy's ProfileType 4) cut into three segments: same forces, LBot, stiffness,
    stretch to 1e-10; friction leaves it at zero tension on the seabed."""
    ref = catenary(XF, ZF, 300.0, 1e9, 800.0, CB=0.5)
    got = multisegment(XF, ZF, [(100.0, 800.0, 1e9)] * 3, CB=0.5)
    assert ref[4]["ProfileType"] == 4 and got[4]["ProfileType"] == "slack"
    assert rel(got[:4], ref[:4]) < 1e-10 and abs(got[4]["LBot"] - ref[4]["LBot"]) < 1e-10 * 300
    assert_allclose(got[4]["stiffnessB"], ref[4]["stiffnessB"], rtol=1e-10, atol=1e-10)
    assert abs(got[4]["stretch"] - ref[4]["stretch"]) < 1e-10 * ref[4]["stretch"]
    s = np.linspace(0.0, got[4]["LBot"] - 1e-6, 50)
    assert np.all(got[4]["profile"].tension_at(s) == 0.0)
    assert np.all(ref[4]["profile"].tension_at(s) == 0.0), "catenary's slack profile: zero tension on the seabed"


def test_slack_line_with_a_clump_in_its_hanging_part_against_closed_form():
    """The hanging part spans a joint carrying a clump: with l the hanging length of the lower segment, the
    height is l + W1 l^2 / (2 EA1) + L2 + ((W1 l + P) L2 + W2 L2^2 / 2) / EA2 (solved by brentq) and
    VF = W1 l + P + W2 L2; 1e-10."""
    from scipy.optimize import brentq
    (L1, W1, EA1), (L2, W2, EA2), P = (250.0, 800.0, 6e8), (40.0, 300.0, 1e8), 5000.0
    XF, ZF = 150.0, 60.0
    fAH, fAV, fBH, fBV, info = multisegment(XF, ZF, [(L1, W1, EA1), (L2, W2, EA2)], [dict(joint=1, weight=P)])
    l = brentq(lambda l: l + W1 * l * l / (2 * EA1) + L2 + ((W1 * l + P) * L2 + W2 * L2 ** 2 / 2) / EA2 - ZF,
               0.0, L1, xtol=1e-14, rtol=1e-15)
    assert (fAH, fAV, fBH) == (0.0, 0.0, -0.0)
    assert abs(-fBV - (W1 * l + P + W2 * L2)) < 1e-10 * abs(fBV)
    assert abs(info["LBot"] - (L1 - l)) < 1e-10 * L1
    h = 1e-3
    f = [multisegment(XF, ZF + d, [(L1, W1, EA1), (L2, W2, EA2)], [dict(joint=1, weight=P)])[4]["VF"]
         for d in (h, -h)]
    assert abs(info["stiffnessB"][1, 1] - (f[0] - f[1]) / (2 * h)) < 1e-6 * info["stiffnessB"][1, 1]


def test_forces_are_continuous_where_the_line_goes_slack():
    """Just taut (Newton, small H) and just slack (closed form) either side of the threshold: the fairlead
    force changes by no more than the stiffness times the step."""
    segs, pts = [(200.0, 800.0, 6e8), (100.0, 300.0, 1e8)], [dict(joint=1, weight=5000.0)]
    lo, hi = 150.0, 300.0               # slack at lo, taut at hi: bisect the threshold on XF
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if multisegment(mid, 60.0, segs, pts)[4]["ProfileType"] == "slack" else (lo, mid)
    a, b = multisegment(lo, 60.0, segs, pts), multisegment(hi + 1e-6, 60.0, segs, pts)
    assert a[4]["ProfileType"] == "slack" and b[4]["ProfileType"] == "grounded"
    assert abs(a[3] - b[3]) < 1e-3 and abs(a[2] - b[2]) < 1e-2, (a[:4], b[:4])
