"""Benchmark (issue 20): two cuts of a discover's cost, each measured in one process against the route before.

(b) **the per-state solve from the Newton root's own active set** (``_Search.solve_root``): a root the
    search's Newton probe reached (admissible multipliers, the pairs and taut links it holds) is handed to the
    equations back-end with that active set and those multipliers (``starts.root_start``, as the shift pass
    already did), instead of the shape with the pairs within reach (``_Search.solve_from``), whose active-set
    loop re-decided what the probe had already released.  Measured two ways: per state (the full solves of the
    roots of one search's states, both routes, ms a state), and whole searches (cold: the bead-run memo emptied
    before each; the four cases of ``bench_discover.py``), the route before and this one alternating, with the
    state sets compared (kept / lost / gained, mirror-aware duplicate distance) and the ratio to a single
    default solve at N = 100 (cold, and warm: a second search of the scene, the bead runs replayed).
(a) **bead runs at a coarse resolution, states lifted to N** (``--coarse``; a prototype, here only): the
    search's rounds at N_c = max(30, N // 3) (``shifts=False``, ``verify=False``), each coarse state resampled to
    N and relaxed by a short bead run at N (the strands of a coarse contact lie l_c apart, 3 fine links: no fine
    pair is within reach until the beads close them) with the probe, the shift pass and the reports at N; the
    state set against the default search at N.

Writes studies/output/bench_discover_cuts.json and .png.

Run:  OPENBLAS_NUM_THREADS=1 python studies/bench_discover_cuts.py [--repeats K] [--coarse] [--quick]
(quick: the N = 100 case only)
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

OUT = Path(__file__).resolve().parent / "output"
CASES = (("h", 1.2, 100), ("h", 1.2, 50), ("h", 1.6, 50), ("w", 0.5, 50))
QUICK = "--quick" in sys.argv


def _arg(name, default):
    return sys.argv[sys.argv.index(name) + 1] if name in sys.argv else default


def _scene(parameter, value, N):
    import eqopt
    from eqopt.continuation.sweeps import scene_at
    return scene_at(eqopt.builtin_scene("tent").replace(segments=N), parameter, value)


class _Before:
    """The route before cut (b): a root's full solve from its shape with the pairs within reach."""

    def __enter__(self):
        from eqopt.discovery import search
        self.saved = search._Search.solve_root
        search._Search.solve_root = lambda S, root, how: S.solve_from(root.nodes, root.tension, how, fallback=False)

    def __exit__(self, *exc):
        from eqopt.discovery import search
        search._Search.solve_root = self.saved


def _timed(fn):
    w, c = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - w, time.process_time() - c


def _cold(sc, **kw):
    from eqopt.discovery import discover
    from eqopt.discovery.replay import MEMO
    MEMO.clear()
    return _timed(lambda: discover(sc, **kw))


def compare(sc, a_nodes, b_nodes):
    """Kept / lost / gained between two state sets (lists of node arrays), mirror images allowed."""
    from eqopt.discovery.distance import duplicate_distance, scene_is_mirror_symmetric, state_distance
    tol, mirror = duplicate_distance(sc), scene_is_mirror_symmetric(sc)

    def near(x, pool):
        return min((state_distance(sc, x, y, mirror=mirror) for y in pool), default=np.inf)
    lost = [k for k, x in enumerate(a_nodes) if near(x, b_nodes) > tol]
    gained = [k for k, x in enumerate(b_nodes) if near(x, a_nodes) > tol]
    return {"before": len(a_nodes), "after": len(b_nodes), "kept": len(a_nodes) - len(lost), "lost": lost,
            "gained": gained}


def _describe(found, ks):
    return [f"{found.states[k].stable.value} {found.states[k].label()} (E = {found.states[k].energy})" for k in ks]


def _same_stability(sc, a, b) -> bool:
    """Whether each state of ``a`` has the stability claim of the nearest state of ``b`` (mirror images allowed)."""
    from eqopt.discovery.distance import scene_is_mirror_symmetric, state_distance
    mirror = scene_is_mirror_symmetric(sc)
    return all(s.stable is min(b.states, key=lambda t: state_distance(sc, s.result.nodes, t.result.nodes,
                                                                     mirror=mirror)).stable
               for s in a.states) if a.states and b.states else True


