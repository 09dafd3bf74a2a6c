"""The tent's complete g - h diagram (L/x0 = 1.5, h/g from 0 to 2): every branch, not only the traced ones.

Issue 20 item 2.  The main branches come from `trace` as in studies/tent_diagram.py: the sagging string traced
up from h/g = 0 into symmetric self-contact (the zipper), the offset zipper switched onto at its branch point,
the arch traced down from h/g = 2.  The other branches come from `eqopt.discover` at h/g = 1.2 (round 0 only:
solve, the theory's families and the contact-pattern seeds, ~25 s at N = 50; a full round costs ~70 s) plus
two constructed starts: the arch just past its symmetry-breaking branch point moved 0.3 and 1.5 link lengths
along its unstable mode and relaxed by the beads (`eqopt.discovery.starts.relax`) at h/g = 1.2 and 1.4.  Every
distinct state that is not on a main branch is traced both ways with `trace` (chained: a segment that turns
back at its start value is continued the other way) to its ends.

Then (a) the jumps of a slow load cycle h/g 0 -> 2 -> 0 read off the diagram (a stable piece ends at a fold,
branch point or contact corner; where the structure lands is decided by a short damped bead run from the lost
state moved 0.3 link lengths along its unstable mode, then Newton) against the paper's bead protocol
(`eqopt.dynamics.load_cycle`, step 0.05, hold <= 40) at the same N, each bead level's end state polished by
Newton and classified by its reduced-Hessian stability; (b) the special points at N = 50, 100, 200.

Writes studies/output/tent_complete.png and studies/output/tent_complete.json (every branch's points, special
points and ends; the diagram's cycle and the bead levels; the N table; docs/tent_complete.md reads them), and
caches every expensive piece under studies/output/tent_complete/ (pickles, not committed; delete one to
recompute it: the whole study is ~25 min on the shared 2-core machine, the bead cycle ~7 of them).

Run:  python studies/tent_complete.py [--no-cycle] [--ns 50,100,200]
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import pickle  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

import eqopt  # noqa: E402
from eqopt.continuation import trace  # noqa: E402
from eqopt.continuation.events import CORNER  # noqa: E402
from eqopt.continuation.sweeps import scene_at  # noqa: E402
from eqopt.discovery import discover  # noqa: E402
from eqopt.discovery.distance import duplicate_distance, state_distance  # noqa: E402
from eqopt.discovery.starts import BEAD_EA, relax, soft_mode_shapes, warm_start  # noqa: E402
from eqopt.options import SolveOptions  # noqa: E402
from eqopt.theory.limiting import polyline_nodes  # noqa: E402

ROOT = Path(__file__).resolve().parent / "output"
CACHE = ROOT / "tent_complete"
L_RATIO, H_MAX, H_FIND = 1.5, 2.0, 1.2
#: a kick along an unstable mode, in link lengths: small (a slow load cycle's imperfection), but well above the
#: beads' stretch bias (~5e-4 x0); 1.5 links (discover's soft-mode amplitude) also reaches a farther basin
KICK, FAR_KICK = 0.3, 1.5
#: load step of a diagram jump's landing run and of the bead cycle
STEP = 0.05
#: a state belongs to a branch when it lies this close (x0) to the branch Newton-continued to its load: a
#: few duplicate distances (0.003 x0 at N = 50), far below the ~l/2 between neighbouring contact states
MATCH = 0.01
#: bead time of a relaxation (units sqrt(rho x0 / g)): a state just past a branch point leaves it at the slow
#: growth rate of its unstable mode (~0.03 - 0.1), so discover's 25 is too short; 100 is the step cap's range
LAND_TIME = 100.0
NEWTON = SolveOptions(stability=True, descend=False, verify=False, restart=False, method="equations")


def tent(N):
    return eqopt.builtin_scene("tent").replace(segments=N, length=L_RATIO)


def cached(key, fn):
    path = CACHE / f"{key}.pkl"
    if path.exists():
        return pickle.loads(path.read_bytes())
    t0 = time.perf_counter()
    out = fn()
    path.write_bytes(pickle.dumps((out, time.perf_counter() - t0)))
    return out, time.perf_counter() - t0


# ---- states -----------------------------------------------------------------------------------------
def newton(scene, nodes, name="start"):
    """Newton on the active set from a shape (the contact pairs it holds), with the reduced-Hessian stability."""
    w = warm_start(scene, nodes, name, stiffness=BEAD_EA)
    return eqopt.solve(scene, options=NEWTON, warm_start=w)


def kicked(eq, amplitude):
    """``eq`` moved ``amplitude`` links along its most unstable mode (antisymmetric part first), both signs."""
    return [x for _n, x in soft_mode_shapes(eq, modes=1, symmetric_scene=True, negative_only=True,
                                             amplitude=amplitude)]


def relax_solve(scene, nodes, name="relaxed", max_time=LAND_TIME):
    bead = relax(scene, nodes, max_time=max_time)
    r = newton(scene, bead.nodes, name)
    if not r.success:   # Newton on the beads' active set failed: the default back-end from the same shape
        r = eqopt.solve(scene, options=NEWTON.replace(method="auto"),
                        warm_start=warm_start(scene, bead.nodes, name, stiffness=BEAD_EA))
    return r, bead


def resampled(eq, N, h):
    """A state of another N: the shape resampled to N links and Newton-corrected at h (contacts from the shape)."""
    sc = scene_at(tent(N), "h", h)
    r = newton(sc, polyline_nodes(eq.nodes, N), f"resampled from N = {eq.scene.segments}")
    if not r.success or state_distance(sc, r.nodes, polyline_nodes(eq.nodes, N)) > 0.05:
        r, _ = relax_solve(sc, polyline_nodes(eq.nodes, N), "resampled and relaxed")
    return r


def area(nodes):
    """Signed area between the string and the chord (x0^2): > 0 above, < 0 below; a loop adds its own."""
    x, y = nodes[:, 0], nodes[:, 1]
    return -0.5 * float(np.sum(x[:-1] * y[1:] - x[1:] * y[:-1]))   # string left to right, chord back: clockwise


def asymmetry(nodes, x0=1.0):
    """|mean node x - x0/2| / x0: 0 for a mirror-symmetric state, the same for a state and its image."""
    return abs(float(np.mean(nodes[:, 0])) - 0.5 * x0) / x0


# ---- branches ---------------------------------------------------------------------------------------
def chain(scene, h0, initial, first_stop, *, stability=True, segments=4, max_points=250):
    """Trace from ``initial`` at ``h0`` towards ``first_stop``; a segment that returns to ``h0`` (the branch
    turned back) is continued from its last point the other way, up to ``segments`` segments."""
    out, stop, start, init = [], first_stop, h0, initial
    for _ in range(segments):
        tr = trace(scene, "h", start, stop, ds=0.02, ds_max=0.1, max_points=max_points, initial=init,
                   stability=stability)
        out.append(tr)
        last = tr.points[-1]
        if not (tr.status.startswith("left range") and abs(last.value - start) < 1e-6 and len(tr) > 2):
            break
        if state_distance(scene, last.nodes, np.asarray(getattr(initial, "nodes", initial))) < MATCH:
            break   # back at the first state: a closed loop
        init = last.equilibrium
        stop = H_MAX if stop < start else 0.0
    return out


def main_branches(N, stability=True):
    sc = tent(N)
    sym = trace(sc, "h", 0.0, H_MAX, ds=0.05, ds_max=0.15, max_points=600, max_folds=1, stability=stability)
    first = next((e.value for e in sym.events if "self-contact" in e.detail), np.inf)
    bps = [b for b in sym.branch_points if b.value > first]
    off = trace(sc, "h", 0.0, H_MAX, ds=0.02, ds_max=0.1, max_points=600, branch_from=bps[0], sense=1,
                max_folds=1, stability=stability) if bps else None
    arch = chain(sc, H_MAX, None, 0.0, stability=stability, segments=2, max_points=300)
    out = {"sagging + symmetric zipper": [sym], "arch": arch}
    if off is not None:
        out["offset zipper"] = [off]
    return out


def discovered_states(N):
    """(h, state, how) of every distinct state found: discover's round 0 at H_FIND and the constructed starts."""
    sc12 = scene_at(tent(N), "h", H_FIND)
    # no shift pass: its whole-link positions of one double strand are N-link states (discover's shift_families)
    found = discover(sc12, max_rounds=0, bead_runs=0, verify=False, shifts=False)
    states = [(H_FIND, s.result, f"discover at h/g = {H_FIND} ({s.source.value}: {s.how})") for s in found.states]
    arch = trace(tent(N), "h", H_MAX, 1.3, ds=0.05, ds_max=0.15, max_points=40)
    past = next(p for p in arch.points if p.row.stability == "unstable")
    for h, amp in ((H_FIND, KICK), (1.4, FAR_KICK)):
        r, bead = relax_solve(scene_at(tent(N), "h", h), kicked(past.equilibrium, amp)[0])
        if r.success:
            states.append((h, r, f"the arch at h/g = {past.value:.4f} (past its branch point) moved {amp} links "
                                 f"along its unstable mode, beads at h/g = {h} (t = {bead.time:.3g}), Newton"))
    return states, found.summary()


