"""Safe files (issue 12): atomic writes with ordinary modes, the folder lock, verified shape files, resume
after a deleted shape, manifest errors naming the file, and scene-file robustness.  In-process unit tests;
the same behaviours through the real CLI are in tests/test_cli_robust.py."""

from __future__ import annotations

import json
import os
import socket

import numpy as np
import pytest

from eqopt import Gravity, Pressure, Scene, SceneError, builtin_scene, files
from eqopt import io as eio

MANIFEST = {"kind": "sweep", "scene": "length = 1.5\n", "parameter": "h", "values": [0.0, 0.1, 0.2],
            "directions": "up", "method": "auto", "segments": 10}


def _record(i, **kw):
    base = dict(index=i, parameter="h", value=0.1 * i, direction="up", status="solved", regime="smooth",
                sag=0.5 + i, rise=0.0, min_tension=0.1, max_tension=0.7, kinks=0, contacts=0,
                obstacle_contacts=0, energy=-1.0 * i, solve_time=1e-3, iterations=5, substeps=1,
                branch_jump=False, events="", shape_change=0.0, method="nlp")
    base.update(kw)
    return eio.PointRecord(**base)


def _write(folder, n=3, **kw):
    with eio.SweepWriter(folder, MANIFEST, **kw) as w:
        for i in range(n):
            w.write(_record(i), np.full((11, 2), float(i)), np.ones(10))


@pytest.fixture
def umask022():
    old = os.umask(0o022)
    yield
    os.umask(old)


def test_atomic_write_gives_ordinary_mode_and_leaves_no_temp(tmp_path, umask022):
    p = tmp_path / "a.txt"
    files.atomic_write_text(p, "one")
    files.atomic_write_text(p, "two")
    assert p.read_text() == "two" and p.stat().st_mode & 0o777 == 0o644
    assert [f.name for f in tmp_path.iterdir()] == ["a.txt"]


def test_outputs_are_written_atomically(tmp_path, monkeypatch):
    """Scene.to_toml, figures, ranges.json and solve --out all go through os.replace of a temp file."""
    replaced = []
    real = os.replace
    monkeypatch.setattr(files.os, "replace", lambda a, b: (replaced.append(os.path.basename(b)), real(a, b)))
    scene = Scene(1.5, (1, 0), Gravity(1) - Pressure(0.5), segments=12)
    scene.to_toml(tmp_path / "s.toml")
    from eqopt import plot, solve
    eq = solve(scene)
    plot.solution(eq, tmp_path / "shape.png")
    from eqopt.cli import main
    assert main(["solve", str(tmp_path / "s.toml"), "--no-stability", "--out", str(tmp_path / "r.json")]) == 0
    from eqopt.continuation.grids import grid
    grid(scene, "h", [0.0, 0.2], [1.5], workers=1, out=tmp_path / "g", progress=False, exact_ranges=False)
    for name in ("s.toml", "shape.png", "r.json", "ranges.json", "grid.csv"):
        assert name in replaced, (name, replaced)


def test_lock_refuses_a_second_writer_and_takes_over_a_stale_one(tmp_path):
    with eio.FolderLock(tmp_path) as lock:
        assert json.loads(lock.path.read_text())["pid"] == os.getpid()
        with pytest.raises(eio.LockError, match="another eqopt process") as exc:
            _write(tmp_path)
        assert str(lock.path) in str(exc.value)
        with pytest.raises(eio.LockError):
            eio.FolderLock(tmp_path).acquire()
    assert not (tmp_path / eio.LOCK).exists()
    # a lock whose pid no longer runs on this host is stale
    import subprocess
    import sys
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    (tmp_path / eio.LOCK).write_text(json.dumps({"pid": p.pid, "host": socket.gethostname()}))
    _write(tmp_path)
    assert len(eio.read_points(tmp_path)) == 3 and not (tmp_path / eio.LOCK).exists()
    # an unreadable (half-written) lock counts as held
    (tmp_path / eio.LOCK).write_text("")
    with pytest.raises(eio.LockError, match="owner unknown"):
        _write(tmp_path, resume=True)


def test_writer_releases_the_lock_when_refusing(tmp_path):
    _write(tmp_path)
    with pytest.raises(ValueError, match="already holds a sweep"):
        _write(tmp_path)
    assert not (tmp_path / eio.LOCK).exists()
    _write(tmp_path, overwrite=True)  # replaced, not appended
    assert [r.index for r in eio.read_points(tmp_path)] == [0, 1, 2]
    with pytest.raises(ValueError, match="exclude"):
        _write(tmp_path, overwrite=True, resume=True)


def test_output_folder_that_is_a_file(tmp_path):
    f = tmp_path / "f"
    f.write_text("x")
    with pytest.raises(ValueError, match="not a folder"):
        _write(f)


def test_resume_drops_rows_whose_shape_was_deleted(tmp_path):
    _write(tmp_path)
    eio.shape_path(tmp_path, 2).unlink()
    with pytest.warns(UserWarning, match="dropping 1 row"):
        w = eio.SweepWriter(tmp_path, MANIFEST, resume=True)
    assert [r.index for r in w.finished()] == [0, 1]
    w.write(_record(2), np.zeros((11, 2)), np.ones(10))
    w.close()
    assert [r.index for r in eio.read_points(tmp_path)] == [0, 1, 2]
    assert (tmp_path / eio.TABLE).read_text().count("\n") == 4  # header + 3 rows, no duplicate