def per_state(sc, found):
    """ms a state of the full solves of the roots of ``found``'s states, by the route before and by cut (b)."""
    from eqopt.discovery.search import _Search
    from eqopt.discovery.starts import probe_newton, warm_start
    from eqopt.options import SolveOptions
    S = _Search(sc, SolveOptions(stability=True, descend=False, verify=False, restart=False), None)
    roots = []
    for s in found.states:
        got = probe_newton(sc, s.result.nodes, warm_start(sc, s.result.nodes, "state").tension)
        if got is not None:
            roots.append(got[0])
    out = {"roots": len(roots)}
    for rep in range(3):
        for name, route in (("before", lambda r: S.solve_from(r.nodes, r.tension, "root", fallback=False)),
                            ("after", lambda r: S.solve_root(r, "root"))):
            res, _w, c = _timed(lambda: [route(r) for r in roots])
            out.setdefault(name + "_ms", []).append(1000 * c / max(len(roots), 1))
            out[name + "_solved"] = sum(1 for x in res if x is not None and x.success)
    for name in ("before", "after"):
        out[name + "_ms"] = float(np.median(out[name + "_ms"]))
    return out


def solve_reference(sc):
    """Median CPU seconds of 5 default solves (repeated: the NLP's continuation cache warm)."""
    import eqopt
    eqopt.solve(sc)
    return float(np.median([_timed(lambda: eqopt.solve(sc))[2] for _ in range(5)]))


def cut_b(repeats):
    rows = []
    for parameter, value, N in CASES[:1] if QUICK else CASES:
        sc = _scene(parameter, value, N)
        ref = solve_reference(sc)
        row = {"case": f"{parameter}={value:g}, N={N}", "solve_cpu": ref, "before_cpu": [], "after_cpu": [],
               "before_warm_cpu": [], "after_warm_cpu": []}
        for _ in range(repeats):
            with _Before():
                a, _w, ca = _cold(sc)
                _a2, _w, ca2 = _timed(lambda: __import__("eqopt").discover(sc))
            b, _w, cb = _cold(sc)
            _b2, _w, cb2 = _timed(lambda: __import__("eqopt").discover(sc))
            row["before_cpu"].append(ca)
            row["after_cpu"].append(cb)
            row["before_warm_cpu"].append(ca2)
            row["after_warm_cpu"].append(cb2)
            cmp = compare(sc, [s.result.nodes for s in a.states], [s.result.nodes for s in b.states])
            cmp["lost"], cmp["gained"] = _describe(a, cmp["lost"]), _describe(b, cmp["gained"])
            same_stab = _same_stability(sc, a, b)
            row.setdefault("states", []).append(cmp | {"bead_steps": (a.bead_steps, b.bead_steps),
                                                        "same_stability": same_stab})
            print(f"{row['case']}: before {ca:.2f} s (warm {ca2:.2f}), after {cb:.2f} s (warm {cb2:.2f}) CPU; "
                  f"solve {ref * 1000:.1f} ms: cold {ca / ref:.0f}x -> {cb / ref:.0f}x, warm {ca2 / ref:.0f}x -> "
                  f"{cb2 / ref:.0f}x; states {cmp}", flush=True)
        row["per_state"] = per_state(sc, b)
        print(f"   per state: {row['per_state']}", flush=True)
        rows.append(row)
    return rows