def on_branch(branches, h, eq):
    """(names, distance): the branches ``eq`` (at ``h``) lies on - for each branch the traced point nearest to
    it within 0.15 in h, Newton-continued to ``h``, within MATCH x0 (mirror images count) - and the distance
    to the nearest branch (names empty when that is above MATCH).  Several names: the branches share states."""
    sc = eq.scene
    dist = {}
    for name, segs in branches.items():
        pts = [p for tr in segs for p in tr.points if abs(p.value - h) <= 0.15]
        if not pts:
            continue
        p = min(pts, key=lambda p: state_distance(sc, p.nodes, eq.nodes, mirror=True))
        if state_distance(sc, p.nodes, eq.nodes, mirror=True) > 0.3:
            continue   # far from this branch: no need to continue it
        r = newton(sc, p.nodes, "branch point continued")
        if r.success:
            dist[name] = state_distance(sc, r.nodes, eq.nodes, mirror=True)
    best = min(dist.values(), default=np.inf)
    return tuple(n for n, d in dist.items() if d <= MATCH), best


def shape_words(eq):
    """A short name of a contact state: arch or hanging (the sign of the area), the nodes in contact."""
    kind = "arch" if area(eq.nodes) > 0 else "hanging"
    nodes = sorted({n for c in eq.contacts for n in (c.i, c.j)})
    return f"{kind}, contacts at nodes {nodes[0]}-{nodes[-1]}" if nodes else kind