def test_truncated_or_tampered_shape_and_edited_row_are_named(tmp_path):
    _write(tmp_path)
    p = eio.shape_path(tmp_path, 1)
    data = p.read_bytes()
    p.write_bytes(data[:100])
    with pytest.raises(ValueError, match="damaged shape file") as exc:
        eio.read_points(tmp_path)
    assert str(p) in str(exc.value)
    # a changed number inside the NPZ: rewrite it with one node moved but the old digest
    p.write_bytes(data)
    with np.load(p) as z:
        arrays = {k: z[k] for k in z.files}
    arrays["nodes"][3, 1] += 1e-9
    np.savez(p, **arrays)
    with pytest.raises(ValueError, match="SHA-256"):
        eio.read_shape(tmp_path, 1)
    p.write_bytes(data)
    # a changed number in the table
    table = tmp_path / eio.TABLE
    text = table.read_text()
    table.write_text(text.replace(repr(-2.0), repr(-2.5)))
    with pytest.raises(ValueError, match=r"points.csv:4: point 2 differs .* \['energy'\]"):
        eio.read_points(tmp_path)
    table.write_text(text.replace(",nlp\n", ",nlp,extra\n", 1))
    with pytest.raises(ValueError, match="points.csv:2"):
        eio.read_points(tmp_path)
    table.write_text(text.replace(repr(-2.0), "minus two"))
    with pytest.raises(ValueError, match=r"points.csv:4: column energy"):
        eio.read_points(tmp_path)


def test_manifest_errors_name_the_file(tmp_path):
    from eqopt.continuation.sweeps import load_sweep
    _write(tmp_path)
    man = tmp_path / eio.MANIFEST
    for text, what in (("{broken", "JSON"), ("[1, 2]", "JSON object"),
                       (json.dumps({"kind": "sweep", "parameter": "h"}), "'scene'"),
                       (json.dumps({"kind": "sweep", "scene": "length = [", "parameter": "h", "values": [],
                                    "directions": "up"}), "not valid TOML")):
        man.write_text(text)
        with pytest.raises(ValueError, match=what) as exc:
            load_sweep(tmp_path)
        assert str(man) in str(exc.value)


def test_format_value_is_public_and_round_trips():
    assert eio.format_value(True) == "1" and eio.format_value(0.1) == "0.1" and eio.format_value(3) == "3"
    assert eio.format_value(float("nan")) == "nan"


# ---- scene files --------------------------------------------------------------------------------
def test_builtin_scene_refuses_paths():
    assert builtin_scene("tent").name == "tent"
    for name in ("../examples/tent", "examples/tent", "/etc/passwd", "tent.toml", 5):
        with pytest.raises(SceneError, match="no such built-in scene"):
            builtin_scene(name)


def test_scene_name_is_escaped_in_toml(tmp_path):
    name = 'line one\nline "two"\t\\ \x01 \u00e9'
    s = Scene(1.5, (1, 0), Gravity(1), name=name)
    s.to_toml(tmp_path / "n.toml")
    assert Scene.from_toml(tmp_path / "n.toml").name == name


def test_coordinates_beyond_the_limits_are_refused():
    """x0 = 1e200 used to reach the k-d tree and fail there; x0 = 1e-200 came back INACCURATE."""
    from eqopt.scene import MAX_COORDINATE, MIN_LENGTH
    for length, span, field in ((1.5e200, (1e200, 0.0), "length"), (1.5, (1.0, 1e200), "span"),
                                (1.5e-200, (1e-200, 0.0), "span")):
        with pytest.raises(SceneError, match=field):
            Scene(length, span, Gravity(1))
    Scene(1.5 * 1e99, (1e99, 0.0), Gravity(1))  # inside the limits
    assert MAX_COORDINATE == 1e100 and MIN_LENGTH == 1e-100


def test_scene_file_kinds(tmp_path):
    fifo = tmp_path / "f.toml"
    os.mkfifo(fifo)
    with pytest.raises(SceneError, match="not a regular file"):
        Scene.from_toml(fifo)
    with pytest.raises(SceneError, match="folder"):
        Scene.from_toml(tmp_path)
    deep = tmp_path / "d.toml"
    deep.write_text("x = " + "[" * 100_000 + "]" * 100_000)
    with pytest.raises(SceneError, match="nested too deeply"):
        Scene.from_toml(deep)
    o = tmp_path / "o.toml"
    o.write_text('length = 1.5\nspan = [1.0, 0.0]\nobstacle = 5\n[load]\ngravity = 1.0\n')
    with pytest.raises(SceneError, match="obstacle"):
        Scene.from_toml(o)
    big = tmp_path / "big.toml"
    with open(big, "wb") as fh:
        fh.truncate(17 * 2**20)
    with pytest.raises(SceneError, match="larger than"):
        Scene.from_toml(big)


def test_background_writer_keeps_order_and_reraises_the_first_error():
    done = []
    w = files.BackgroundWriter("test-writer")
    for i in range(5):
        w.submit(done.append, i)
    w.flush()
    assert done == [0, 1, 2, 3, 4]

    def fail():
        raise OSError("disk full")

    w.submit(fail)
    w.submit(done.append, 99)  # depends on the failed job: must not run
    with pytest.raises(OSError, match="disk full"):
        w.flush()
    assert 99 not in done
    with pytest.raises(OSError, match="disk full"):
        w.submit(done.append, 100)
    with pytest.raises(OSError, match="disk full"):
        w.close()


def test_sweep_writer_reports_a_failed_background_write_and_releases_the_lock(tmp_path):
    w = eio.SweepWriter(tmp_path, MANIFEST)
    (tmp_path / eio.SHAPES).rmdir()  # the shape file cannot be created
    w.write(_record(0), np.zeros((11, 2)), np.ones(10))
    with pytest.raises(OSError):
        w.close()
    assert not (tmp_path / files.LOCK).exists()
    assert eio.read_points(tmp_path) == []  # no row without its shape file
