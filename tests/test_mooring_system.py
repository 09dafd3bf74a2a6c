"""Planar mooring systems (eqopt.mooring.system): lines meeting at free points found by Newton.

References: each free point's balance recomputed from lines solved afresh by ``catenary``/``multisegment`` at
the returned positions (not from the system's stored states); the mirror image of a symmetric system; and a
clump weight modelled two ways - as a point load at a joint of one multi-segment line (the line's own Newton
on the fairlead tension) and as a free point joining two lines (the system's Newton on the point's position).
Both solve to round-off, so agreement to 1e-9 (positions relative to the system's size, forces relative to
the largest tension) leaves margin for the conditioning of the Newton systems.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from eqopt.mooring import CatenaryError, catenary
from eqopt.mooring.multiline import multisegment
from eqopt.mooring.system import make_system, solve_system

CHAIN = dict(length=400.0, weight=1000.0, EA=8e8)
ROPE = dict(length=420.0, weight=30.0, EA=1e8)


def floats_data(east_segments=None, east_points=(), buoyancy=120e3):
    """Two anchors on the seabed (depth 200 m), two submerged floats, three lines: points and lines."""
    points = [dict(name="A1", position=[0.0, -200.0]), dict(name="A2", position=[1000.0, -200.0]),
              dict(name="F1", position=[300.0, -60.0], fixed=False, buoyancy=buoyancy),
              dict(name="F2", position=[700.0, -60.0], fixed=False, buoyancy=buoyancy)]
    lines = [dict(name="west", start="A1", end="F1", segments=[CHAIN]),
             dict(name="span", start="F1", end="F2", segments=[ROPE]),
             dict(name="east", start="A2", end="F2", segments=east_segments or [CHAIN], points=list(east_points))]
    return points, lines


def floats_system(east_segments=None, east_points=(), buoyancy=120e3, friction=0.0):
    return make_system(*floats_data(east_segments, east_points, buoyancy), depth=200.0, friction=friction)


def line_forces_afresh(system, name, pos):
    """Forces of one line on its (start, end) points in the global frame, from a fresh line solve."""
    ln = next(l for l in system.lines if l.name == name)
    rA, rB = np.array(pos[ln.start]), np.array(pos[ln.end])
    sgn = 1.0 if rB[0] >= rA[0] else -1.0
    XF, ZF = abs(rB[0] - rA[0]), rB[1] - rA[1]
    hA = rA[1] + 200.0
    CB = system.friction if hA < 1e-9 else -hA
    segs = [(s.length, s.weight, s.EA) for s in ln.spec.segments]
    pts = [dict(joint=p.joint, weight=p.weight, buoyancy=p.buoyancy) for p in ln.spec.points]
    if len(segs) == 1 and not pts:
        L, W, EA = segs[0]
        fAH, fAV, fBH, fBV, _ = catenary(XF, ZF, L, EA, W, CB=CB)
    else:
        fAH, fAV, fBH, fBV, _ = multisegment(XF, ZF, segs, pts, CB=CB)
    return np.array([sgn * fAH, fAV]), np.array([sgn * fBH, fBV])


@pytest.mark.parametrize("variant", ["uniform", "two segments with a clump", "friction"])
def test_two_anchors_two_floats_three_lines_balance(variant):
    kw = {"uniform": {}, "friction": dict(friction=0.6),
          "two segments with a clump": dict(east_segments=[dict(length=250.0, weight=1000.0, EA=8e8),
                                                           dict(length=150.0, weight=30.0, EA=1e8)],
                                            east_points=[dict(joint=1, weight=40e3)])}[variant]
    system = floats_system(**kw)
    res = solve_system(system)
    assert res.iterations <= 15
    net = {p.name: np.array([0.0, p.buoyancy - p.weight]) for p in system.points if not p.fixed}
    tmax = 0.0
    for ln in system.lines:
        fA, fB = line_forces_afresh(system, ln.name, res.positions)
        tmax = max(tmax, np.hypot(*fA), np.hypot(*fB))
        for name, f in ((ln.start, fA), (ln.end, fB)):
            if name in net:
                net[name] += f
    for name, f in net.items():
        assert np.max(np.abs(f)) < 1e-8 * tmax, f"{name} is not in balance: {f}"
    for name in ("F1", "F2"):
        x, z = res.positions[name]
        assert -200.0 < z < 0.0, "the floats stay submerged above the seabed in these cases"


def test_symmetric_system_has_a_mirror_image_solution():
    res = solve_system(floats_system())
    (x1, z1), (x2, z2) = res.positions["F1"], res.positions["F2"]
    assert abs((x1 + x2) - 1000.0) < 1e-9 * 1000 and abs(z1 - z2) < 1e-9 * 200
    fA1, fA2 = res.point_forces["A1"], res.point_forces["A2"]
    assert abs(fA1[0] + fA2[0]) < 1e-9 * abs(fA1[0]) and abs(fA1[1] - fA2[1]) <= 1e-9 * abs(fA1[0])


def test_clump_as_a_joint_load_equals_clump_as_a_free_point():
    """One line with a clump at joint 1 (multisegment) against two lines meeting at a free point that carries
    the clump (the system's Newton on the point's position)."""
    segs = [(300.0, 1100.0, 7.5e8), (250.0, 200.0, 4e8)]
    XF, ZF, CB = 520.0, 130.0, 0.0
    fAH, fAV, fBH, fBV, info = multisegment(XF, ZF, segs, [dict(joint=1, weight=20e3)], CB=CB)
    assert info["touchdown"] is not None and not info["touchdown"]["joint"], "clump lifted off the seabed"
    joint = info["joints"][0]
    points = [dict(name="anchor", position=[0.0, -150.0]), dict(name="fairlead", position=[XF, -150.0 + ZF]),
              dict(name="clump", position=[250.0, -120.0], fixed=False, weight=20e3)]
    lines = [dict(name="lower", start="anchor", end="clump", segments=[segs[0]]),
             dict(name="upper", start="clump", end="fairlead", segments=[segs[1]])]
    res = solve_system(make_system(points, lines, depth=150.0, friction=CB))
    x, z = res.positions["clump"]
    assert abs(x - joint["x"]) < 1e-9 * XF and abs(z - (-150.0 + joint["z"])) < 1e-9 * XF
    fB = res.point_forces["fairlead"]
    assert abs(fB[0] - fBH) < 1e-9 * abs(fBV) and abs(fB[1] - fBV) < 1e-9 * abs(fBV)


def test_line_listed_from_its_raised_end_is_solved_from_the_anchor():
    """The east leg listed from the float to the anchor (its seabed end last): the same system."""
    a = solve_system(floats_system())
    points, lines = floats_data()
    lines[2].update(start="F2", end="A2")
    b = solve_system(make_system(points, lines, depth=200.0))
    assert b.lines["east"].reversed
    for name in ("F1", "F2"):
        assert np.max(np.abs(np.subtract(a.positions[name], b.positions[name]))) < 1e-9 * 1000


BAD = [
    (dict(lines_patch=("east", "end", "F3")), r"lines\[2\]\.end='F3' is not a point.*does not connect"),
    (dict(lines_patch=("span", "end", "F1")), r"lines\[1\]: start and end are both 'F1'"),
    (dict(island=True), r"points \['G1', 'G2'\] do not connect to any fixed point"),
    (dict(drop_line="east", drop_point="A2"), r"points\[2\] \('F2'\) is free but attached to one line only"),
    (dict(friction=0.5, depth=None), r"seabed\.friction=0\.5 given without a seabed"),
    (dict(point_patch=("F1", "position", [300.0, -250.0])), r"points\[2\]\.position.*below the seabed"),
    (dict(point_patch=("F2", "name", "F1")), r"points\[3\]\.name='F1' is used twice"),
    (dict(point_patch=("F1", "buoyancy", -5.0)), r"points\[2\]\.buoyancy must be >= 0"),
]


@pytest.mark.parametrize("change, match", BAD)
def test_bad_system_input_names_the_field(change, match, monkeypatch):
    import eqopt.mooring.system as sm
    monkeypatch.setattr(sm, "solve_system", None)       # nothing may solve
    points, lines = floats_data()
    if "lines_patch" in change:
        n, k, v = change["lines_patch"]
        next(l for l in lines if l["name"] == n)[k] = v
    if "point_patch" in change:
        n, k, v = change["point_patch"]
        next(p for p in points if p["name"] == n)[k] = v
    if "drop_line" in change:
        lines = [l for l in lines if l["name"] != change["drop_line"]]
    if "drop_point" in change:
        points = [p for p in points if p["name"] != change["drop_point"]]
    if change.get("island"):        # two free points joined to each other only
        points += [dict(name="G1", position=[400.0, -100.0], fixed=False),
                   dict(name="G2", position=[500.0, -100.0], fixed=False)]
        lines += [dict(name="g", start="G1", end="G2", segments=[ROPE]),
                  dict(name="h", start="G2", end="G1", segments=[ROPE])]
    with pytest.raises(ValueError, match=match):
        make_system(points, lines, depth=change.get("depth", 200.0), friction=change.get("friction", 0.0),
                    field="mooring")


def test_a_float_that_cannot_be_held_is_reported():
    """A free point whose lines cannot balance it (a heavy clump on slack lines pulling it below the seabed):
    CatenaryError, not a silent answer."""
    points = [dict(name="A1", position=[0.0, -100.0]), dict(name="A2", position=[200.0, -100.0]),
              dict(name="C", position=[100.0, -50.0], fixed=False, weight=5e6)]
    lines = [dict(name="a", start="A1", end="C", segments=[dict(length=150.0, weight=100.0, EA=1e8)]),
             dict(name="b", start="A2", end="C", segments=[dict(length=150.0, weight=100.0, EA=1e8)])]
    with pytest.raises(CatenaryError):
        solve_system(make_system(points, lines, depth=100.0))


def test_fairlead_stiffness_of_the_system_against_central_differences():
    """The fairlead's stiffness with the free clump point re-balancing (K_ff - K_fu K_uu^-1 K_uf from the
    lines' exact blocks) against central differences of the re-solved system's fairlead force (h = 1e-3 m;
    truncation ~ (h/L)^2, round-off ~ 1e-9 T / h: rtol 1e-6)."""
    def build(fx, fz):
        points = [dict(name="A1", position=[0.0, -150.0]), dict(name="A2", position=[900.0, -150.0]),
                  dict(name="C", position=[250.0, -110.0], fixed=False, weight=5e3),
                  dict(name="FL", position=[fx, fz])]
        lines = [dict(name="a", start="A1", end="C", segments=[dict(length=280.0, weight=1100.0, EA=7.5e8)]),
                 dict(name="b", start="C", end="FL", segments=[dict(length=250.0, weight=200.0, EA=4e8)]),
                 dict(name="c", start="A2", end="FL", segments=[dict(length=300.0, weight=1100.0, EA=7.5e8),
                                                                dict(length=200.0, weight=200.0, EA=4e8)],
                      points=[dict(joint=1, weight=10e3)])]
        return make_system(points, lines, depth=150.0)

    res = solve_system(build(500.0, -20.0))
    assert all(res.lines[k].info["LBot"] > 0.0 for k in "ac"), "both legs rest on the seabed"
    assert set(res.stiffness) == {"FL"}, "anchors on the seabed get no condensed stiffness"
    h = 1e-3

    def force(x, z):
        return solve_system(build(x, z)).point_forces["FL"]

    K = -np.column_stack([(force(500.0 + h, -20.0) - force(500.0 - h, -20.0)) / (2 * h),
                          (force(500.0, -20.0 + h) - force(500.0, -20.0 - h)) / (2 * h)])
    np.testing.assert_allclose(res.stiffness["FL"], K, rtol=1e-6, atol=1e-6 * np.abs(K).max())


@pytest.mark.parametrize("direction", [1.0, -1.0])
def test_sloped_seabed_seen_from_either_direction(direction):
    """One multi-segment line in a system on a seabed sloping 3 deg up towards +x, the fairlead on the +x or
    the -x side of the anchor: the line's own slope is +3 or -3 deg; the system's fairlead force equals
    multisegment's in the line's frame (mirrored for -x) to round-off."""
    segs = [dict(length=200.0, weight=900.0, EA=6e8), dict(length=200.0, weight=300.0, EA=2e8)]
    t = math.tan(math.radians(3.0))
    xB = direction * 330.0
    points = [dict(name="A", position=[0.0, -150.0]), dict(name="B", position=[xB, -30.0])]
    lines = [dict(name="l", start="A", end="B", segments=segs, points=[dict(joint=1, weight=8e3)])]
    res = solve_system(make_system(points, lines, depth=150.0, slope=3.0, friction=0.2))
    ref = multisegment(330.0, 120.0, [(s["length"], s["weight"], s["EA"]) for s in segs], [dict(joint=1, weight=8e3)],
                       CB=0.2, alpha=math.degrees(math.atan(direction * t)))
    fB = res.point_forces["B"]
    assert ref[4]["LBot"] > 0.0
    assert abs(fB[0] - direction * ref[2]) < 1e-12 * abs(ref[3]) and abs(fB[1] - ref[3]) < 1e-12 * abs(ref[3])


def test_multisegment_line_against_moorpys_system():
    """MoorPy 1.3's System (optional: skipped without MoorPy) with one Line per segment and a free Point
    carrying the clump / buoy at each joint, solved at a position tolerance of 1e-6 m: joint positions to
    1e-5 m and the fairlead force to the stiffness times ten times that (MoorPy's tolerance sets the bound;
    eqopt solves to round-off, checked against closed forms in test_mooring_multiseg.py)."""
    mp = pytest.importorskip("moorpy")
    segs = [(150.0, 800.0, 7.5e8), (200.0, 150.0, 2e8), (100.0, 1200.0, 5e8)]
    P = [40000.0, -30000.0]
    XF, ZF, depth = 425.0, 120.0, 200.0
    ms = mp.System(depth=depth)
    g, rho = ms.g, ms.rho
    ms.addPoint(1, [0.0, 0.0, -depth])
    s = 0.0
    for j in range(2):
        s += segs[j][0]
        ms.addPoint(0, [XF * s / 450.0, 0.0, -depth + 0.5 * ZF * s / 450.0], m=max(P[j], 0) / g,
                    v=max(-P[j], 0) / (rho * g), DOFs=[0, 2])
    ms.addPoint(1, [XF, 0.0, -depth + ZF])
    for i, (L, W, EA) in enumerate(segs):
        ms.lineTypes[f"t{i}"] = dict(name=f"t{i}", m=W / g, d_vol=0.0, w=W, EA=EA, MBL=1e12, cost=0.0,
                                     material="x", input_d=0.0, d_nom=0.0)
        ms.addLine(L, f"t{i}", pointA=i + 1, pointB=i + 2)
    ms.initialize()
    ms.solveEquilibrium(tol=1e-6, maxIter=2000)
    fB = ms.pointList[-1].getForces(lines_only=True, xyz=True)
    fAH, fAV, fBH, fBV, info = multisegment(XF, ZF, segs, [dict(joint=1, weight=4e4), dict(joint=2, buoyancy=3e4)])
    tol = 1e-5       # 10x MoorPy's position tolerance; its force error is then at most stiffness x tol
    dF = tol * np.abs(info["stiffnessB"]).max() * 10.0
    assert abs(fB[0] - fBH) < dF and abs(fB[2] - fBV) < dF, (fB, fBH, fBV, dF)
    for j in range(2):
        r = ms.pointList[j + 1].r
        assert abs(r[0] - info["joints"][j]["x"]) < tol and abs(r[2] + depth - info["joints"][j]["z"]) < tol