def describe(eq):
    from eqopt.discovery.landing import describe as words
    return words(eq)


# ---- reading the diagram ------------------------------------------------------------------------------
def stable_pieces(branches):
    """(branch, segment index, h_lo, h_hi, end special points) of every stable run of points."""
    out = []
    for name, segs in branches.items():
        for k, tr in enumerate(segs):
            for st, idx in tr.pieces():
                if st != "stable" or len(idx) < 2:
                    continue
                pts = [tr.points[i] for i in idx]
                s_lo, s_hi = pts[0].row.arclength, pts[-1].row.arclength
                ends = [sp for sp in tr.special if s_lo - 1e-9 <= sp.arclength <= s_hi + 1e-3
                        and sp.kind != "event" or (sp.kind == "event" and CORNER in sp.detail
                                                   and s_lo - 1e-9 <= sp.arclength <= s_hi + 1e-3)]
                vals = [p.value for p in pts]
                out.append(dict(branch=name, segment=k, lo=min(vals), hi=max(vals), points=pts, tr=tr,
                                ends=[(sp.kind, sp.value, sp.detail) for sp in ends]))
    return out


def end_of(piece, going_up):
    """The special point that ends a stable piece in the cycle's direction, and the last stable state."""
    pts = sorted(piece["points"], key=lambda p: p.value)
    last = pts[-1] if going_up else pts[0]
    edge = piece["hi"] if going_up else piece["lo"]
    tr = piece["tr"]
    arc = [p.row.arclength for p in piece["points"]]   # the piece's points and the first one past it
    reach = 0.05   # half the largest trace step: a corner just before the piece's first point belongs to it
    cand = [sp for sp in tr.special if min(arc) - reach <= sp.arclength <= max(arc) + reach
            and (sp.kind != "event" or CORNER in sp.detail)]
    sp = min(cand, key=lambda s: abs(s.value - edge)) if cand else None
    return last, sp


