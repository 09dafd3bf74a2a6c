"""Bad inputs and damaged files from the fuzz pass of issue 19 (sections 4 and 6), through the API and the CLI.

Each test here failed before its fix (a few parametrized cases are controls that already held, e.g. the
exit codes of "stop" or "step too small"): a traceback, a hang, a silent acceptance, or a message that
named a temporary file or an API field instead of the user's file or option.  The contract is the CLI's (eqopt/cli/common.py): bad input exits
with code 2 and one line naming the option, field or file and the value, before anything is solved; a
normal outcome exits 0; nothing hangs; no traceback reaches the user.  ``cli`` runs ``eqopt.cli.main`` in
this process (see tests/test_cli_robust.py); a real ``python -m eqopt`` runs where the process itself is
the subject (a closed pipe, the wall clock).
"""

from __future__ import annotations

import csv
import math
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import pytest

import eqopt
from eqopt import Disk, Gravity, Scene, SolveOptions
from eqopt.scene import CHORD_SLACK_MIN, SceneError
from test_cli_robust import ROOT, bad, cli, no_hang  # noqa: F401 (cli is a fixture)

#: a trace of a few points in a fraction of a second: the catenary raised by h at N = 20
TRACE = ["trace", "catenary", "--param", "h", "--from", "0", "--to", "0.5", "--segments", "20",
         "--max-points", "6", "--no-plots"]
UNWRITABLE = Path("/proc/eqopt-no-such-dir")   # not writable even by root (mkstemp fails there)


@pytest.fixture
def no_solve(monkeypatch):
    """Fail the test if anything is solved (checks must come first)."""
    def refuse(*a, **k):
        raise AssertionError("a solver ran before the input was checked")
    monkeypatch.setattr(sys.modules["eqopt.solve"], "solve", refuse)   # the module (eqopt.solve is the function)
    import eqopt.continuation.arclength as arc
    monkeypatch.setattr(arc, "trace", refuse)
    import eqopt.continuation.sweeps as sw
    monkeypatch.setattr(sw, "sweep", refuse)
    import eqopt.dynamics as dyn
    monkeypatch.setattr(dyn, "simulate", refuse)
    monkeypatch.setattr(dyn, "load_cycle", refuse)


# ---------------------------------------------------------------------------------------------------------
# section 4: trace and the CLI
# ---------------------------------------------------------------------------------------------------------
def _fake_trace(monkeypatch, status, special=()):
    from eqopt.continuation import arclength
    from eqopt.continuation.branches import TraceResult
    seen = {}

    def fake(scene, parameter, start, stop, **kw):
        seen.update(kw)
        return TraceResult(scene, parameter, start, stop, (), tuple(special), status, f"ended: {status}")
    monkeypatch.setattr(arclength, "trace", fake)
    return seen


def _special(kind, value, detail, scene):
    from eqopt.continuation.branches import SpecialPoint
    nodes = np.linspace([0.0, 0.0], [scene.x0, 0.0], scene.segments + 1)
    return SpecialPoint(kind, value, 0.0, 1e-10, nodes, None, detail)


@pytest.mark.parametrize("status, code", [("closed loop", 0), ("stop", 0), ("folds", 0), ("left range", 0),
                                          ("active-set end", 0), ("step too small", 1), ("event failed", 1)])
def test_trace_exit_code_says_whether_the_continuation_worked(monkeypatch, cli, status, code):
    """A branch that closes on itself is an answer (exit 0, was 1); only a failed continuation exits 1."""
    _fake_trace(monkeypatch, status)
    proc = cli(*TRACE)
    assert proc.returncode == code, (status, proc.stdout, proc.stderr)
    assert status in proc.stdout


