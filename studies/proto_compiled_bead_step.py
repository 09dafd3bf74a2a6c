"""Study (issue 20): what a compiled bead step would buy - a numba prototype measured against BeadState / BeadBatch.

A study only: eqopt is unchanged and does not depend on numba; this script imports it (``pip install numba``)
and exits with a message when it is absent.  The kernel (``studies/_bead_kernel.py``) is BeadState.step of
discover's relaxations (``eqopt.discovery.starts.RELAX_OPTIONS``) for the tent's loads (gravity, pressure h,
wind w) and the repulsion, ``check_every`` = 20 steps a call; the neighbour list is rebuilt by the library's own
k-d tree code when the kernel says the rebuild rule fired (same pairs, same order).  Measured, in one process:

1. agreement: every contact seed (``contact_seeds``) of tent g - h at h/g = 1.2, N = 50, 100, 200 (and g - w at
   w/g = 0.5, N = 100), BeadState and the kernel side by side in blocks of 20 steps until both have met the
   settling rule (BeadState.run's velocity rule; no saddle check) or t = RELAX_TIME: the largest node
   difference after every block, where each run settles, and the difference of the settled states;
2. cost: CPU time per step, BeadState.step against the kernel (one run) and BeadBatch.step against the kernel
   over K runs, interleaved blocks of 500 steps, medians; the first call's JIT compile time (a fresh numba
   cache) and, with ``cache=True``, a second process's load time;
3. the bead part of a cold discover (tent g - h, h/g = 1.2, N = 100): its lockstep iterations counted by batch
   size, times the measured per-iteration cost of each.

Writes studies/output/proto_compiled_bead_step.json and .png.

Run:  OPENBLAS_NUM_THREADS=1 python studies/proto_compiled_bead_step.py [--quick | --plot-only]
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import json  # noqa: E402
import math  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from collections import Counter  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

OUT = Path(__file__).resolve().parent / "output"
HERE = Path(__file__).resolve().parent
QUICK = "--quick" in sys.argv
#: agreement and timing sizes; steps from a seed to the timed contact-rich state; steps per timed block
SIZES = (50, 100) if QUICK else (50, 100, 200)
WARM_STEPS, BLOCK, BLOCKS = 3000, 500, (5 if QUICK else 15)
#: batch sizes timed (discover's batches hold 1 - 6 runs)
BATCHES = (1, 2, 3, 4, 5, 6)


NUMBA_IMPORT_S = None


def _numba():
    global NUMBA_IMPORT_S
    t0 = time.perf_counter()
    try:
        import numba
    except ImportError:
        return None
    NUMBA_IMPORT_S = time.perf_counter() - t0
    return numba


class CompiledRuns:
    """K runs of one scene (BeadStates at the same step) advanced by the kernel; the neighbour lists rebuilt
    by :class:`eqopt.dynamics.repulsion.Repulsion` (the library's k-d tree) when the kernel asks."""

    def __init__(self, states):
        import _bead_kernel as kern
        from eqopt.dynamics.repulsion import Repulsion
        self.kern = kern
        s0 = states[0]
        why = kern.supported(s0)
        if why is not None:
            raise NotImplementedError(f"the prototype kernel does not cover {why}")
        K = len(states)
        self.par = kern.parameters(s0)
        self.fdead = np.ascontiguousarray(s0._F_dead)
        self.X = np.stack([s.X for s in states]).astype(float)
        self.V = np.stack([s.V for s in states]).astype(float)
        self.A = np.stack([s.A for s in states]).astype(float)
        self.F, self.acc, self.H = (np.zeros_like(self.X) for _ in range(3))
        self.reps = []
        for s in states:
            rep = Repulsion(s0.rc, s0._rep_c, s0.opt.skin, s0.l)
            if s._rep.X_ref is None:
                rep.build(s.X)
            else:
                rep.set_pairs(s._rep.pairs)
                rep.X_ref = s._rep.X_ref.copy()
            self.reps.append(rep)
        self.Xref = np.stack([r.X_ref for r in self.reps])
        self.cap = 0
        self.PI = self.PJ = self.W = None
        self.NP = np.zeros(K, dtype=np.int64)
        self._grow(max(64, 2 * max(len(r.pairs) for r in self.reps)))
        for k in range(K):
            self._set_pairs(k)
        self.ST = np.array([[s.t, s.dt, 1.0, math.nan] for s in states])
        flags = (s0.opt.dt_adjust_every, int(bool(s0._live)), int(s0.repulsive))
        self.IST = np.array([[s.steps, *flags] for s in states], dtype=np.int64)
        self.rebuilds = 0
        self.rebuild_s = 0.0   # wall time in the k-d tree rebuilds (Python, the library's Repulsion.build)

    def _grow(self, cap):
        K = self.X.shape[0]
        PI, PJ, W = np.zeros((K, cap), np.int64), np.zeros((K, cap), np.int64), np.zeros((K, cap, 2))
        if self.PI is not None:
            PI[:, :self.cap], PJ[:, :self.cap] = self.PI, self.PJ
        self.PI, self.PJ, self.W, self.cap = PI, PJ, W, cap

    def _set_pairs(self, k):
        rep = self.reps[k]
        m = len(rep.pairs)
        if m > self.cap:
            self._grow(2 * m)
        self.PI[k, :m], self.PJ[k, :m], self.NP[k] = rep._i, rep._j, m
        self.Xref[k] = rep.X_ref

    def block(self, nsteps: int) -> None:
        """``nsteps`` steps of every run (one kernel call, another after each list rebuild)."""
        K = self.X.shape[0]
        todo = np.full(K, nsteps, dtype=np.int64)
        resume = np.zeros(K, dtype=np.bool_)
        done = np.zeros(K, dtype=np.int64)
        while True:
            self.kern.advance_many(self.X, self.V, self.A, self.F, self.acc, self.W, self.H, self.Xref, self.fdead,
                                   self.PI, self.PJ, self.NP, self.par, self.ST, self.IST, todo, resume, done)
            short = done < todo
            if not short.any():
                return
            t0 = time.perf_counter()
            for k in np.flatnonzero(short):
                self.reps[k].build(self.X[k])
                self._set_pairs(k)
                self.rebuilds += 1
            self.rebuild_s += time.perf_counter() - t0
            todo = np.where(short, todo - done, 0)
            resume = short.copy()

    def t(self, k=0) -> float:
        return float(self.ST[k, 0])

    def max_velocity(self, k=0) -> float:
        return float(np.max(np.abs(self.V[k])))


class _Settle:
    """BeadState.run's velocity settling rule (no saddle check), applied after every block."""

    def __init__(self, opt):
        self.opt, self.quiet, self.at = opt, None, None

    def check(self, t, vmax):
        opt = self.opt
        if self.at is None and t >= opt.min_time and vmax < opt.velocity_tol:
            self.quiet = t if self.quiet is None else self.quiet
            if t - self.quiet >= opt.settle_window:
                self.at = t
        elif self.at is None:
            self.quiet = None
        return self.at is not None


def agreement(sc, name, opts, t_cap, step_cap):
    """One seed relaxed by BeadState and by the kernel side by side (see the module docstring, part 1)."""
    from eqopt.dynamics import BeadState
    a = BeadState(sc, opts, name[1])
    b = CompiledRuns([BeadState(sc, opts, name[1])])
    sa, sb = _Settle(opts), _Settle(opts)
    every = opts.check_every
    steps, diffs = [], []
    while True:
        go_a = not sa.at and a.t < t_cap and a.steps < step_cap
        go_b = not sb.at and b.t() < t_cap and b.IST[0, 0] < step_cap
        if not (go_a or go_b):
            break
        if go_a:
            for _ in range(every):
                a.step()
            sa.check(a.t, a.max_velocity())
        if go_b:
            b.block(every)
            sb.check(b.t(), b.max_velocity())
        if a.steps == b.IST[0, 0]:
            steps.append(a.steps)
            diffs.append(float(np.max(np.abs(a.X - b.X[0]))) * sc.x0)
    d = np.array(diffs)
    nz = np.flatnonzero(d > 0.0)
    return {"seed": name[0], "steps": steps[::5], "max_node_difference": d[::5].tolist(),
            "identical_steps": (int(steps[nz[0] - 1]) if nz[0] > 0 else 0) if nz.size else int(steps[-1]),
            "first_difference": float(d[nz[0]]) if nz.size else 0.0,
            "difference_at_5000": float(d[min(len(d), 5000 // every) - 1]),
            "numpy": {"settled": sa.at is not None, "t": a.t, "steps": a.steps},
            "compiled": {"settled": sb.at is not None, "t": b.t(), "steps": int(b.IST[0, 0]), "rebuilds": b.rebuilds},
            "final_difference": float(np.max(np.abs(a.X - b.X[0]))) * sc.x0}


def pow_check(sc, seed, opts, steps=5000):
    """Part 1b: BeadState with its repulsion's ``r ** -6`` taken by glibc's ``pow`` (the kernel's; numpy's own
    is its SIMD power) against the kernel: the largest node difference over ``steps`` steps (0: the kernel
    does BeadState's floating-point operations, pow aside)."""
    from eqopt.dynamics import BeadState
    from eqopt.dynamics.repulsion import Repulsion
    push = Repulsion.push

    def glibc_push(self, Z, i, j, scatter, F):
        d = Z[j] - Z[i]
        r = np.abs(d)
        mag = np.array([math.pow(v, -6.0) for v in r])   # the one change: r ** -6 as the kernel takes it
        mag -= self._rc_6
        np.maximum(mag, 0.0, out=mag)
        mag *= self.strength
        mag /= r
        w = np.empty(4 * d.size)
        np.multiply(d, mag, out=w[:2 * d.size].view(np.complex128))
        np.negative(w[:2 * d.size], out=w[2 * d.size:])
        flat = F.reshape(-1)
        flat += np.bincount(scatter, w, flat.size)
        return r
    Repulsion.push = glibc_push
    try:
        a = BeadState(sc, opts, seed[1])
        b = CompiledRuns([BeadState(sc, opts, seed[1])])
        worst = 0.0
        for _ in range(steps // opts.check_every):
            for _ in range(opts.check_every):
                a.step()
            b.block(opts.check_every)
            worst = max(worst, float(np.max(np.abs(a.X - b.X[0]))))
    finally:
        Repulsion.push = push
    return {"seed": seed[0], "steps": steps, "max_node_difference": worst * sc.x0, "rebuilds": b.rebuilds}


def _tent(N, param="h", value=1.2):
    import eqopt
    from eqopt.continuation.sweeps import scene_at
    return scene_at(eqopt.builtin_scene("tent").replace(segments=N), param, value)


def _warm_states(sc, opts, K):
    """K BeadStates of ``sc``: the contact seeds (cycled) relaxed WARM_STEPS steps (a contact-rich state), and a
    fresh copy of each (same nodes, velocities, accelerations) for the other side."""
    from eqopt.discovery.starts import contact_seeds
    from eqopt.dynamics import BeadState
    seeds = contact_seeds(sc)
    out = []
    for k in range(K):
        st = BeadState(sc, opts, seeds[(3 + k) % len(seeds)][1])   # the downward V first: the double strand
        for _ in range(WARM_STEPS):
            st.step()
        out.append(st)

    def copy(st):
        c = BeadState(sc, opts, st.nodes())
        c.V, c.dt, c.t, c.steps = st.V.copy(), st.dt, st.t, st.steps
        c.A = c._accel(c.X)
        return c
    return [copy(s) for s in out], [copy(s) for s in out]


def timing(sc, opts, K):
    """CPU us per lockstep iteration: BeadState.step (K = 1) or BeadBatch.step against the kernel over K runs."""
    from eqopt.dynamics.batch import BeadBatch
    sa, sb = _warm_states(sc, opts, K)
    numpy_side = sa[0] if K == 1 else BeadBatch(sa)
    comp = CompiledRuns(sb)
    comp.block(opts.check_every)   # compiled already: the first call's cost is part 2's JIT figure
    every = opts.check_every
    ta, tb = [], []
    for _ in range(BLOCKS):
        t0 = time.process_time()
        for _ in range(BLOCK):
            numpy_side.step()
        ta.append((time.process_time() - t0) / BLOCK)
        t0 = time.process_time()
        for _ in range(BLOCK // every):
            comp.block(every)
        tb.append((time.process_time() - t0) / BLOCK)
    ma, mb = 1e6 * float(np.median(ta)), 1e6 * float(np.median(tb))
    pairs = int(np.sum(comp.NP))
    calls = []
    for _ in range(5):   # a call that takes no step: the dispatch and wrapper cost paid once per block
        t0 = time.perf_counter()
        for _ in range(200):
            comp.block(0)
        calls.append((time.perf_counter() - t0) / 200)
    return {"N": sc.segments, "K": K, "numpy_us": ma, "compiled_us": mb, "ratio": ma / mb,
            "numpy_us_per_run_step": ma / K, "compiled_us_per_run_step": mb / K, "pairs_listed": pairs,
            "kernel_rebuilds": comp.rebuilds,
            "rebuild_us_per_iteration": 1e6 * comp.rebuild_s / (BLOCKS * BLOCK + every),
            "call_us": 1e6 * float(np.median(calls)), "steps": BLOCKS * BLOCK}


def jit_probe():
    """Child process: the time of numba's import, the kernel module's, its first call (compile, or a cache load)
    and its second call."""
    t_numba = NUMBA_IMPORT_S
    t0 = time.perf_counter()
    import _bead_kernel  # noqa: F401
    t_import = time.perf_counter() - t0
    from eqopt.discovery.starts import RELAX_OPTIONS, contact_seeds
    from eqopt.dynamics import BeadState
    sc = _tent(30)
    st = BeadState(sc, RELAX_OPTIONS, contact_seeds(sc)[0][1])
    comp = CompiledRuns([st])
    t0 = time.perf_counter()
    comp.block(20)
    t1 = time.perf_counter()
    comp.block(20)
    t2 = time.perf_counter()
    print(json.dumps({"import_numba_s": t_numba, "import_s": t_import, "first_call_s": t1 - t0, "second_call_s": t2 - t1}))


def jit_times():
    cache = tempfile.mkdtemp(prefix="numba_cache_")
    env = dict(os.environ, NUMBA_CACHE_DIR=cache, PYTHONPATH=os.pathsep.join(
        [str(HERE), str(HERE.parent), os.environ.get("PYTHONPATH", "")]))
    out = {}
    for label in ("fresh cache (compile)", "second process (cache=True load)"):
        res = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--jit-probe"], env=env,
                             capture_output=True, text=True, check=True)
        out[label] = json.loads(res.stdout.strip().splitlines()[-1])
        print(f"JIT, {label}: {out[label]}", flush=True)
    return out


def discover_counts():
    """A cold discover (tent g - h, h/g = 1.2, N = 100) with its bead steps counted by batch size."""
    import eqopt
    from _timing import repeated_solve_cpu
    from eqopt.discovery.replay import MEMO
    from eqopt.dynamics.batch import BeadBatch
    from eqopt.dynamics.model import BeadState
    sizes, calls, bead_cpu = Counter(), Counter(), Counter()
    batch_step, state_step = BeadBatch.step, BeadState.step

    def counted_batch(self):
        k = len(self.states)
        sizes[k] += 1
        t0 = time.process_time()
        batch_step(self)
        bead_cpu[k] += time.process_time() - t0

    def counted_state(self):
        calls["state"] += 1
        return state_step(self)
    sc = _tent(100)
    solves = repeated_solve_cpu(sc)
    MEMO.clear()
    BeadBatch.step, BeadState.step = counted_batch, counted_state
    try:
        t0 = time.process_time()
        res = eqopt.discover(sc)
        cpu = time.process_time() - t0
    finally:
        BeadBatch.step, BeadState.step = batch_step, state_step
    iterations = {int(k): int(v) for k, v in sorted(sizes.items())}
    run_steps = sum(k * v for k, v in iterations.items()) + calls["state"] - iterations.get(1, 0)
    in_situ = {int(k): 1e6 * bead_cpu[k] / sizes[k] for k in sorted(sizes)}
    return {"iterations_by_batch_size": iterations, "in_discover_us_per_iteration": in_situ,
            "bead_cpu_s": float(sum(bead_cpu.values())), "run_steps": int(run_steps),
            "direct_BeadState_steps": int(calls["state"] - iterations.get(1, 0)), "discover_cpu_s": cpu,
            "states": len(res.states), "solve_cpu_s": float(np.median(solves))}


def cost_table(counts, rows):
    """The cold discover's bead steps: their CPU time measured inside the search, per batch size (``numpy_s``),
    and the same iterations at the kernel's measured cost of that batch size (``compiled_s``); the rest of the
    search is its CPU time less the measured bead time."""
    by_k = {r["K"]: r for r in rows if r["N"] == 100}
    table, tn, tc = [], 0.0, 0.0
    for k, it in counts["iterations_by_batch_size"].items():
        r = by_k[min(k, max(by_k))]
        us = counts["in_discover_us_per_iteration"][k]
        a, b = it * us * 1e-6, it * r["compiled_us"] * 1e-6
        tn, tc = tn + a, tc + b
        table.append({"K": k, "iterations": it, "run_steps": k * it, "numpy_us_in_discover": us,
                      "numpy_us_bench": r["numpy_us"], "compiled_us_bench": r["compiled_us"], "numpy_s": a,
                      "compiled_s": b})
    other = counts["discover_cpu_s"] - tn
    return {"rows": table, "numpy_bead_s": tn, "compiled_bead_s": tc, "rest_of_discover_s": other,
            "discover_numpy_s": counts["discover_cpu_s"], "discover_compiled_estimate_s": other + tc,
            "ratio_to_solve_numpy": counts["discover_cpu_s"] / counts["solve_cpu_s"],
            "ratio_to_solve_compiled": (other + tc) / counts["solve_cpu_s"]}


def plot(out):
    from eqopt.plot import _finish, new_figure
    fig = new_figure(10, 3.4)
    ax = fig.add_subplot(1, 3, 1)
    for i, (key, runs) in enumerate(out["agreement"].items()):
        for j, r in enumerate(runs):
            d = np.maximum(np.array(r["max_node_difference"]), 1e-18)
            ax.semilogy(r["steps"], d, color=f"C{i}", lw=0.7, label=key if j == 0 else None)
    ax.set_xlabel("bead steps")
    ax.set_ylabel("max node difference (x0; 0 drawn at 1e-18)")
    ax.set_title("kernel vs BeadState, every contact seed", fontsize=8)
    ax.legend(fontsize=6)
    ax = fig.add_subplot(1, 3, 2)
    rows = out["timing"]
    x = np.arange(len(rows))
    ax.bar(x - 0.2, [r["numpy_us_per_run_step"] for r in rows], 0.4, color="0.6", label="numpy")
    ax.bar(x + 0.2, [r["compiled_us_per_run_step"] for r in rows], 0.4, color="C0", label="numba kernel")
    ax.set_xticks(x, [f"N{r['N']}\nK{r['K']}" for r in rows], fontsize=5)
    ax.set_ylabel("CPU us per run-step")
    ax.legend(fontsize=6)
    ax.set_title("cost of a step (K runs in lockstep)", fontsize=8)
    ax = fig.add_subplot(1, 3, 3)
    c = out["discover_cost"]
    parts = [("numpy", c["rest_of_discover_s"], c["numpy_bead_s"]),
             ("kernel (est.)", c["rest_of_discover_s"], c["compiled_bead_s"])]
    for i, (lab, rest, bead) in enumerate(parts):
        ax.bar(i, rest, color="0.75", label="rest" if i == 0 else None)
        ax.bar(i, bead, bottom=rest, color="C3", label="bead steps" if i == 0 else None)
    ax.axhline(50 * out["discover_counts"]["solve_cpu_s"], color="k", ls=":", lw=0.8, label="50x a solve")
    ax.set_xticks([0, 1], [p[0] for p in parts], fontsize=7)
    ax.set_ylabel("CPU s, cold discover N = 100")
    ax.legend(fontsize=6)
    ax.set_title("bead part of a cold discover", fontsize=8)
    fig.tight_layout()
    _finish(fig, OUT / "proto_compiled_bead_step.png")


def main():
    if _numba() is None:
        print("proto_compiled_bead_step: numba is not installed (pip install numba); the study is skipped.")
        return
    sys.path.insert(0, str(HERE))
    if "--jit-probe" in sys.argv:
        return jit_probe()
    if "--plot-only" in sys.argv:   # redraw the figure from the last run's JSON
        return plot(json.loads((OUT / "proto_compiled_bead_step.json").read_text()))
    from eqopt.discovery.starts import RELAX_OPTIONS, RELAX_TIME, contact_seeds
    from eqopt.discovery.search import RELAX_STEPS
    import numba
    out = {"numba": numba.__version__, "numpy": np.__version__, "load_average_start": os.getloadavg(),
           "jit": jit_times(), "agreement": {}, "timing": []}
    cases = [(f"g - h 1.2, N = {N}", _tent(N)) for N in SIZES] + [("g - w 0.5, N = 100", _tent(100, "w", 0.5))]
    for key, sc in cases:
        runs = out["agreement"][key] = []
        for seed in contact_seeds(sc):
            r = agreement(sc, seed, RELAX_OPTIONS, RELAX_TIME, RELAX_STEPS)
            runs.append(r)
            print(f"{key}, {seed[0][:30]}: identical for {r['identical_steps']} steps, first difference "
                  f"{r['first_difference']:.2g}, at 5000 steps {r['difference_at_5000']:.2g}; numpy {r['numpy']}, "
                  f"kernel {r['compiled']}; settled states differ by {r['final_difference']:.2g}", flush=True)
    out["pow_check"] = {}
    for key, sc in cases:
        runs = out["pow_check"][key] = [pow_check(sc, seed, RELAX_OPTIONS) for seed in contact_seeds(sc)]
        print(f"{key}, numpy with glibc's pow: largest difference over 5000 steps, every seed: "
              f"{max(r['max_node_difference'] for r in runs):.3g}", flush=True)
    for N in SIZES:
        sc = _tent(N)
        for K in (BATCHES if N == 100 else (1, 5)):
            r = timing(sc, RELAX_OPTIONS, K)
            out["timing"].append(r)
            print(f"N = {N}, K = {K}: numpy {r['numpy_us']:.1f} us, kernel {r['compiled_us']:.2f} us an iteration "
                  f"({r['ratio']:.1f}x); per run-step {r['numpy_us_per_run_step']:.1f} / "
                  f"{r['compiled_us_per_run_step']:.2f} us; rebuilds {r['kernel_rebuilds']} "
                  f"({r['rebuild_us_per_iteration']:.2f} us an iteration), a call {r['call_us']:.1f} us", flush=True)
    out["discover_counts"] = discover_counts()
    out["discover_cost"] = cost_table(out["discover_counts"], out["timing"])
    print(json.dumps({"discover_counts": out["discover_counts"], "discover_cost": out["discover_cost"]}, indent=1))
    out["load_average_end"] = os.getloadavg()
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "proto_compiled_bead_step.json").write_text(json.dumps(out, indent=1))
    plot(out)


if __name__ == "__main__":
    main()