def land(N, lost, h_new):
    """Where the structure goes when the state ``lost`` has lost stability or ended: Newton at ``h_new`` from
    it; if that converges nearby and stable, no jump; if unstable, kicked KICK links along its unstable mode;
    else the lost state itself; a damped bead run, then Newton."""
    sc = scene_at(tent(N), "h", h_new)
    cont = eqopt.solve(sc, options=NEWTON, warm_start=lost)
    start = lost.nodes
    if cont.success and state_distance(sc, cont.nodes, lost.nodes) < 0.08:
        if cont.stability is not None and cont.stability.verdict == "stable":
            return cont, "continues"
        start = kicked(cont, KICK)[0]
    if np.min(np.hypot(*np.diff(start, axis=0).T)) < 0.5 * sc.link_length:
        start = polyline_nodes(start, N)   # a slack link shrunk to ~0 (the zipper's tip): the beads cannot start so
    r, bead = relax_solve(sc, start)
    return r, f"bead run t = {bead.time:.3g}"


def piece_at(pieces, branch, h, going_up):
    """The stable piece of ``branch`` that continues from ``h`` in the cycle's direction."""
    c = [p for p in pieces if p["branch"] == branch and p["lo"] - 1e-6 <= h <= p["hi"] + 1e-6
         and ((p["hi"] > h + 1e-6) if going_up else (p["lo"] < h - 1e-6))]
    return max(c, key=lambda p: p["hi"] - p["lo"]) if c else None


def diagram_cycle(N, branches):
    """The slow cycle read off the diagram: follow a stable piece to its end, land, continue."""
    pieces = stable_pieces(branches)
    steps = []
    for going_up, h, branch in ((True, 0.0, "sagging + symmetric zipper"), (False, H_MAX, "arch")):
        for _ in range(20):
            pc = piece_at(pieces, branch, h, going_up)
            if pc is None:
                steps.append(dict(up=going_up, branch=branch, h=h, note="no stable piece continues here"))
                break
            last, sp = end_of(pc, going_up)
            edge = pc["hi"] if going_up else pc["lo"]
            if (going_up and edge >= H_MAX - 1e-6) or (not going_up and edge <= 1e-6):
                steps.append(dict(up=going_up, branch=branch, h_from=h, h_end=edge, end="range end"))
                break
            h_new = (edge + STEP) if going_up else (edge - STEP)   # one step of the bead protocol past the end
            landed, how = land(N, last.equilibrium, h_new)
            names, dist = on_branch(branches, h_new, landed) if landed.success else ((), np.nan)
            go_on = [n for n in names if piece_at(pieces, n, h_new, going_up) is not None]
            target = (branch if branch in go_on else go_on[0]) if go_on else (names[0] if names else None)
            stab = landed.stability.verdict.value if landed.success and landed.stability is not None else "?"
            steps.append(dict(up=going_up, branch=branch, h_from=h, h_end=edge,
                              end=f"{sp.kind} {sp.value:.5f} ({sp.detail})" if sp else "end of the stable points",
                              lands_on=" = ".join(names) or None, distance=dist, landed=describe(landed) if landed.success else "-",
                              landed_stability=stab, how=how, landed_h=h_new))
            if target is None:
                break
            branch, h = target, h_new
    return steps


# ---- the bead protocol ----------------------------------------------------------------------------------
def bead_cycle(N):
    from eqopt.dynamics import DynamicsOptions, load_cycle
    vals = np.round(np.arange(0.0, H_MAX + 1e-9, STEP), 10)
    cyc = load_cycle(tent(N), "h", vals, directions="up-down", options=DynamicsOptions(), hold_time=40.0,
                     progress=False)
    return [dict(h=lv.value, direction=lv.direction, settled=lv.settled, hold=lv.hold_time, nodes=lv.nodes)
            for lv in cyc.levels], cyc.wall_time


def classify_levels(N, levels, branches):
    """Each bead level's end shape polished by Newton at its load (its stability from the reduced Hessian) and
    the branch it lies on."""
    rows = []
    for lv in levels:
        sc = scene_at(tent(N), "h", lv["h"])
        r = newton(sc, lv["nodes"], "bead end state")
        d = state_distance(sc, r.nodes, lv["nodes"]) if r.success else np.nan
        names, dist = on_branch(branches, lv["h"], r) if r.success else ((), np.nan)
        ev = r.stability.eigenvalues if r.success and r.stability is not None else []
        rows.append(dict(h=lv["h"], direction=lv["direction"], settled=bool(lv["settled"]), hold=lv["hold"],
                         newton=r.status.value, bead_to_newton=d, branches=list(names), branch_distance=dist,
                         stability=r.stability.verdict.value if r.success and r.stability is not None else "-",
                         smallest_eigenvalue=float(np.min(np.real(ev))) if len(ev) else np.nan,
                         state=describe(r) if r.success else "-", area=area(lv["nodes"]),
                         asymmetry=asymmetry(lv["nodes"])))
    return rows