def test_trace_prints_each_special_point_once(monkeypatch, cli):
    """A branch running round a loop meets its events again: each is printed once, with the count."""
    scene = eqopt.builtin_scene("catenary").replace(segments=20)
    ev = [_special("event", 1.29939767, "self-contact (0, 13) closes", scene),
          _special("fold", 1.27524881, "parameter turns back", scene),
          _special("event", 1.26367154, "self-contact (0, 13) released", scene)]
    _fake_trace(monkeypatch, "closed loop", ev * 3)
    proc = cli(*TRACE)
    assert proc.returncode == 0
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith(("event", "fold"))]
    assert len(lines) == 3, proc.stdout
    assert all("2 more time(s)" in ln for ln in lines)
    # distinct points (other parameter or detail) stay distinct
    _fake_trace(monkeypatch, "stop", [ev[0], _special("event", 1.2, ev[0].detail, scene)])
    assert len([ln for ln in cli(*TRACE).stdout.splitlines() if ln.startswith("event")]) == 2


def test_trace_shows_a_progress_bar_on_a_terminal(monkeypatch, cli):
    seen = _fake_trace(monkeypatch, "stop")
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)
    assert cli(*TRACE).returncode == 0 and seen["progress"] is True
    assert cli(*TRACE, "--json").returncode == 0 and seen["progress"] is False   # no bar with --json


def test_simulate_shows_a_progress_bar_on_a_terminal(monkeypatch, cli):
    import eqopt.progress

    bars = []

    class Bar:
        def __init__(self, total, *a):
            self.total, self.n, self.closed = total, 0, False
            bars.append(self)

        def update(self, n=1):
            self.n += n

        def close(self):
            self.closed = True
    monkeypatch.setattr(eqopt.progress, "progress_bar", lambda total, initial=0, enabled=True, *a:
                        Bar(total) if enabled else eqopt.progress.NoBar())
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)
    proc = cli("simulate", "catenary", "--segments", "8", "--max-time", "20")
    assert proc.returncode == 0, proc.stderr
    assert len(bars) == 1 and bars[0].total == 20 and bars[0].closed
    assert 1 <= bars[0].n <= 20   # simulated time units shown (the beads settle before the cap)


def test_broken_pipe_ends_quietly(tmp_path):
    """``eqopt ... | head``: the reader goes away; no traceback, no error line, exit 141 (128 + SIGPIPE)."""
    env = dict(__import__("os").environ, PYTHONPATH=str(ROOT))
    for args in (["solve", "catenary", "--segments", "10", "--json"], ["--help"]):
        proc = subprocess.Popen([sys.executable, "-m", "eqopt", *args], env=env, stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True)
        proc.stdout.close()   # the reader is gone before the command writes
        err = proc.stderr.read()
        code = proc.wait(timeout=120)
        assert err == "", err
        # argparse itself swallows a failed write of --help (and exits 0); a sub-command's output exits 141
        assert code == (141 if args[0] == "solve" else code) and code in (0, 141), code


def test_grid_overwrite_works_as_its_help_says(tmp_path, cli):
    args = ["grid", "catenary", "--param", "h", "--to", "0.4", "--steps", "3", "--lengths", "1.5",
            "--segments", "10", "--workers", "1", "--no-exact", "--no-plots", "--out", tmp_path / "g"]
    assert "--overwrite" in cli("grid", "--help").stdout
    assert cli(*args).returncode == 0
    bad(cli(*args), "already holds a sweep")
    proc = cli(*args, "--overwrite")
    assert proc.returncode == 0, proc.stderr
    bad(cli(*args, "--overwrite", "--resume"), "--overwrite")


@pytest.mark.parametrize("name", ["catenary", "tent", "bridge", "mooring"])
def test_theory_accepts_the_builtin_names_solve_accepts(tmp_path, monkeypatch, cli, name):
    monkeypatch.chdir(tmp_path)   # no file of that name here
    proc = cli("theory", name, "--json")
    assert proc.returncode == 0, proc.stderr
    import json
    assert json.loads(proc.stdout)["scene"] == eqopt.builtin_scene(name).name


