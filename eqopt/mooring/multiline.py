"""``multisegment()``: one mooring line made of segments with their own length, weight and EA, with clump
weights and buoys at the joints, between end A (anchor) and end B (fairlead); MoorPy's conventions.

Same frame, signs and ``CB`` meaning as :func:`eqopt.mooring.catenary`: end A at the origin, B at (XF, ZF), x
from A towards B, z up; ``CB >= 0``: A on the seabed, friction coefficient CB on the grounded part (fully
mobilised towards the anchor, MoorPy's convention; ``friction=`` chooses the other extreme or the range);
``CB < 0``: the seabed lies -CB below A (no friction; the line must not touch it); ``seabed=False``: no seabed
at all.  Solved exactly: per-segment elastic catenaries and grounded pieces (:mod:`._multi`), Newton on the
two end-point equations in the fairlead tension (HF, VF).
"""

from __future__ import annotations

import math

import numpy as np

from ._multi import MultiFrame, evaluate, slack, slack_pieces
from ._solve import CatenaryError, FrameLine, initial_guesses, newton
from .catenary import FRICTION_CONVENTIONS, common_arguments
from .profile import HangPiece, LineProfile
from .segments import line_spec

__all__ = ["multisegment", "FRICTION_CONVENTIONS"]

#: an end within this fraction of the line length of the seabed lies on it (MoorPy 1.3's margin)
ON_SEABED_RTOL = 1e-5
#: a suspended part may dip below the seabed by this fraction of the line length (round-off of the profile)
CLEARANCE_RTOL = 1e-9


def multisegment(XF, ZF, segments, points=(), CB=0.0, alpha=0.0, *, seabed=True, friction="toward_anchor",
                 HF0=0.0, VF0=0.0, Tol=1e-6, MaxIter=100, nNodes=20):
    """Statics of a multi-segment elastic line from end A (``segments[0]``'s start) to end B.

    ``segments``: a list of :class:`~eqopt.mooring.segments.Segment`, dicts ``{length, weight, EA}`` or
    ``(length, weight, EA)`` triples (m, N/m in water (negative: buoyant), N); ``points``: point loads at
    joints, :class:`~eqopt.mooring.segments.PointLoad` or dicts ``{joint, weight, buoyancy}`` (joint j lies
    between segments j and j+1, 1-based; weight and buoyancy in N, in water).  ``CB``, ``alpha``, ``HF0``,
    ``VF0``, ``Tol``, ``MaxIter``, ``nNodes`` and ``friction`` as in :func:`eqopt.mooring.catenary`.

    Returns ``(fAH, fAV, fBH, fBV, info)``: the forces of the line on A and B (MoorPy's signs) and ``info``
    with ``HF, VF`` (tension components at B), ``HA, VA`` (at A, along s), ``LBot``, ``touchdown`` (None, or
    ``{"segment": i, "joint": bool}``, 0-based segment), ``stiffnessB`` (2x2 d(HF, VF)/d(XF, ZF), exact by
    the implicit-function theorem), ``segment_stretch`` (per segment, m), ``stretch``, ``segments`` (per
    segment: name, length, grounded length, stretch, tension at both ends), ``joints`` (s, x, z, net load of
    each joint), ``profile`` (a :class:`~eqopt.mooring.profile.LineProfile`: tension/angle/position at any
    s), nodal ``s, X, Z, Te, angle``, ``iterations``, ``residual``; with ``friction="range"`` also
    ``range``: the (min, max) of fAH, fAV, fBH, fBV and LBot over the two friction extremes.
    """
    spec = line_spec(segments, points)
    XF, ZF, CB, alpha_deg, HF0, VF0, Tol = common_arguments(XF, ZF, CB, alpha, HF0, VF0, Tol, nNodes, MaxIter,
                                                            friction)
    if XF == 0.0:
        raise ValueError("XF=0: a vertical multi-segment line is not supported (use XF > 0)")
    L = spec.length
    al = math.radians(alpha_deg)
    if not seabed:
        if CB != 0.0 or alpha_deg != 0.0:
            name, val = ("CB", CB) if CB != 0.0 else ("alpha", alpha)
            raise ValueError(f"{name}={val!r} describes a seabed (friction or its depth/slope), but seabed=False: "
                             "friction without a seabed")
        hA = math.inf
    else:
        hA = max(0.0, -CB)
        hB = ZF + hA - XF * math.tan(al)
        if abs(hB) < ON_SEABED_RTOL * L:
            hB = 0.0
        if hB < 0.0:
            raise ValueError(f"end B lies {-hB:.6g} m below the seabed (ZF={ZF!r}, CB={CB!r}, alpha={alpha!r})")
        if hB == 0.0:
            raise ValueError(f"end B lies on the seabed (ZF={ZF!r}, CB={CB!r}): list the segments from the "
                             "seabed end (end A is the anchor end) or use catenary() for a line all on the seabed")
    mu = max(CB, 0.0) if seabed else 0.0
    if mu > 0.0:
        check_friction(spec, CB)
    call = f"multisegment({XF}, {ZF}, <{len(spec.segments)} segments, {len(spec.points)} point loads>, CB={CB})"

    def solve(m, nodes):
        p = MultiFrame(XF, ZF, tuple(s.length for s in spec.segments), tuple(s.weight for s in spec.segments),
                       tuple(s.EA for s in spec.segments), spec.P, m, hA, al)
        return _solve(p, spec, HF0, VF0, Tol, int(MaxIter), nodes, call)

    if friction == "away_from_anchor":
        return solve(-mu, int(nNodes))
    out = solve(mu, int(nNodes))
    if friction == "range":
        other = solve(-mu, 0) if mu > 0.0 else out
        rng = {k: (min(a, b), max(a, b)) for k, a, b in zip(("fAH", "fAV", "fBH", "fBV"), out[:4], other[:4])}
        rng["LBot"] = tuple(sorted((out[4]["LBot"], other[4]["LBot"])))
        out[4]["range"] = rng
    return out