def coarse_search(sc, Nc=None):
    """Cut (a)'s prototype: the rounds at N_c, each coarse state resampled to N, relaxed at N, shifted, reported."""
    from eqopt.discovery import discover
    from eqopt.discovery.replay import MEMO
    from eqopt.discovery.report import report_states
    from eqopt.discovery.result import Source
    from eqopt.discovery.search import MAX_SHIFT, _Search
    from eqopt.discovery.shifts import expand_by_shifts
    from eqopt.options import SolveOptions
    from eqopt.solve import solve
    from eqopt.theory.limiting import polyline_nodes
    N = sc.segments
    Nc = max(30, N // 3) if Nc is None else Nc
    MEMO.clear()
    t = {}
    coarse, _w, t["coarse_rounds"] = _timed(lambda: discover(sc.replace(segments=Nc), shifts=False, verify=False))
    c0 = time.process_time()
    options = SolveOptions(stability=True, descend=False, verify=False, restart=False)
    S = _Search(sc, options, None)
    S.begin(Source.SOLVE)
    S.offer(solve(sc, options=options.replace(descend=True, restart=True)), "eqopt.solve (descent on)")
    S.offer(solve(sc, options=options.replace(restart=True)), "eqopt.solve (descent off)")
    S.end()
    S.begin(Source.GIVEN)
    S.relax_and_solve_many([(polyline_nodes(s.result.nodes, N), f"coarse state {k} lifted")
                            for k, s in enumerate(coarse.states)])
    S.end()
    t["lift"] = time.process_time() - c0
    c0 = time.process_time()
    S.begin(Source.SHIFT)
    expand_by_shifts(S, list(S.found), MAX_SHIFT)
    S.end()
    t["shift"] = time.process_time() - c0
    c0 = time.process_time()
    states = report_states(sc, S.found, S.options, S.tol, S.symmetric, True)
    t["report"] = time.process_time() - c0
    return coarse, states, t, S.bead_steps


def cut_a():
    rows = []
    for parameter, value, N in CASES[:1] if QUICK else CASES:
        sc = _scene(parameter, value, N)
        ref = solve_reference(sc)
        fine, _w, cf = _cold(sc)
        (coarse, states, t, steps), _w, cc = _timed(lambda: coarse_search(sc))
        cmp = compare(sc, [s.result.nodes for s in fine.states], [s.result.nodes for s in states])
        lost = [fine.states[k] for k in cmp["lost"]]
        from eqopt.discovery.distance import scene_is_mirror_symmetric, state_distance
        from eqopt.discovery.result import contact_blocks
        mirror = scene_is_mirror_symmetric(sc)
        # how far each lost state lies from the route's nearest state (link lengths) and whether that one has the
        # same number of contact blocks (a neighbour in the same shift family: the lumped string's re-indexings)
        near = []
        for s in lost:
            d = [state_distance(sc, s.result.nodes, t.result.nodes, mirror=mirror) for t in states]
            other = states[int(np.argmin(d))]
            blocks = [len(contact_blocks(x.result.warm.pairs())) for x in (s, other)]
            near.append({"links": float(min(d) * sc.x0 / sc.link_length), "nearest": other.label(),
                         "same_blocks": blocks[0] == blocks[1]})
        cmp["lost"] = _describe(fine, cmp["lost"])
        cmp["lost_nearest"] = near
        cmp["gained"] = [f"{states[k].stable.value} {states[k].label()}" for k in cmp["gained"]]
        stable_lost = sum(1 for s in lost if s.stable.value == "stable")
        row = {"case": f"{parameter}={value:g}, N={N}", "solve_cpu": ref, "default_cpu": cf, "coarse_route_cpu": cc,
               "parts_cpu": t, "coarse_states": len(coarse.states), "bead_steps": (fine.bead_steps, coarse.bead_steps,
                                                                                   steps),
               "states": cmp, "stable_lost": stable_lost}
        print(f"{row['case']}: default {cf:.2f} s, coarse route {cc:.2f} s ({t}); coarse states {len(coarse.states)};"
              f" bead steps default {fine.bead_steps}, coarse {coarse.bead_steps} + lift {steps}; {cmp}", flush=True)
        rows.append(row)
    return rows


def main():
    repeats = int(_arg("--repeats", "2"))
    out = {"load_average_start": os.getloadavg()}
    if "--coarse" in sys.argv:
        out["cut_a"] = cut_a()
    else:
        out["cut_b"] = cut_b(repeats)
    out["load_average_end"] = os.getloadavg()
    OUT.mkdir(parents=True, exist_ok=True)
    name = "bench_discover_cuts" + ("_coarse" if "--coarse" in sys.argv else "")
    (OUT / f"{name}.json").write_text(json.dumps(out, indent=1))
    plot(out, OUT / f"{name}.png")


def plot(out, path):
    from eqopt.plot import _finish, new_figure
    fig = new_figure(6, 3.0)
    ax = fig.add_subplot(1, 1, 1)
    if "cut_b" in out:
        rows = out["cut_b"]
        x = np.arange(len(rows))
        for off, key, colour, label in ((-0.3, "before_cpu", "0.6", "before, cold"),
                                        (-0.1, "after_cpu", "C0", "(b), cold"),
                                        (0.1, "before_warm_cpu", "0.8", "before, warm"),
                                        (0.3, "after_warm_cpu", "C2", "(b), warm")):
            ax.bar(x + off, [np.median(r[key]) / r["solve_cpu"] for r in rows], 0.2, color=colour, label=label)
        ax.set_xticks(x, [r["case"] for r in rows], fontsize=7)
        ax.set_title("discover / a single solve at its N (CPU, median of the repeats)", fontsize=8)
    else:
        rows = out["cut_a"]
        x = np.arange(len(rows))
        ax.bar(x - 0.15, [r["default_cpu"] / r["solve_cpu"] for r in rows], 0.3, color="0.6", label="default")
        ax.bar(x + 0.15, [r["coarse_route_cpu"] / r["solve_cpu"] for r in rows], 0.3, color="C0",
               label="coarse rounds + lift")
        ax.set_xticks(x, [f"{r['case']}\n{r['states']['before']} / {r['states']['after']} states" for r in rows],
                      fontsize=7)
        ax.set_title("(a): discover / a single solve at its N (CPU, cold)", fontsize=8)
    ax.axhline(50, color="C3", lw=0.8, ls="--", label="50x")
    ax.set_ylabel("discover / solve (CPU)")
    ax.legend(fontsize=6)
    _finish(fig, path)


if __name__ == "__main__":
    main()
