"""The result-folder store (eqopt.store, docs/folders.md): one manifest schema, append-only rows with a
recoverable tail, one lock, one resume protocol for sweeps, traces and grids; folders written by eqopt
0.2.0 still open.

The 0.2.0 folders are tests/data/folders-0.2.0, written by tests/data/folders-0.2.0/make.py with the
0.2.0 code (commit ec09b88, before the store): a 3-point L sweep and a 2-point h grid of the catenary at
N = 10, a finished trace and one interrupted at its fifth save.  Where a resumed run is compared with an
uninterrupted one, both run the same code from the same stored state, so they agree to round-off
(1e-10 on the parameter, as in tests/test_fuzz_inputs.py); reading back is compared exactly (floats are
written with repr and round-trip bit for bit).
"""

from __future__ import annotations

import csv
import json
import os
import shutil
import socket
import subprocess
import sys
import tomllib
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

import eqopt
from eqopt import io as eio
from eqopt import store
from eqopt.continuation import sweep, trace
from eqopt.continuation import trace_files as tf
from eqopt.continuation.grids import grid, load_grid
from eqopt.continuation.sweeps import load_sweep

LEGACY = Path(__file__).parent / "data" / "folders-0.2.0"
SCENE = eqopt.builtin_scene("catenary").replace(segments=10)
SWEEP = dict(directions="up", method="nlp", progress=False)
TRACE = (SCENE, "h", 0.0, 0.5)
TRACE_KW = dict(max_points=8, ds=0.05)


class Interrupt(Exception):
    pass


def legacy(tmp_path, name) -> Path:
    """A copy of a 0.2.0 folder (a resume rewrites its manifest)."""
    return Path(shutil.copytree(LEGACY / name, tmp_path / name))


def csv_rows(path) -> list[dict]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


# ---- rows: append-only, a cut-off tail loses only the partial row ---------------------------------
@dataclass(frozen=True)
class Row:
    index: int
    value: float
    ok: bool
    note: str