def bead_jumps(rows):
    """Consecutive levels of one direction whose Newton-polished states share no branch (or whose contact
    pattern / symmetry words change while no branch is matched)."""
    out = []
    for a, b in zip(rows, rows[1:]):
        if a["direction"] != b["direction"]:
            continue
        if (a["branches"] and b["branches"] and not set(a["branches"]) & set(b["branches"])) or \
                (not (a["branches"] and b["branches"]) and a["branches"] != b["branches"]):
            out.append(dict(direction=a["direction"], h_from=a["h"], h_to=b["h"], branches_from=a["branches"],
                            branches_to=b["branches"], state_from=a["state"], state_to=b["state"],
                            stability_to=b["stability"], distance_to=b["branch_distance"]))
    return out


# ---- N convergence ----------------------------------------------------------------------------------------
def special_points(N, seeds):
    """The special points at N, no stability (the points do not need it): the main branches' (sagging +
    symmetric zipper: branch point and fold; offset zipper: fold; arch: branch point at h/g = L/x0), and for each
    discovered branch off the main family (its N = 50 state resampled to N, traced both ways, two segments
    each) the lowest and highest h/g it reaches (a fold or a contact corner) within [0, 2]."""
    main = main_branches(N, stability=False)
    sym, off, arch = main["sagging + symmetric zipper"][0], main.get("offset zipper", [None])[0], main["arch"][0]
    first = next((e.value for e in sym.events if "self-contact" in e.detail), np.inf)
    out = {"symmetric zipper: branch point": next((b.value for b in sym.branch_points if b.value > first), np.nan),
           "symmetric zipper: fold": sym.folds[0].value if sym.folds else np.nan,
           "offset zipper: fold (the up-jump)": off.folds[0].value if off is not None and off.folds else np.nan,
           "arch: branch point (the down-jump)": next((b.value for b in arch.branch_points), np.nan)}
    for name, (h, eq) in seeds.items():
        r = eq if N == eq.scene.segments else resampled(eq, N, h)
        if not r.success:
            out[f"{name}: lowest h/g"] = out[f"{name}: highest h/g"] = np.nan
            continue
        segs = chain(tent(N), h, r, 0.0, stability=False, segments=2) + \
            chain(tent(N), h, r, H_MAX, stability=False, segments=2)
        vals = np.concatenate([[p.value for p in tr.points] for tr in segs])
        out[f"{name}: lowest h/g"], out[f"{name}: highest h/g"] = float(vals.min()), float(vals.max())
    return out


def stable_end_down(N, h, eq):
    """Where the stable part of the branch through ``eq`` (at ``h``) ends going down, from the first trace
    segment with stability: (the first stable -> unstable change: h/g and kind, the lowest h/g of a stable
    point, the number of stable pieces).  On a sawtooth of contact patterns the first change may be a short
    unstable piece between two stable ones."""
    r = eq if N == eq.scene.segments else resampled(eq, N, h)
    tr = trace(tent(N), "h", h, 0.0, ds=0.02, ds_max=0.1, max_points=250, initial=r)
    st = [p.row.stability for p in tr.points]
    stable = [p.value for p in tr.points if p.row.stability == "stable"]
    pieces = sum(1 for s_, _i in tr.pieces() if s_ == "stable")
    lowest = min(stable) if stable else np.nan
    k = next((i for i in range(1, len(st)) if st[i] != "stable" and st[i - 1] == "stable"), None)
    if k is None:
        return dict(first=np.nan, kind=f"no loss of stability ({tr.status})", lowest=lowest, pieces=pieces)
    s_lo, s_hi = tr.points[k - 1].row.arclength, tr.points[k].row.arclength
    sp = [x for x in tr.special if s_lo - 1e-9 <= x.arclength <= s_hi + 1e-9 and x.kind != "event"]
    corner = [x for x in tr.special if s_lo - 1e-9 <= x.arclength <= s_hi + 1e-9 and CORNER in x.detail]
    if sp or corner:
        x = (sp or corner)[0]
        return dict(first=x.value, kind=x.kind if x.kind != "event" else "contact corner", lowest=lowest,
                    pieces=pieces)
    return dict(first=0.5 * (tr.points[k - 1].value + tr.points[k].value), kind="between two points",
                lowest=lowest, pieces=pieces)


