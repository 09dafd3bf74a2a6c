"""2-D grids over (L/x0, load ratio): regime maps against the theory's ranges.

``grid(scene, "h", ratios, lengths)`` runs one continuation line per L/x0
(:func:`eqopt.sweep` along the ratio) and collects the regimes (smooth /
kinked / self-contact / ground-contact / degenerate / no equilibrium) into
matrices.  Lines are independent and run in parallel: local processes by
default (``workers``, default ``min(2, cpu count)``), or on a Dask distributed
cluster when ``scheduler`` is given (an address such as
``"tcp://host:8786"`` or a ``distributed.Client``; needs the optional extra
``eqopt[dask]``, imported only then).

Workers receive the scene as TOML text (no pickled objects) and return plain
rows and arrays; with ``out=DIR`` each line is also a resumable sweep folder
``DIR/line_KKK`` and the combined table is ``DIR/grid.csv``.
"""

from __future__ import annotations

import functools
import json
import os
import threading
import time
import tomllib
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import io as eio
from ..scene import Scene
from ..progress import progress_bar
from ..store import Manifest, ResultFolder
from .sweeps import PARAMETERS, scene_at, schedule, sweep

__all__ = ["grid", "GridResult", "theory_ranges", "load_grid"]

#: IPOPT (MUMPS) and CasADi function objects are not thread-safe, and the solver back-ends are cached per
#: process: lines that share a process (Dask workers that are threads, e.g. LocalCluster(processes=False))
#: take turns.  Separate processes (the default pool, Dask process workers) run truly in parallel.
_SOLVE_LOCK = threading.Lock()

#: seconds to wait for a Dask scheduler to answer before giving up with a clear error
DASK_CONNECT_TIMEOUT = 10.0

REGIMES = ("smooth", "kinked", "self_contact", "ground_contact", "degenerate", "no_equilibrium", "unknown")


@functools.lru_cache(maxsize=256)
def nonsmooth_interval(parameter: str, length_ratio: float, exact: bool) -> tuple[float, float] | None:
    """(lower, upper) of :func:`eqopt.theory.ranges.nonsmooth_range` for gravity against ``parameter``.

    ``exact=False``: Corollaries 1-3; ``exact=True``: the exact range (for h a
    continuation that takes seconds, hence cached).  None for "L" or a span
    with L/x0 <= 1.
    """
    from ..theory.ranges import PAIR_KINDS, nonsmooth_range
    if parameter not in PAIR_KINDS or not length_ratio > 1.0:  # the paper's pairs: ranges known
        return None
    rng = nonsmooth_range(parameter, float(length_ratio), exact=exact)
    return None if rng is None else (float(rng.lower), float(rng.upper))


def theory_ranges(parameter: str, length_ratio: float, exact: bool = True) -> dict:
    """``{"corollary": (lo, hi), "exact": (lo, hi)}``: load ratios without smooth solutions at one L/x0
    (``exact=False`` skips the exact range, None then)."""
    return {"corollary": nonsmooth_interval(parameter, length_ratio, False),
            "exact": nonsmooth_interval(parameter, length_ratio, True) if exact else None}


@dataclass(frozen=True, eq=False)
class GridResult:
    """Rows of every line of a grid; ``lines[k]`` belongs to ``lengths[k]`` (L/x0)."""

    scene: Scene
    parameter: str
    values: tuple[float, ...]
    lengths: tuple[float, ...]
    directions: str
    lines: tuple[tuple[eio.PointRecord, ...], ...]
    ranges: tuple[dict, ...]
    elapsed: float = 0.0
    backend: str = "processes"
    out: str | None = None

    def matrix(self, column: str, direction: str = "up") -> np.ndarray:
        """(len(lengths), len(values)) array of a column for one direction (NaN / "" where missing)."""
        pos = {v: j for j, v in enumerate(self.values)}
        sample = next((getattr(r, column) for line in self.lines for r in line), 0.0)
        numeric = isinstance(sample, (int, float)) and not isinstance(sample, bool)
        mat = np.full((len(self.lengths), len(self.values)), np.nan if numeric else "", dtype=float if numeric
                      else object)
        for k, line in enumerate(self.lines):
            turn = _turn_index(line)  # the shared turning point belongs to both directions
            for r in line:
                if r.direction == direction or r.index == turn:
                    mat[k, pos[r.value]] = getattr(r, column)
        return mat

    def regime_matrix(self, direction: str = "up") -> np.ndarray:
        return self.matrix("regime", direction)

    def summary_dict(self) -> dict:
        counts: dict[str, int] = {}
        statuses: dict[str, int] = {}
        jumps = 0
        for line in self.lines:
            for r in line:
                counts[r.regime] = counts.get(r.regime, 0) + 1
                statuses[r.status] = statuses.get(r.status, 0) + 1
                jumps += int(r.branch_jump)
        return {"parameter": self.parameter, "lengths": list(self.lengths), "values": len(self.values),
                "directions": self.directions, "points": sum(len(l) for l in self.lines), "statuses": statuses,
                "regimes": counts, "branch_jumps": jumps, "elapsed": self.elapsed, "backend": self.backend,
                "out": self.out}

    def summary(self) -> str:
        s = self.summary_dict()
        return "\n".join([
            f"grid {self.parameter} x L/x0: {len(self.lengths)} lines x {s['values']} values ({self.directions}), "
            f"{s['points']} points on {s['backend']}, {s['elapsed']:.2f} s",
            "statuses  : " + ", ".join(f"{k} {v}" for k, v in s["statuses"].items()),
            "regimes   : " + ", ".join(f"{k} {v}" for k, v in s["regimes"].items()),
            f"jumps     : {s['branch_jumps']}"] + ([f"output    : {self.out}"] if self.out else []))