def test_row_table_round_trip_and_cut_tail(tmp_path):
    table, path = store.RowTable(Row), tmp_path / "rows.csv"
    rows = [Row(i, 0.1 * i + 1e-17, i % 2 == 0, "a+b" if i else "") for i in range(4)] + [Row(4, float("nan"), 1, "x")]
    store.append_bytes(path, table.encode(rows[:3], header=True))
    whole = table.encode(rows[3:4])
    store.append_bytes(path, whole[:len(whole) // 2])      # a kill in the middle of the append
    back = [r for _, r in table.rows(path)]
    assert back == rows[:3]                                # floats bit for bit; the partial row is not a row
    table.cut_tail(path)
    store.append_bytes(path, whole + table.encode(rows[4:]))
    back = [r for _, r in table.rows(path)]
    assert back[:4] == rows[:4] and np.isnan(back[4].value) and back[4].ok is True
    assert path.read_text().count("\n") == 1 + 5           # header + 5 rows, nothing twice
    path.write_text(path.read_text().replace("0.30000000000000004", "three"))
    with pytest.raises(ValueError, match=r"rows.csv:5: column value: expected a number"):
        table.rows(path)
    assert len(table.rows(path, strict=False)) == 3        # the lenient reader stops before the edited row


def test_sweep_interrupted_mid_row_resumes_without_losing_a_finished_point(tmp_path, monkeypatch):
    """The second point's row is cut in half on its way to the table (the shape file is already there,
    the table is the commit mark): the resume keeps point 0, recomputes point 1 (once) and goes on; the
    result equals an uninterrupted sweep (same arithmetic: to 1e-12 x0) and the table has each row once."""
    values = [1.2, 1.3, 1.4]
    whole = sweep(SCENE, "L", values, **SWEEP)
    real, calls = eio.append_bytes, []

    def cut(path, data, sync=True):
        calls.append(path.name)
        if len(calls) == 2:
            real(path, data[:len(data) // 2], sync)
            raise Interrupt
        real(path, data, sync)
    monkeypatch.setattr(eio, "append_bytes", cut)
    out = tmp_path / "s"
    with pytest.raises(Interrupt):
        sweep(SCENE, "L", values, out=out, **SWEEP)
    monkeypatch.setattr(eio, "append_bytes", real)
    assert not (out / store.LOCK).exists()                 # released on the interrupt
    assert [r.index for r in eio.read_points(out)] == [0]  # the finished point; the half row is none
    assert store.stored_manifest(out).completed is False
    first = (out / "shapes" / "00000.npz").read_bytes()
    again = sweep(SCENE, "L", values, out=out, resume=True, **SWEEP)
    assert (out / "shapes" / "00000.npz").read_bytes() == first   # finished work untouched
    assert [int(r["index"]) for r in csv_rows(out / "points.csv")] == [0, 1, 2]
    assert np.allclose(again.column("sag"), whole.column("sag"), atol=1e-12, rtol=0)
    man = json.loads((out / "manifest.json").read_text())
    assert man["completed"] is True and man["format_version"] == store.FORMAT_VERSION == 4


def test_every_kind_writes_the_one_manifest_schema(tmp_path):
    sweep(SCENE, "L", [1.2, 1.3], out=tmp_path / "s", **SWEEP)
    trace(*TRACE, out=tmp_path / "t", **TRACE_KW)
    grid(SCENE, "h", [0.0, 0.2], [1.5], method="nlp", workers=1, out=tmp_path / "g", progress=False,
         exact_ranges=False)
    keys = ["kind", "format_version", "scene", "parameter", "options", "created", "updated", "eqopt_version",
            "completed"]
    for name, kind, option in (("s", "sweep", "values"), ("t", "trace", "stop"), ("g", "grid", "lengths"),
                               ("g/line_000", "sweep", "max_refine")):
        man = json.loads((tmp_path / name / "manifest.json").read_text())
        assert list(man) == keys and man["kind"] == kind and man["completed"] is True, (name, man)
        assert eqopt.Scene.from_dict(tomllib.loads(man["scene"])).segments == 10
        assert option in man["options"] and man["eqopt_version"]
        assert not (tmp_path / name / store.LOCK).exists()


# ---- the lock -------------------------------------------------------------------------------------------
def test_lock_refuses_a_second_writer_of_every_kind(tmp_path):
    for name in ("s", "t", "g"):
        (tmp_path / name).mkdir()
    with store.FolderLock(tmp_path / "s"), store.FolderLock(tmp_path / "t"), store.FolderLock(tmp_path / "g"):
        with pytest.raises(store.LockError, match="another eqopt process"):
            sweep(SCENE, "L", [1.2], out=tmp_path / "s", **SWEEP)
        with pytest.raises(store.LockError, match="another eqopt process"):
            trace(*TRACE, out=tmp_path / "t", **TRACE_KW)
        with pytest.raises(store.LockError, match="another eqopt process"):
            grid(SCENE, "h", [0.0], [1.5], workers=1, out=tmp_path / "g", progress=False, exact_ranges=False)
    assert sorted(p.name for p in (tmp_path / "t").iterdir()) == []     # refused before writing anything


def test_an_interrupted_trace_releases_its_lock_and_a_stale_lock_is_cleared_with_a_message(tmp_path, monkeypatch):
    calls, real = {"n": 0}, tf.TraceWriter.write

    def flaky(self, *a, **k):
        calls["n"] += 1
        if calls["n"] == 3:
            raise Interrupt
        return real(self, *a, **k)
    monkeypatch.setattr(tf.TraceWriter, "write", flaky)
    out = tmp_path / "t"
    with pytest.raises(Interrupt):
        trace(*TRACE, out=out, **TRACE_KW)
    monkeypatch.setattr(tf.TraceWriter, "write", real)
    assert not (out / store.LOCK).exists()
    # a lock left by a process that no longer runs (a SIGKILL): removed, saying whose it was
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    (out / store.LOCK).write_text(json.dumps({"pid": p.pid, "host": socket.gethostname(), "created": "then"}))
    with pytest.warns(UserWarning, match=rf"removed the stale lock .* of pid {p.pid} .*no longer runs"):
        res = trace(*TRACE, out=out, resume=True, **TRACE_KW)
    assert res.status == trace(*TRACE, **TRACE_KW).status and not (out / store.LOCK).exists()


# ---- the resume protocol: same kind, scene, parameter and options ---------------------------------------
def test_resume_names_what_differs(tmp_path):
    trace(*TRACE, out=tmp_path / "t", **TRACE_KW)
    with pytest.raises(ValueError, match=r"cannot resume, the stored trace differs in \['stop'\]"):
        trace(SCENE, "h", 0.0, 0.6, out=tmp_path / "t", resume=True, **TRACE_KW)
    with pytest.raises(ValueError, match=r"differs in \['scene'\]"):
        trace(SCENE.replace(segments=12), "h", 0.0, 0.5, out=tmp_path / "t", resume=True, **TRACE_KW)
    grid(SCENE, "h", [0.0, 0.2], [1.5], method="nlp", workers=1, out=tmp_path / "g", progress=False,
         exact_ranges=False)
    with pytest.raises(ValueError, match=r"differs in \['lengths'\]"):
        grid(SCENE, "h", [0.0, 0.2], [1.6], method="nlp", workers=1, out=tmp_path / "g", resume=True,
             progress=False, exact_ranges=False)
    with pytest.raises(ValueError, match="already holds a sweep in line_000"):
        grid(SCENE, "h", [0.0, 0.2], [1.5], method="nlp", workers=1, out=tmp_path / "g", progress=False,
             exact_ranges=False)
    shutil.copy(tmp_path / "t" / "manifest.json", tmp_path / "g" / "line_000" / "manifest.json")
    with pytest.raises(ValueError, match="holds a trace, not a sweep"):
        sweep(SCENE, "h", [0.0, 0.2], out=tmp_path / "g" / "line_000", resume=True, **SWEEP)


def test_a_damaged_or_newer_manifest_is_named(tmp_path):
    out = tmp_path / "s"
    sweep(SCENE, "L", [1.2], out=out, **SWEEP)
    path = out / "manifest.json"
    good = json.loads(path.read_text())
    for change, words in (({"format_version": 5}, "newer eqopt .* upgrade eqopt"),
                          ({"options": [1]}, "field 'options' is missing or malformed"),
                          ({"kind": "movie"}, "field 'kind' must be one of")):
        path.write_text(json.dumps(dict(good, **change)))
        with pytest.raises(ValueError, match=words) as exc:
            sweep(SCENE, "L", [1.2], out=out, resume=True, **SWEEP)
        assert str(path) in str(exc.value)
        with pytest.raises(ValueError, match=words):
            load_sweep(out)
    t = tmp_path / "t"
    trace(*TRACE, out=t, **TRACE_KW)
    (t / "manifest.json").write_text("{half")
    with pytest.warns(RuntimeWarning, match="manifest.json: not a valid manifest.*started again"):
        trace(*TRACE, out=t, resume=True, **TRACE_KW)        # the API restarts on it, as the CLI does


# ---- folders written by eqopt 0.2.0 ------------------------------------------------------------------
def test_legacy_sweep_and_grid_read_as_written(tmp_path):
    res = load_sweep(legacy(tmp_path, "sweep"))
    stored = csv_rows(LEGACY / "sweep" / "points.csv")
    assert [repr(p.value) for p in res.points] == [r["value"] for r in stored] == ["1.2", "1.3", "1.4"]
    assert [repr(p.record.sag) for p in res.points] == [r["sag"] for r in stored]
    assert res.parameter == "L" and res.points[2].nodes.shape == (11, 2)
    g = load_grid(legacy(tmp_path, "grid"))
    rows = csv_rows(LEGACY / "grid" / "grid.csv")
    assert g.lengths == (1.5,) and [repr(r.sag) for r in g.lines[0]] == [r["sag"] for r in rows]
    assert json.loads((tmp_path / "grid" / "manifest.json").read_text())["format_version"] == 3   # reading never writes


def test_legacy_sweep_resumes_after_a_kill_and_is_converted(tmp_path):
    """A 0.2.0 sweep killed while writing its last point (half its row on disk, no shape file yet):
    the resume converts the manifest (with a warning), keeps points 0 and 1 as stored and recomputes 2."""
    out = legacy(tmp_path, "sweep")
    text = (out / "points.csv").read_text()
    lines = text.splitlines(keepends=True)
    (out / "points.csv").write_text("".join(lines[:3]) + lines[3][:20])
    (out / "shapes" / "00002.npz").unlink()
    kept = [(out / "shapes" / f"0000{k}.npz").read_bytes() for k in (0, 1)]
    with pytest.warns(UserWarning, match="a sweep folder of format 3 .* rewritten in format 4"):
        res = sweep(SCENE, "L", [1.2, 1.3, 1.4], out=out, resume=True, **SWEEP)
    assert (out / "points.csv").read_text().splitlines()[:3] == text.splitlines()[:3]
    assert [(out / "shapes" / f"0000{k}.npz").read_bytes() for k in (0, 1)] == kept
    ref = float(csv_rows(LEGACY / "sweep" / "points.csv")[2]["sag"])
    assert res.points[2].ok and res.points[2].record.sag == pytest.approx(ref, abs=1e-9)   # solver tolerance
    man = store.stored_manifest(out)
    assert man.format_version == 4 and man.completed and man.options["values"] == [1.2, 1.3, 1.4]
    with warnings.catch_warnings():
        warnings.simplefilter("error")    # converted once: the next resume is quiet and solves nothing
        again = sweep(SCENE, "L", [1.2, 1.3, 1.4], out=out, resume=True, **SWEEP)
    assert [p.record for p in again.points] == [p.record for p in res.points]


@pytest.mark.parametrize("name", ["trace", "trace-running"])
def test_legacy_traces_resume(tmp_path, name):
    """0.2.0 traces kept their scene and range in special.json (no manifest) and spelled booleans
    True/False: a finished one is returned as stored, an interrupted one continues to the end of the
    uninterrupted trace; both get a format-4 manifest."""
    whole = trace(*TRACE, **TRACE_KW)
    out = legacy(tmp_path, name)
    stored = csv_rows(out / "points.csv")
    with pytest.warns(UserWarning, match="a trace folder of format 3"):
        res = trace(*TRACE, out=out, resume=True, **TRACE_KW)
    assert [repr(float(v)) for v in res.column("value")[:len(stored)]] == [r["value"] for r in stored]
    assert list(res.column("check_ok")[:len(stored)]) == [r["check_ok"] == "True" for r in stored]
    assert res.status == whole.status and len(res) == len(whole)
    assert res.column("value")[-1] == pytest.approx(whole.column("value")[-1], abs=1e-10)
    man = store.stored_manifest(out)
    assert (man.kind, man.format_version, man.completed, man.options) == ("trace", 4, True, {"start": 0.0, "stop": 0.5})
    assert sorted(p.name for p in out.iterdir()) == sorted(tf.FILES)
    with pytest.raises(ValueError, match=r"differs in \['stop'\]"):      # the converted folder is checked as any
        trace(SCENE, "h", 0.0, 0.6, out=out, resume=True, **TRACE_KW)


def test_legacy_grid_resumes(tmp_path):
    out = legacy(tmp_path, "grid")
    with pytest.warns(UserWarning, match="a grid folder of format 3"):
        res = grid(SCENE, "h", [0.0, 0.2], [1.5], method="nlp", workers=1, out=out, resume=True, progress=False,
                   exact_ranges=False)
    assert [repr(r.sag) for r in res.lines[0]] == [r["sag"] for r in csv_rows(LEGACY / "grid" / "grid.csv")]
    assert store.stored_manifest(out).format_version == 4 and store.stored_manifest(out / "line_000").completed


def test_fixture_folders_are_what_0_2_0_wrote():
    """The fixtures must stay 0.2.0's: flat manifests of format 3, traces without a manifest."""
    for name in ("sweep", "grid", "grid/line_000"):
        man = json.loads((LEGACY / name / "manifest.json").read_text())
        assert man["format_version"] == 3 and "options" not in man
    for name in ("trace", "trace-running"):
        assert not (LEGACY / name / "manifest.json").exists() and (LEGACY / name / "special.json").exists()
    assert (LEGACY / "trace-running" / "shapes.bin").exists() and not (LEGACY / "trace" / "shapes.bin").exists()
    assert not list(LEGACY.rglob(store.LOCK)) and os.access(LEGACY, os.R_OK)