def order(vals, ns):
    """(Richardson estimate, observed order) from three values at doubling N."""
    f1, f2, f3 = vals
    d1, d2 = f2 - f1, f3 - f2
    if d1 == 0 or d2 == 0 or d1 * d2 < 0:
        return np.nan, np.nan
    p = np.log(abs(d1 / d2)) / np.log(ns[2] / ns[1])
    return f3 + d2 / (2 ** p - 1), p


# ---- output ---------------------------------------------------------------------------------------------
def point_rows(tr):
    return [dict(h=p.value, area=area(p.nodes), asymmetry=asymmetry(p.nodes), energy=p.row.energy,
                 stability=p.row.stability, smallest_eigenvalue=p.row.smallest_eigenvalue,
                 contacts=p.row.contacts, check_ok=bool(p.row.check_ok)) for p in tr.points]


def draw(branches, rows, path, N):
    from eqopt.plot import _finish, new_figure
    fig = new_figure(13.0, 8.0)
    axes = [fig.add_subplot(2, 1, k) for k in (1, 2)]
    colors = ["tab:blue", "tab:red", "tab:green", "tab:purple", "tab:orange", "tab:brown", "tab:olive", "tab:cyan"]
    marks = {"fold": "F", "branch point": "B", "event": "E"}
    for z, (c, (name, segs)) in enumerate(zip(colors, branches.items())):
        z = 10 - z   # the main branches on top: the discovered ones on the main family run under them
        first = True
        for tr in segs:
            xs = np.array([p.value for p in tr.points])
            ys = [np.array([area(p.nodes) for p in tr.points]), np.array([asymmetry(p.nodes) for p in tr.points])]
            for st, idx in tr.pieces():
                for ax, y in zip(axes, ys):
                    ax.plot(xs[idx], y[idx], "-" if st == "stable" else "--", color=c, lw=2 if st == "stable" else 1,
                            label=name if first and ax is axes[0] else None, zorder=z)
                first = False
            for sp in tr.special:
                if sp.kind == "event" and CORNER not in sp.detail:
                    continue
                k = int(np.argmin([abs(p.row.arclength - sp.arclength) for p in tr.points]))
                for ax, y in zip(axes, ys):
                    if sp.kind == "event":   # contact corners are many (the sawtooth): a dot each
                        ax.plot([sp.value], [y[k]], ".", ms=3, color=c, zorder=z)
                    else:
                        ax.annotate(marks[sp.kind], (sp.value, y[k]), fontsize=9, color=c, fontweight="bold",
                                    zorder=20)
    for d, m, col in (("up", "^", "k"), ("down", "v", "tab:gray")):
        sel = [r for r in rows if r["direction"] == d]
        axes[0].plot([r["h"] for r in sel], [r["area"] for r in sel], m, ms=4, mfc="none", color=col,
                     label=f"beads, load cycle {d} (step {STEP})")
        axes[1].plot([r["h"] for r in sel], [r["asymmetry"] for r in sel], m, ms=4, mfc="none", color=col)
    bad = [r for r in rows if r["stability"] == "unstable"]
    for ax, key in zip(axes, ("area", "asymmetry")):
        ax.plot([r["h"] for r in bad], [r[key] for r in bad], "x", ms=7, color="r", zorder=30,
                label="bead level settled on an UNSTABLE state (Newton-polished)" if ax is axes[0] else None)
    axes[0].set_ylabel("area between string and chord / x0²")
    axes[1].set_ylabel("|mean x − x0/2| / x0 (asymmetry)")
    axes[1].set_xlabel("h/g")
    axes[0].set_title(f"tent g − h, L/x0 = {L_RATIO}, N = {N}: every branch found (solid stable, dashed unstable; "
                      "F fold, B branch point, dots: contact corners)")
    axes[0].legend(fontsize=7, ncol=2)
    for ax in axes:
        ax.set_xlim(-0.02, H_MAX + 0.02)
        ax.grid(alpha=0.3)
    fig.tight_layout()
    _finish(fig, path)