def check_friction(spec, CB, *, at_end: bool = False):
    """Friction (CB > 0) needs a part of the line that can rest on the seabed: the segment at the anchor
    (``segments[0]``, or the last one when the line rests on the seabed at its end point) heavier than water,
    and buoys that do not lift the whole line.  Names the field (prefixed by ``spec.field``)."""
    pre = f"{spec.field}." if spec.field else ""
    segs = spec.segments
    k = len(segs) - 1 if at_end else 0
    if segs[k].weight <= 0.0:
        raise ValueError(f"{pre}segments[{k}].weight={segs[k].weight!r} <= 0 with friction CB={CB!r} > 0: the "
                         "segment at the anchor is not heavier than water and cannot rest on the seabed "
                         "(use CB <= 0)")
    if spec.weight <= 0.0:
        lifts = [(p.buoyancy, i) for i, p in enumerate(spec.points) if p.buoyancy > 0.0]
        lift = sum(b for b, _ in lifts)
        which = f"{pre}points[{max(lifts)[1]}].buoyancy" if lifts else f"{pre}segments (buoyant)"
        raise ValueError(f"{which}: the buoys (total {lift:.6g} N) lift the whole line, which weighs "
                         f"{spec.weight + lift:.6g} N in water without them, so no part of it rests on the seabed "
                         f"and friction CB={CB!r} has nothing to act on (use CB <= 0, or less buoyancy)")


def _starts(p: MultiFrame, HF0, VF0):
    """The single-line guesses of a uniform line with the same length, total weight and compliance."""
    Weq = sum(w * ell for w, ell in zip(p.Ws, p.Ls)) / p.L + sum(p.P) / p.L
    EAeq = p.L / sum(ell / ea for ell, ea in zip(p.Ls, p.EAs))
    sign = 1.0 if Weq >= 0.0 else -1.0
    Wg = max(abs(Weq), 1e-9 * max(abs(w) for w in p.Ws) + 1e-12)
    q = FrameLine(p.XF, sign * p.ZF, p.L, EAeq, Wg, 0.0, math.inf, math.inf, 0.0)
    out = [(HF0, VF0)] if HF0 > 0.0 else []
    out += [(H, sign * V) for H, V in initial_guesses(q)]
    return out


def _solve(p: MultiFrame, spec, HF0, VF0, Tol, MaxIter, nNodes, call):
    sl = slack(p)
    if sl is not None:
        return _slack_result(p, spec, sl, nNodes, call)
    starts = _starts(p, HF0, VF0)
    try:
        H, V, J, td, res, it = newton(p, starts, MaxIter, Tol, fun=evaluate)
    except CatenaryError as exc:
        raise CatenaryError(f"{call}: {exc}") from None
    _, _, J, td, pieces, seg_stretch, (TA_H, TA_V) = evaluate(p, H, V, record=True)
    _check_solution(p, spec, td, pieces)
    jxH, jxV, jzH, jzV = J
    det = jxH * jzV - jxV * jzH
    K = np.array([[jzV, -jxV], [-jzH, jxH]]) / det
    LBot = 0.0 if td is None else (p.s0[td.segment] + p.Ls[td.segment] - td.ell if td.ell is not None
                                   else sum(p.Ls[:td.segment]))
    tdd = None if td is None else {"segment": min(td.segment, len(p.Ls) - 1), "joint": td.ell is None}
    return _result(p, spec, pieces, seg_stretch, H, V, TA_H, TA_V, LBot, tdd, K, nNodes,
                   dict(call=call, iterations=it, residual=res,
                        ProfileType="suspended" if td is None else "grounded"))


