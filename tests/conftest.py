"""Shared pytest configuration: BLAS threads, and how parallel runs are split.

Parallel runs (``python -m pytest -q -n 2``, pytest-xdist from the ``test`` extra): every test file goes
to one worker as a whole (xdist's ``loadfile`` scheduling) unless ``--dist`` is given.  xdist's default
for ``-n`` (``load``) hands single tests to whichever worker is free, so a module-scoped fixture (a traced
branch, a settled bead simulation, a serial grid) is computed once per worker that runs any of its tests.
The files go in the serial run's (alphabetical) order, each worker taking them from its own place in the
list - with two workers, the first from the front and the second from the back - so each worker runs a
contiguous stretch of the serial order: neighbouring files share the in-process caches (compiled NLP
structures, theory families, remembered continuations, imported back-ends) as they do serially.  xdist's
own ``loadfile`` order (largest file first, the workers alternating) interleaves unrelated files on each
worker: measured on the default run with -n 2 on the shared 2-core machine, the test bodies took 105 s of
CPU that way against 77 s serially; 91 s with this order (docs/benchmarks.md, "The test suite's CPU").
"""

from __future__ import annotations

import os

import pytest

# One BLAS thread per test process, set before numpy is first imported (conftest.py is read before any test
# module; xdist workers inherit it and read it too).  The tests' matrices are small: OpenBLAS's extra
# threads only spin, and with two workers on two cores they compete with the other worker.  Measured on the
# whole default run with -n 2 on the shared 2-core machine: 109 s of CPU with the default threads, 82 s
# with one.  An explicit setting in the environment wins.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS"):
    os.environ.setdefault(_var, "1")


def _dist_given(config) -> bool:
    return any(a == "-d" or a.startswith("--dist") for a in config.invocation_params.args)


def _ordered_file_scheduling(config, log):
    """xdist's ``loadfile`` scheduling with each worker taking the files in the serial run's order from its own
    place in the list (two workers: the first from the front, the second from the back), until they meet."""
    from xdist.scheduler import LoadFileScheduling

    class OrderedFileScheduling(LoadFileScheduling):
        def schedule(self):
            # the first call builds the queue: keep the collection's file order (the option exists from
            # xdist 3.6; without it xdist's own order stays, only slower)
            if self.collection is None and hasattr(self.config.option, "loadscopereorder"):
                reorder, self.config.option.loadscopereorder = self.config.option.loadscopereorder, False
                try:
                    super().schedule()
                finally:
                    self.config.option.loadscopereorder = reorder
            else:
                super().schedule()

        def _assign_work_unit(self, node):
            if not hasattr(self, "workqueue"):   # another xdist's internals: its own assignment
                return super()._assign_work_unit(node)
            names = sorted((n.gateway.id for n in self.nodes), key=lambda g: (len(g), g))   # gw0, gw1, ..., gw10
            rank, n = names.index(node.gateway.id), len(names)
            at = round(rank * (len(self.workqueue) - 1) / (n - 1)) if n > 1 else 0
            if at:   # move the unit at this worker's place to the front, where the base class takes it
                scope = list(self.workqueue)[at]
                self.workqueue.move_to_end(scope, last=False)
            super()._assign_work_unit(node)

    return OrderedFileScheduling(config, log)


@pytest.hookimpl(optionalhook=True)  # an xdist hook: ignored when pytest-xdist is not installed
def pytest_xdist_make_scheduler(config, log):
    if config.getvalue("dist") == "load" and not _dist_given(config):
        return _ordered_file_scheduling(config, log)
    return None


# ---- rewritten test modules kept in pytest's cache folder when Python writes no bytecode ------------------
# pytest rewrites the asserts of every test module it imports and keeps the result as a .pyc beside the
# module - unless PYTHONDONTWRITEBYTECODE is set (or -B): then every process (each xdist worker) rewrites all
# test modules again, ~5 s of CPU per process for this suite's ~2800 asserts (measured: --collect-only 7.5-9.4 s
# of CPU without cached pycs, 3.0-3.7 s with them).  Then the rewritten code goes to pytest's own cache folder
# (.pytest_cache/d/rewritten, nothing beside the sources) and is read from there next time.  The files are
# pytest's own hash-checked pycs (PEP 552: the source's hash is checked at every read, and the name carries
# Python's and pytest's versions), written atomically by pytest's writer, so a changed test module is rewritten
# again and two workers may write the same file.  Nothing happens when Python writes bytecode (pytest caches
# beside the sources itself), without the cache (-p no:cacheprovider), or when pytest's internals are not the
# ones this was written against (pytest 8-9: _read_pyc, _rewrite_test, _write_pyc).
def _cache_rewritten_modules(config) -> None:
    import sys
    import types
    if not sys.dont_write_bytecode or getattr(config, "cache", None) is None:
        return
    try:
        from _pytest.assertion import rewrite as rw
        read, rewrite, write, tail = rw._read_pyc, rw._rewrite_test, rw._write_pyc, rw.PYC_TAIL
    except (ImportError, AttributeError):
        return
    if getattr(read, "_eqopt_cache", False):   # already wrapped in this process
        return
    import hashlib
    from pathlib import Path
    folder = Path(config.cache.mkdir("rewritten"))
    quiet = types.SimpleNamespace(trace=lambda message: None)

    def cached(source) -> Path:   # one file per source path (the same name in two folders: two files)
        key = hashlib.sha1(str(Path(source).resolve()).encode()).hexdigest()[:12]
        return folder / f"{Path(source).stem}-{key}{tail}"

    # each wrapper calls pytest's own function with the arguments it was given and only adds the cache, whose
    # failure (another pytest's signatures, an unwritable folder) leaves pytest's behaviour as it was
    def read_pyc(source, pyc, *args, **kwargs):
        co = read(source, pyc, *args, **kwargs)
        if co is not None:
            return co
        try:
            return read(source, cached(source), *args, **kwargs)
        except Exception:   # noqa: BLE001 - the cache is an optimisation only
            return None

    def rewrite_test(*args, **kwargs):
        out = rewrite(*args, **kwargs)
        try:
            source_hash, co = out
            write(quiet, co, source_hash, cached(args[0] if args else kwargs["fn"]))
        except Exception:   # noqa: BLE001 - the cache is an optimisation only
            pass
        return out

    read_pyc._eqopt_cache = True
    rw._read_pyc, rw._rewrite_test = read_pyc, rewrite_test