def all_branches(N):
    """The main branches and the discovered ones not on them: {name: [TraceResult, ...]}, the seeds
    {name: (h, state)} and a log of what each discovered state was."""
    branches, t_main = cached(f"main_N{N}", lambda: main_branches(N))
    (states, summary), t_found = cached(f"found_N{N}", lambda: discovered_states(N))
    log, seeds = [], {}
    for k, (h, eq, how) in enumerate(states):
        names, dist = on_branch(branches, h, eq)
        words = describe(eq)
        if names:
            log.append(dict(state=k, h=h, state_words=words, how=how, on=" = ".join(names), distance=dist))
            continue
        label = f"found {len(seeds) + 1}: {shape_words(eq)}"
        segs, _t = cached(f"branch_N{N}_{k}", lambda: chain(tent(N), h, eq, 0.0) + chain(tent(N), h, eq, H_MAX))
        branches[label] = segs
        seeds[label] = (h, eq)
        log.append(dict(state=k, h=h, state_words=words, how=how, on=f"new branch '{label}'", distance=dist,
                        energy=eq.energy, smallest_eigenvalue=float(np.min(eq.stability.eigenvalues))))
    return branches, seeds, log, summary, dict(main=t_main, discover=t_found)


def reaches_both_ends(segs):
    """A discovered branch whose trace reaches h/g = 0 and 2: it lies on the main (symmetric) family."""
    vals = [p.value for tr in segs for p in tr.points]
    return min(vals) <= 1e-6 and max(vals) >= H_MAX - 1e-6


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--segments", type=int, default=50)
    ap.add_argument("--ns", default="50,100,200", help="the N of the convergence table")
    ap.add_argument("--no-cycle", action="store_true", help="skip the bead load cycle")
    ap.add_argument("--stable-end-ns", default="50,100",
                    help="the N at which the curled arch's stable end is traced with stability (N = 200: slow)")
    args = ap.parse_args()
    CACHE.mkdir(parents=True, exist_ok=True)
    N = args.segments
    branches, seeds, log, summary, times = all_branches(N)
    print(summary, flush=True)
    for row in log:
        print(row, flush=True)
    steps, _t = cached(f"diagram_cycle_N{N}", lambda: diagram_cycle(N, branches))
    for s in steps:
        print(s, flush=True)
    rows, jumps = [], []
    if not args.no_cycle:
        (levels, wall), t_cyc = cached(f"cycle_N{N}", lambda: bead_cycle(N))
        rows, _t = cached(f"cycle_rows_N{N}", lambda: classify_levels(N, levels, branches))
        jumps = bead_jumps(rows)
        for j in jumps:
            print(j, flush=True)
    ns = [int(x) for x in args.ns.split(",")]
    off_main = {k: v for k, v in seeds.items() if not reaches_both_ends(branches[k])}
    conv, kinds = {}, {}
    for n in ns:
        conv[n], _t = cached(f"special_N{n}", lambda: special_points(n, off_main))
        curled = next((k for k in off_main if "34-50" in k or "0-16" in k), None)   # the one-end-curled arch
        if curled is not None and str(n) in args.stable_end_ns.split(","):
            end, _t = cached(f"stable_end2_N{n}", lambda: stable_end_down(n, *off_main[curled]))
            conv[n] = {**conv[n], f"{curled}: first loss of stability going down": end["first"],
                       f"{curled}: lowest stable h/g going down": end["lowest"]}
            kinds[n] = dict(kind=end["kind"], stable_pieces=end["pieces"])
        print(n, conv[n], flush=True)
    draw(branches, rows, ROOT / "tent_complete.png", N)
    doc = dict(scene=dict(name="tent", L_over_x0=L_RATIO, load="g - h", N=N, h_range=[0.0, H_MAX]),
               discover_summary=summary, discovered=log, times=times,
               branches={name: [dict(points=point_rows(tr), special=[sp.as_dict() for sp in tr.special],
                                     end=dict(status=tr.status, message=tr.message, h=tr.points[-1].value))
                                for tr in segs] for name, segs in branches.items()},
               diagram_cycle=steps, bead_levels=rows, bead_jumps=jumps,
               special_points_vs_N={str(n): conv[n] for n in ns},
               curled_arch_stable_end_kind={str(n): kinds.get(n) for n in ns},
               special_points_order={k: dict(zip(("richardson", "order"), order([conv[n].get(k, np.nan)
                                                                                    for n in ns], ns)))
                                     for k in conv[ns[0]]} if len(ns) == 3 else {})
    (ROOT / "tent_complete.json").write_text(json.dumps(doc, indent=1, default=float))
    print("wrote", ROOT / "tent_complete.json")


if __name__ == "__main__":
    main()