@pytest.fixture(scope="module")
def slept_trace():
    """One interpreter for the two wall-time tests below (each used to start its own): it sleeps 1 s before
    importing eqopt, starts eqopt.cli.common's clock with ``process=True`` and prints it, puts the clock back
    where its import left it (so the command below must start it itself), then runs ``python -m eqopt
    trace ...`` (runpy, as ``-m`` does)."""
    code = ("import runpy, sys, time; time.sleep(1.0)\n"
            "from eqopt.cli import common\n"
            "t0 = common._T0; common.start_clock(process=True); print('clock:', common.wall_time()); common._T0 = t0\n"
            "sys.argv = ['eqopt'] + sys.argv[1:]; runpy.run_module('eqopt', run_name='__main__')")
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-c", code, *TRACE], env=dict(__import__("os").environ,
                          PYTHONPATH=str(ROOT)), capture_output=True, text=True, timeout=180)
    return proc, time.perf_counter() - t0


def test_wall_time_counts_from_the_process_start(slept_trace):
    """The clock starts with the process (interpreter and imports count), not when the sub-command runs."""
    out, _ = slept_trace
    assert 1.0 <= float(out.stdout.split("clock:")[1].split()[0]) < 30.0, out


def test_printed_wall_time_is_the_whole_commands(slept_trace):
    """The printed wall time was the sub-command's only, ~0.5-1 s below the measured one (interpreter, numpy
    and eqopt imports).  Here the process sleeps 1 s before it imports eqopt: that second is counted."""
    proc, measured = slept_trace
    assert proc.returncode == 0, proc.stderr
    printed = float(proc.stdout.split("wall time :")[1].split()[0])
    assert 1.0 <= printed <= measured + 0.05, (printed, measured)


# ---------------------------------------------------------------------------------------------------------
# section 6: tracebacks and hangs
# ---------------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("depth", ["31", "50", "1000"])
def test_max_refine_is_bounded(cli, no_solve, depth):
    """1000 overflowed Python's stack, 50 ran for over 10 minutes: refused up front, naming the limit."""
    with no_hang(30):
        bad(cli("sweep", "--max-refine", depth, "--steps", "3"), "--max-refine", "at most 30", depth)
        bad(cli("grid", "--max-refine", depth, "--steps", "3", "--lengths", "1.5"), "--max-refine", "at most 30")


def test_max_refine_is_bounded_in_the_api():
    scene = Scene(1.5, (1, 0), Gravity(1), segments=10)
    with no_hang(30), pytest.raises(ValueError, match="max_refine must be at most 30"):
        eqopt.sweep(scene, "h", [0.0, 0.1, 0.2], max_refine=1000, progress=False)
    assert eqopt.tolerances.SWEEP_MAX_REFINE_LIMIT == 30
    # the limit: a sub-step that deep is at the solver tolerance (2^-30 = 9.3e-10 <= SOLVER_TOL)
    assert 2.0 ** -eqopt.tolerances.SWEEP_MAX_REFINE_LIMIT <= eqopt.tolerances.SOLVER_TOL


def _finished_trace(cli, out):
    proc = cli(*TRACE, "--out", out)
    assert proc.returncode == 0, proc.stderr
    with open(out / "points.csv", newline="") as f:
        return list(csv.DictReader(f))


def test_resume_a_trace_whose_table_ends_in_a_partial_row(tmp_path, cli):
    """Was a TypeError in trace_files.  A finished trace cannot recompute its lost last row (its state is
    the end): the API and the CLI start the trace again with a warning that names the damage, and the table
    is whole again."""
    from eqopt.continuation import trace
    out = tmp_path / "t"
    rows = _finished_trace(cli, out)
    raw = (out / "points.csv").read_bytes()
    (out / "points.csv").write_bytes(raw[:-30])     # the last row cut short
    scene = eqopt.builtin_scene("catenary").replace(segments=20)
    with pytest.warns(RuntimeWarning, match="points.csv of the finished trace is damaged.*started again"):
        res = trace(scene, "h", 0.0, 0.5, max_points=6, out=out, resume=True)
    assert res.status == "max points" and len(res.points) == 6      # the same trace as the CLI's, recomputed
    (out / "points.csv").write_bytes(raw[:-30])
    proc = cli(*TRACE, "--out", out, "--resume")
    assert proc.returncode == 0, proc.stderr
    assert "started again" in proc.stderr and "Traceback" not in proc.stderr
    with open(out / "points.csv", newline="") as f:
        again = list(csv.DictReader(f))
    assert [r["value"] for r in again] == [r["value"] for r in rows]
    with warnings.catch_warnings():
        warnings.simplefilter("error")   # the folder is consistent again: resuming it once more is quiet
        proc = cli(*TRACE, "--out", out, "--resume")
        assert proc.returncode == 0 and proc.stderr.count("warning") == 0