def _turn_index(line) -> int | None:
    """Index of the shared turning point of an up-down line (it belongs to both branches)."""
    for a, b in zip(line, line[1:]):
        if a.direction != b.direction:
            return a.index
    return None


def _run_line(scene_toml: str, parameter: str, values: list, length_ratio: float, directions: str,
              method: str, out: str | None, resume: bool, options: dict, exact: bool = True
              ) -> tuple[float, list[dict], dict]:
    """One grid line (top-level so that process pools and Dask can ship it)."""
    scene = Scene.from_dict(tomllib.loads(scene_toml))
    scene = scene_at(scene, "L", length_ratio) if parameter != "L" else scene
    with _SOLVE_LOCK:
        res = sweep(scene, parameter, values, directions=directions, method=method, out=out, resume=resume,
                    progress=False, **options)
    return length_ratio, [p.record.as_dict() for p in res.points], theory_ranges(parameter, length_ratio, exact)


def grid(scene: Scene, parameter: str, values, lengths, *, directions: str = "up", method: str = "auto",
         workers: int | None = None, scheduler=None, out=None, resume: bool = False, progress: bool = True,
         exact_ranges: bool = True, connect_timeout: float = DASK_CONNECT_TIMEOUT, **sweep_options) -> GridResult:
    """Regimes over (L/x0 in ``lengths``) x (``parameter`` in ``values``), one continuation line per L/x0.

    ``workers``: local processes (default ``min(2, os.cpu_count())``; 1 runs
    the lines in this process).  ``scheduler``: a Dask scheduler address or
    ``distributed.Client``; then the lines run on that cluster instead.
    ``exact_ranges``: also compute the theory's exact range per L/x0 (for h a
    continuation of some seconds per line, run inside the line's worker); the
    Corollary ranges are always attached.
    ``connect_timeout``: seconds to wait for the Dask scheduler (then a ValueError).
    ``sweep_options`` go to :func:`eqopt.sweep` (``max_refine``, ``warm``, ``overwrite`` (replace the lines
    a grid already stored in ``out``), ...).  ``resume`` continues the lines stored in ``out`` and starts
    the lines not begun yet.
    """
    if not isinstance(scene, Scene):
        raise ValueError(f"scene must be an eqopt.Scene, got {type(scene).__name__}")
    if parameter == "L":
        raise ValueError(f"grid: parameter must be a load ratio ({', '.join(k for k in PARAMETERS if k != 'L')}); "
                         "the other axis is L/x0")
    if parameter not in PARAMETERS:
        raise ValueError(f"parameter must be one of {', '.join(k for k in PARAMETERS if k != 'L')}, got {parameter!r}")
    vals = [float(v) for v in values]
    schedule(vals, directions)
    lens = [float(v) for v in lengths]
    if not lens:
        raise ValueError("lengths must hold at least one L/x0")
    for v in lens:
        if not v * scene.x0 > scene.chord:
            raise ValueError(f"lengths: L/x0 = {v:g} is not longer than the chord ({scene.chord / scene.x0:g} x0)")
    if workers is None:
        workers = min(2, os.cpu_count() or 1)
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers must be a positive integer, got {workers!r}")
    text = scene.to_toml()
    folder = None
    if out is not None:   # one grid writer per folder (the lines lock their own)
        folder = ResultFolder(out, Manifest("grid", text, parameter, {"values": vals, "lengths": lens,
                                                                      "directions": directions, "method": method}),
                              resume=resume, overwrite=bool(sweep_options.get("overwrite")), holds=_holds_lines)
    try:
        res = _grid_run(scene, parameter, vals, lens, directions, method, workers, scheduler,
                        None if folder is None else folder.directory, resume, progress, exact_ranges, sweep_options,
                        text, connect_timeout)
        if folder is not None:
            folder.complete()
        return res
    finally:
        if folder is not None:
            folder.close()


def _holds_lines(directory: Path) -> str | bool:
    """The started line of a grid folder, named (a resume continues it, a new grid refuses it), or False."""
    lines = sorted(p.name for p in directory.glob("line_[0-9][0-9][0-9]") if (p / eio.MANIFEST).is_file())
    return f"a sweep in {lines[0]} (a line of a grid)" if lines else False