def _slack_result(p: MultiFrame, spec, sl, nNodes, call):
    s_td, VF, kv, k = sl
    pieces, seg_stretch = slack_pieces(p, s_td)
    K = np.array([[0.0, 0.0], [-p.ta * kv, kv]])     # moving B changes only its height above the seabed
    return _result(p, spec, pieces, seg_stretch, 0.0, VF, 0.0, 0.0, s_td, {"segment": k, "joint": False}, K,
                   nNodes, dict(call=call, iterations=0, residual=0.0, ProfileType="slack"))


def _result(p, spec, pieces, seg_stretch, H, V, TA_H, TA_V, LBot, touchdown, K, nNodes, info):
    prof = LineProfile(p.L, min(p.EAs), pieces, XF=p.XF, ZF_frame=p.ZF)
    info.update(HF=H, VF=V, HA=TA_H, VA=TA_V, LBot=LBot, touchdown=touchdown, stiffnessB=K,
                segment_stretch=np.array(seg_stretch), stretch=float(sum(seg_stretch)), profile=prof)
    info["L_stretched"] = p.L + info["stretch"]
    ends = _segment_ends(p, pieces)
    info["segments"] = [dict(name=seg.name or f"segment {i + 1}", length=seg.length, weight=seg.weight, EA=seg.EA,
                             grounded=float(min(max(LBot - p.s0[i], 0.0), seg.length)),
                             stretch=float(seg_stretch[i]), tension_A=ends[i][0], tension_B=ends[i][1])
                        for i, seg in enumerate(spec.segments)]
    info["joints"] = [dict(joint=j, s=p.s0[j], x=ends[j - 1][2], z=ends[j - 1][3], net_load=p.P[j - 1])
                      for j in range(1, len(p.Ls))]
    if nNodes:
        s = np.linspace(0.0, p.L, nNodes)
        X, Z, tx, tz = prof.state_at(s)
        info.update(s=s, X=X, Z=Z, Te=np.hypot(tx, tz), angle=np.degrees(np.arctan2(tz, tx)))
    # MoorPy's signs: forces of the line on its ends
    return TA_H, TA_V, -H, -V, info


def _segment_ends(p: MultiFrame, pieces):
    """Per segment: tension just inside its A end and its B end, and the position of its B end (scalar, from
    the pieces; a piece may cover part of a segment, a whole one, or several: a slack line's seabed part)."""
    eps = 1e-12 * p.L

    def piece_at(s, after):
        for q in pieces:
            if (q.s1 > s + eps) if after else (q.s1 >= s - eps):
                return q
        return pieces[-1]

    out = []
    for i in range(len(p.Ls)):
        a, b = p.s0[i], p.s0[i] + p.Ls[i]
        first, last = piece_at(a, True), piece_at(b, False)
        x, z = last.point(b - last.s0)
        out.append((first.tension(a - first.s0), last.tension(b - last.s0), x, z))
    return out


def _check_solution(p: MultiFrame, spec, td, pieces):
    """Raise where the solved profile is not a state this model describes (buoyant parts on the seabed, a second
    seabed contact)."""
    if td is not None:
        i = td.segment
        grounded_segments, grounded_joints = (range(i + 1), range(i)) if td.ell is not None else (range(i),
                                                                                                  range(i - 1))
        for k in grounded_segments:
            if p.Ws[k] < 0.0:
                raise CatenaryError(f"segments[{k}] (weight {p.Ws[k]:g} N/m) is buoyant but would lie on the "
                                    "seabed: it lifts off in an arch, a second seabed contact this solver does not "
                                    "model")
        for k in grounded_joints:
            if p.P[k] < 0.0:
                raise CatenaryError(f"the buoy at joint {k + 1} would rest on the seabed: it lifts the line there "
                                    "into an arch, a second seabed contact this solver does not model")
    if not math.isfinite(p.hA):
        return
    tol = CLEARANCE_RTOL * p.L
    for piece in pieces:
        if not isinstance(piece, HangPiece):
            continue
        ell = piece.s1 - piece.s0
        sigs = [0.0, ell]
        if piece.W > 0.0:
            sig = (piece.H * p.ta - piece.V0) / piece.W
            if 0.0 < sig < ell:
                sigs.append(sig)
        for sig in sigs:
            x, z = piece.point(sig)
            gap = z - (-p.hA + x * p.ta)
            if gap < -tol:
                raise CatenaryError(f"the suspended line passes {-gap:.4g} m below the seabed at s = "
                                    f"{piece.s0 + sig:.6g} m: it touches the seabed away from the anchor, which "
                                    "multisegment() does not model (a lazy-wave sag bend or a line between two "
                                    "raised ends); use catenary() for one segment, or a shorter line")