def test_resume_a_trace_whose_state_is_truncated(tmp_path, cli):
    """Was a BadZipFile: the API and the CLI start the trace again with a warning naming the damaged file."""
    from eqopt.continuation import trace
    out = tmp_path / "t"
    rows = _finished_trace(cli, out)
    raw = (out / "state.npz").read_bytes()
    (out / "state.npz").write_bytes(raw[:len(raw) // 3])
    scene = eqopt.builtin_scene("catenary").replace(segments=20)
    with pytest.warns(RuntimeWarning, match="state.npz is damaged"):
        trace(scene, "h", 0.0, 0.5, max_points=6, out=out, resume=True)
    (out / "state.npz").write_bytes(raw[:len(raw) // 3])
    proc = cli(*TRACE, "--out", out, "--resume")
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr and "state.npz is damaged" in proc.stderr and "started again" in proc.stderr
    with open(out / "points.csv", newline="") as f:
        again = list(csv.DictReader(f))
    assert [r["value"] for r in again] == [r["value"] for r in rows]     # the same trace, recomputed
    (out / "special.json").write_text("{not json")
    proc = cli(*TRACE, "--out", out, "--resume")
    assert proc.returncode == 0 and "special.json is damaged" in proc.stderr


def test_resume_an_interrupted_trace_with_a_damaged_committed_row(tmp_path, monkeypatch):
    """A running trace (interrupted) whose table lost its last committed row: it continues from its
    committed state, the row dropped with a warning, and ends where the uninterrupted trace ends."""
    from eqopt.continuation import trace
    from eqopt.continuation import trace_files as tf
    scene = eqopt.builtin_scene("catenary").replace(segments=20)
    args, kw = (scene, "h", 0.0, 0.5), dict(max_points=8, ds=0.05)
    whole = trace(*args, **kw)

    class Interrupt(Exception):
        pass
    calls, real = {"n": 0}, tf.TraceWriter.write

    def flaky(self, *a, **k):
        calls["n"] += 1
        if calls["n"] == 5:
            raise Interrupt
        return real(self, *a, **k)
    monkeypatch.setattr(tf.TraceWriter, "write", flaky)
    out = tmp_path / "t"
    with pytest.raises(Interrupt):
        trace(*args, out=out, **kw)
    monkeypatch.setattr(tf.TraceWriter, "write", real)
    raw = (out / "points.csv").read_bytes()
    (out / "points.csv").write_bytes(raw[:-10])
    with pytest.warns(UserWarning, match="continues from its last committed state"):
        res = trace(*args, out=out, resume=True, **kw)
    assert res.status == whole.status
    assert res.column("value")[-1] == pytest.approx(whole.column("value")[-1], abs=1e-10)
    assert len(res) == len(whole) - 1


# ---------------------------------------------------------------------------------------------------------
# section 6: unclear messages
# ---------------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("span", [(1.0, 0.0), (3.0, 4.0), (0.7, -0.2), (1e-3, 0.0)])
def test_the_chord_rule_is_one_inclusive_relative_slack(span):
    """1 + 1e-9 was refused as "not longer than the chord" and 1 + 2e-9 accepted: the rule is a relative
    slack of at least CHORD_SLACK_MIN (inclusive, to round-off), and the message says so."""
    chord = math.hypot(*span)
    for slack in (CHORD_SLACK_MIN, 2 * CHORD_SLACK_MIN, 1e-3):
        Scene(chord * (1 + slack), span, Gravity(1))
    for slack in (0.5 * CHORD_SLACK_MIN, 0.0, -0.1):
        with pytest.raises(SceneError) as exc:
            Scene(chord * (1 + slack), span, Gravity(1))
        assert exc.value.field == "length"
        assert "1e-09 relative" in str(exc.value) and "chord" in str(exc.value)
    Scene(1 + 1e-9, (1, 0), Gravity(1))


def test_slack_at_the_limit_solves():
    r = eqopt.solve(Scene(1 + 1e-9, (1, 0), Gravity(1), segments=20))
    assert r.success
    # the sag of a barely slack string: sqrt(3/8 slack) of the span (shallow-parabola limit)
    assert r.sag == pytest.approx(math.sqrt(3 / 8 * 1e-9), rel=0.05)


def test_unwritable_out_fails_before_solving(cli, no_solve):
    """/proc passes os.access even for root, the write failed only after the solve, naming a temp file."""
    target = UNWRITABLE / "r.json"
    bad(cli("solve", "--segments", "10", "--out", target), "--out", "/proc")
    bad(cli("solve", "--segments", "10", "--plot", UNWRITABLE / "s.png"), "--plot", "/proc")
    bad(cli("sweep", "--steps", "3", "--out", UNWRITABLE), "--out", "/proc")
    bad(cli(*TRACE, "--out", UNWRITABLE), "--out", "/proc")
    bad(cli("simulate", "--out", UNWRITABLE), "--out", "/proc")


def test_atomic_write_names_the_file_not_the_temporary():
    from eqopt.files import atomic_write_text
    with pytest.raises(OSError) as exc:
        atomic_write_text(UNWRITABLE.parent / "r.json", "x")
    assert exc.value.filename == "/proc/r.json" and ".tmp" not in str(exc.value)


def test_scene_file_with_a_byte_order_mark(tmp_path, cli):
    body = 'length = 1.5\nspan = [1.0, 0.0]\nsegments = 10\n[load]\ngravity = 1.0\n'
    path = tmp_path / "bom.toml"
    path.write_bytes("\ufeff".encode() + body.encode())
    assert Scene.from_toml(path).length == 1.5
    proc = cli("solve", path)
    assert proc.returncode == 0, proc.stderr


def test_obstacles_given_as_one_obstacle_or_not_a_list():
    disk = Disk((0.5, -1.0), 0.1)
    assert Scene(1.5, (1, 0), Gravity(1), obstacles=disk).obstacles == (disk,)
    for bad_value in (3, 2.5, None):
        with pytest.raises(SceneError) as exc:
            Scene(1.5, (1, 0), Gravity(1), obstacles=bad_value)
        assert exc.value.field == "obstacles" and repr(bad_value) in str(exc.value)


def test_to_toml_into_a_folder_or_a_missing_one(tmp_path):
    scene = Scene(1.5, (1, 0), Gravity(1))
    for target, words in ((tmp_path, "is a folder"), (tmp_path / "no" / "s.toml", "does not exist"),
                          (UNWRITABLE.parent / "s.toml", "cannot be written")):
        with pytest.raises(SceneError) as exc:
            scene.to_toml(target)
        assert exc.value.field == "path" and words in str(exc.value) and str(target) in str(exc.value)
    scene.to_toml(tmp_path / "s.toml")
    assert Scene.from_toml(tmp_path / "s.toml").length == 1.5


# ---------------------------------------------------------------------------------------------------------
# section 6: accepted silently
# ---------------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["out.xyz", "out", "out.jpg", "out.png.txt"])
def test_plot_with_an_unsupported_suffix_is_refused_before_solving(tmp_path, cli, no_solve, name):
    bad(cli("solve", "--segments", "10", "--plot", tmp_path / name), "--plot", ".png", "PNG")
    assert not (tmp_path / name).exists()


def test_plot_suffix_is_case_insensitive(tmp_path, cli):
    proc = cli("solve", "catenary", "--segments", "10", "--plot", tmp_path / "S.PNG")
    assert proc.returncode == 0 and (tmp_path / "S.PNG").read_bytes()[:4] == b"\x89PNG"


def test_resume_of_nothing_is_refused(tmp_path, cli, no_solve):
    missing = tmp_path / "none"
    bad(cli("sweep", "--steps", "3", "--out", missing, "--resume"), "--resume", "nothing to resume",
        "without --resume")
    bad(cli("grid", "--steps", "3", "--lengths", "1.5", "--out", missing, "--resume"), "--resume",
        "nothing to resume")
    bad(cli(*TRACE, "--out", missing, "--resume"), "--resume", "nothing to resume")
    (tmp_path / "empty").mkdir()
    bad(cli("sweep", "--steps", "3", "--out", tmp_path / "empty", "--resume"), "nothing to resume")
    assert not missing.exists()


def test_resume_of_nothing_is_refused_in_the_api(tmp_path):
    scene = Scene(1.5, (1, 0), Gravity(1), segments=10)
    with pytest.raises(ValueError, match="holds no sweep to continue"):
        eqopt.sweep(scene, "h", [0.0, 0.1], out=tmp_path / "none", resume=True, progress=False)


@pytest.mark.parametrize("flag, value", [("--max-folds", "-1"), ("--max-folds", "0"), ("--ds", "-0.1"),
                                         ("--ds", "nan"), ("--ds-max", "0.001"), ("--to", "0"),
                                         ("--param", "q"), ("--max-points", "1")])
def test_trace_refuses_bad_numbers_before_solving(cli, no_solve, flag, value):
    args = ["trace", "--from", "0", "--to", "1", flag, value]
    bad(cli(*args), flag, value if value != "nan" else "nan")


def test_solve_keyword_contradicting_the_options_object():
    """``options=SolveOptions(tol=1e-8), tol=1e-6`` let the keyword win without a word: now a ValueError
    naming both values; a keyword that repeats the object's value or sets a field the object leaves at
    its default is fine (documented in solve's docstring)."""
    scene = Scene(1.5, (1, 0), Gravity(1), segments=10)
    with pytest.raises(ValueError) as exc:
        eqopt.solve(scene, options=SolveOptions(tol=1e-8), tol=1e-6)
    assert "tol=1e-06" in str(exc.value) and "tol=1e-08" in str(exc.value)
    with pytest.raises(ValueError, match="method"):
        eqopt.solve(scene, options=SolveOptions(method="nlp"), method="socp")
    assert eqopt.solve(scene, options=SolveOptions(tol=1e-8), tol=1e-8).success
    r = eqopt.solve(scene, options=SolveOptions(tol=1e-8), method="nlp", stability=False)
    assert r.success and r.method == "nlp"
    assert "contradicts" in eqopt.solve.__doc__


@pytest.mark.parametrize("args, flag, value", [
    (["solve", "--method", "foo"], "--method", "foo"),
    (["solve", "--tol", "nan"], "--tol", "nan"),
    (["solve", "--tol", "-1"], "--tol", "-1"),
    (["solve", "--rtol", "2"], "--rtol", "2"),
    (["sweep", "--steps", "3", "--method", "bogus"], "--method", "bogus"),
    (["grid", "--steps", "3", "--method", "bogus"], "--method", "bogus"),
    (["grid", "--steps", "3", "--lengths", "0.5"], "--lengths", "0.5"),
    (["trace", "--param", "L", "--from", "1.2", "--to", "0.9"], "--from/--to", "0.9"),
])
def test_errors_name_the_command_line_option(cli, no_solve, args, flag, value):
    """The API's field names (method, tol, lengths) were printed; the user typed options."""
    bad(cli(*args), flag, value)


def test_out_with_a_trailing_slash_is_a_folder_not_a_file(tmp_path, cli, no_solve):
    """``--out new/`` wrote a FILE named new."""
    bad(cli("solve", "--out", f"{tmp_path / 'new'}/"), "--out", "names a folder")
    assert not (tmp_path / "new").exists()


def test_interrupt_message_fits_the_command(monkeypatch, cli):
    def interrupted(*a, **k):
        raise KeyboardInterrupt
    monkeypatch.setattr(sys.modules["eqopt.solve"], "solve", interrupted)
    proc = cli("solve", "--segments", "10")
    assert proc.returncode == 130 and "interrupted" in proc.stderr and "resume" not in proc.stderr


def test_a_long_solve_is_not_silent_on_a_terminal(monkeypatch, cli):
    """A solve that runs for seconds (critical range, contact scenes) says so on a terminal, in place."""
    from eqopt.cli import common
    real = sys.modules["eqopt.solve"].solve

    def slow(*a, **k):
        time.sleep(0.3)
        return real(*a, **k)
    monkeypatch.setattr(sys.modules["eqopt.solve"], "solve", slow)
    monkeypatch.setattr(common, "TICKER_DELAY", 0.05)
    monkeypatch.setattr(common, "TICKER_EVERY", 0.05)
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)
    proc = cli("solve", "catenary", "--segments", "10")
    assert proc.returncode == 0 and "\rsolving catenary (N = 10) ... 0 s" in proc.stderr
    monkeypatch.setattr(sys.stderr, "isatty", lambda: False)   # a log or a pipe: nothing
    assert "solving" not in cli("solve", "catenary", "--segments", "10").stderr


def test_writing_a_file_onto_a_folder_names_the_folder(tmp_path):
    """Any writer (figures, results, scenes): the error names the path given, not a temporary file."""
    from eqopt.files import atomic_write_text
    from eqopt.plot import solution
    with pytest.raises(IsADirectoryError) as exc:
        atomic_write_text(tmp_path, "x")
    assert exc.value.filename == str(tmp_path) and "folder" in str(exc.value)
    r = eqopt.solve(Scene(1.5, (1, 0), Gravity(1), segments=10), stability=False)
    with pytest.raises(IsADirectoryError) as exc:
        solution(r, tmp_path)
    assert exc.value.filename == str(tmp_path)
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]   # no temporary left behind


@pytest.mark.slow  # slow: every file of two trace folders damaged three ways, one resume each (~40 CLI runs)
def test_any_damaged_trace_file_resumes_or_restarts(tmp_path, monkeypatch, cli):
    """Every file of a running (interrupted) and of a finished trace folder cut in half, overwritten with
    garbage or deleted: ``--resume`` continues (rows dropped with a warning) or starts again with a warning,
    or (state.npz gone) says there is nothing to resume; never a traceback, always a whole trace after."""
    import shutil
    from eqopt.continuation import trace
    from eqopt.continuation import trace_files as tf
    scene = eqopt.builtin_scene("catenary").replace(segments=20)
    args, kw = (scene, "h", 0.0, 0.5), dict(max_points=8, ds=0.05)
    whole = trace(*args, **kw)

    class Interrupt(Exception):
        pass
    calls, real = {"n": 0}, tf.TraceWriter.write

    def flaky(self, *a, **k):
        calls["n"] += 1
        if calls["n"] == 5:
            raise Interrupt
        return real(self, *a, **k)
    with monkeypatch.context() as m:
        m.setattr(tf.TraceWriter, "write", flaky)
        with pytest.raises(Interrupt):
            trace(*args, out=tmp_path / "running", **kw)
    trace(*args, out=tmp_path / "done", **kw)
    argv = ["trace", "catenary", "--param", "h", "--from", "0", "--to", "0.5", "--segments", "20",
            "--max-points", "8", "--ds", "0.05", "--no-plots", "--resume", "--out"]
    cases = 0
    for kind in ("running", "done"):
        for name in sorted(p.name for p in (tmp_path / kind).iterdir()):
            for how in ("half", "garbage", "delete"):
                d = tmp_path / f"{kind}-{name}-{how}"
                shutil.copytree(tmp_path / kind, d)
                f = d / name
                if how == "half":
                    f.write_bytes(f.read_bytes()[:f.stat().st_size // 2])
                elif how == "garbage":
                    f.write_bytes(b"\x00garbage\xff" * 10)
                else:
                    f.unlink()
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    proc = cli(*argv, d)
                cases += 1
                where = (kind, name, how, proc.stderr)
                if name == "state.npz" and how == "delete":
                    bad(proc, "--resume", "nothing to resume")
                    continue
                assert proc.returncode == 0, where
                res = trace(*args, out=d, resume=True, **kw)     # the folder holds a whole trace again
                assert res.status == whole.status, where
                assert res.column("value")[-1] == pytest.approx(whole.column("value")[-1], abs=1e-10), where
    assert cases >= 24