def _grid_run(scene, parameter, vals, lens, directions, method, workers, scheduler, outdir, resume, progress,
              exact_ranges, sweep_options, text, connect_timeout) -> GridResult:
    jobs = [(text, parameter, vals, L, directions, method,
             None if outdir is None else str(outdir / f"line_{k:03d}"),
             # a resumed grid continues the lines it had started and starts the others
             resume and (outdir / f"line_{k:03d}" / eio.MANIFEST).is_file(), sweep_options, exact_ranges)
            for k, L in enumerate(lens)]

    t0 = time.perf_counter()
    rows: dict[float, list[dict]] = {}
    ranges: dict[float, dict] = {}
    bar = progress_bar(len(jobs), 0, progress, f"grid {parameter} x L/x0")
    try:
        if scheduler is not None:
            backend = "dask"
            rows, ranges = _run_dask(scheduler, jobs, bar, connect_timeout)
        elif workers == 1 or len(jobs) == 1:
            backend = "serial"
            for job in jobs:
                L, r, rg = _run_line(*job)
                rows[L], ranges[L] = r, rg
                bar.update(1)
        else:
            backend = f"processes({workers})"
            with ProcessPoolExecutor(max_workers=min(workers, len(jobs))) as pool:
                futures = [pool.submit(_run_line, *job) for job in jobs]
                for fut in as_completed(futures):
                    L, r, rg = fut.result()
                    rows[L], ranges[L] = r, rg
                    bar.update(1)
    finally:
        bar.close()
    lines = tuple(tuple(eio.PointRecord(**d) for d in rows[L]) for L in lens)
    ranges = tuple(ranges[L] for L in lens)
    res = GridResult(scene=scene, parameter=parameter, values=tuple(vals), lengths=tuple(lens),
                     directions=directions, lines=lines, ranges=ranges, elapsed=time.perf_counter() - t0,
                     backend=backend, out=None if outdir is None else str(outdir))
    if outdir is not None:
        write_grid_table(res, outdir / "grid.csv")
        eio.atomic_write_text(outdir / "ranges.json", json.dumps({"lengths": lens, "ranges": list(ranges)}, indent=2))
    return res


def _run_dask(scheduler, jobs, bar, timeout: float = DASK_CONNECT_TIMEOUT) -> dict:
    try:
        from distributed import Client, as_completed as dask_completed
    except ImportError:
        raise ValueError("scheduler= needs Dask distributed: pip install 'eqopt[dask]'") from None
    own = not isinstance(scheduler, Client)
    try:
        client = Client(scheduler, timeout=timeout) if own else scheduler
    except (OSError, TimeoutError) as exc:
        raise ValueError(f"scheduler: cannot reach the Dask scheduler {scheduler!r} within "
                         f"{timeout:g} s ({exc}); check the address, or leave it out to run on "
                         "local processes") from None
    try:
        futures = [client.submit(_run_line, *job, pure=False) for job in jobs]
        rows, ranges = {}, {}
        for fut in dask_completed(futures):
            L, r, rg = fut.result()
            rows[L], ranges[L] = r, rg
            bar.update(1)
        return rows, ranges
    finally:
        if own:
            client.close()


def write_grid_table(res: GridResult, path) -> None:
    """One CSV for the whole grid: ``length_ratio`` followed by the sweep columns (each row as the line's
    sweep table writes it)."""
    rows = [repr(float(L)).encode() + b"," + eio.CODEC.encode([r]) for L, line in zip(res.lengths, res.lines)
            for r in line]
    eio.atomic_write_bytes(path, ("length_ratio," + ",".join(eio.COLUMNS) + "\n").encode() + b"".join(rows))


def load_grid(directory) -> GridResult:
    """Read a grid folder back (its manifest and line folders; no solving)."""
    directory = Path(directory)
    stored = eio.load_manifest(directory, "grid")   # (a 0.2.0 folder's converted in memory)
    man = dict(stored.options, scene=stored.scene, parameter=stored.parameter)
    for key, kind in (("values", list), ("lengths", list), ("directions", str)):
        eio.manifest_field(directory, man, key, kind)
    try:
        scene = Scene.from_dict(tomllib.loads(man["scene"]), source=str(directory / eio.MANIFEST))
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{directory / eio.MANIFEST}: field 'scene' is not valid TOML: {exc}") from None
    lens = [float(v) for v in man["lengths"]]
    lines = tuple(tuple(eio.read_points(directory / f"line_{k:03d}")) for k in range(len(lens)))
    rpath = directory / "ranges.json"
    ranges = tuple(json.loads(rpath.read_text())["ranges"]) if rpath.exists() else \
        tuple({"corollary": None, "exact": None} for _ in lens)
    ranges = tuple({k: (tuple(v) if v is not None else None) for k, v in r.items()} for r in ranges)
    return GridResult(scene=scene, parameter=man["parameter"], values=tuple(man["values"]), lengths=tuple(lens),
                      directions=man["directions"], lines=lines, ranges=ranges, out=str(directory))