def pytest_configure(config):
    _cache_rewritten_modules(config)


# ---- the robustness check (tests/robustness.sh): starts perturbed by EQOPT_TEST_PERTURB -------------------
# With EQOPT_TEST_PERTURB=1e-10 every start eqopt builds or is given - the cold initial arcs of the solvers,
# the warm starts of solve() and the first state of a trace - has its interior nodes moved by that much
# (times the span, seeded normal numbers).  A test that passes only on one round-off path fails there.
_PERTURB = float(os.environ.get("EQOPT_TEST_PERTURB", "0") or 0)
#: the draws are reseeded at every test from this seed and the test's id (crc32), so a test gets the same
#: perturbation whichever worker runs it and whatever ran before (with one generator per worker the draw
#: depended on xdist's scheduling: a fragile solve passed one run and failed the next); another seed
#: (EQOPT_TEST_PERTURB_SEED=...) draws other perturbations, to look for fragile solves
_SEED = int(os.environ.get("EQOPT_TEST_PERTURB_SEED", "20261224"))
_RNG: list = []


def _jitter(nodes, rng):
    import numpy as np
    r = np.array(nodes, dtype=float, copy=True)
    if r.ndim == 2 and r.shape[0] > 2 and r.shape[1] == 2:
        scale = max(float(np.max(np.abs(r))), 1e-300)
        r[1:-1] += _PERTURB * scale * rng.standard_normal(r[1:-1].shape)
    return r


@pytest.fixture(autouse=True, scope="session")
def _perturbed_starts():
    if not _PERTURB:
        yield
        return
    import sys
    from dataclasses import replace

    import numpy as np

    import eqopt.continuation.arclength as arclength
    import importlib
    solve_mod = importlib.import_module("eqopt.pipeline.core")   # where the warm starts are built
    import eqopt.solvers.base as base
    import eqopt.solvers.equations, eqopt.solvers.nlp, eqopt.solvers.no_equilibrium, eqopt.solvers.starts  # noqa: F401,E401
    from eqopt.result import Equilibrium
    rng = np.random.default_rng(_SEED)
    _RNG.append(rng)
    guess, warm_data, initial = base.initial_guess, solve_mod._warm_data, arclength._Tracer.initial

    def initial_guess(*a, **k):
        return _jitter(guess(*a, **k), rng)

    def _warm(warm_start, problem, method):
        data = warm_data(warm_start, problem, method)
        return None if data is None or data.nodes is None else data.replace(nodes=_jitter(data.nodes, rng))

    def first_state(self, start, init):
        if isinstance(init, Equilibrium):
            init = replace(init, nodes=_jitter(init.nodes, rng))
        elif init is not None:
            init = _jitter(init, rng)
        return initial(self, start, init)
    patched = []
    for name, mod in list(sys.modules.items()):
        if name.startswith("eqopt") and getattr(mod, "initial_guess", None) is guess:
            patched.append((mod, "initial_guess", guess))
            mod.initial_guess = initial_guess
    solve_mod._warm_data = _warm
    arclength._Tracer.initial = first_state
    import eqopt.solvers.multilevel as multilevel   # the continuum drape's start (eqopt.solvers.drape)
    drape_start = multilevel.drape_start

    def _drape(problem):
        start = drape_start(problem)
        return None if start is None else (_jitter(start[0], rng), *start[1:])
    patched.append((multilevel, "drape_start", drape_start))
    multilevel.drape_start = _drape
    yield
    for mod, attr, orig in patched:
        setattr(mod, attr, orig)
    solve_mod._warm_data, arclength._Tracer.initial = warm_data, initial


@pytest.fixture(autouse=True)
def _perturbation_per_test(request):
    """Reseed the robustness check's generator for this test (see _SEED); nothing without EQOPT_TEST_PERTURB."""
    if _PERTURB and _RNG:
        import zlib

        import numpy as np
        seed = zlib.crc32(request.node.nodeid.encode()) ^ _SEED
        _RNG[0].bit_generator.state = np.random.default_rng(seed).bit_generator.state
    yield
