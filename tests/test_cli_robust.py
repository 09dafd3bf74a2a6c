"""Bad input and file trouble through the command line.

Every case here once escaped as a traceback (exit 1), a hang or a silent wrong file (issue 12).  The
contract under test is the README's: bad input exits with code 2 and one line naming the option, field
or file; nothing hangs; no traceback reaches the user.

Where the process boundary itself is the subject, the real interpreter runs ``python -m eqopt`` in a
subprocess (:func:`run_cli`): the exit code through ``sys.exit`` (``--version``), a FIFO that must not
block the process, two sweeps racing for one folder's lock.  Everywhere else :func:`cli` calls
``eqopt.cli.main(argv)`` in this process, which is exactly what ``python -m eqopt`` runs
(``eqopt/__main__.py``: ``sys.exit(main())``), with stdout/stderr captured: same code path, same exit
code and messages, without a second of interpreter and import start-up per call.  An exception escaping
``main`` there fails the test (it would be the traceback the user sees).
"""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
from contextlib import contextmanager
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
TENT_SMALL = ["--segments", "20", "--steps", "5", "--to", "0.8"]


def run_cli(*args, cwd=None, timeout=180) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, "-m", "eqopt", *map(str, args)], cwd=cwd, env=env, timeout=timeout,
                          capture_output=True, text=True)


@pytest.fixture
def cli(capsys):
    """``cli(*args)``: ``eqopt.cli.main(argv)`` in this process, returned like :func:`run_cli`'s result."""
    from eqopt.cli import main

    def run(*args):
        capsys.readouterr()
        try:
            code = main([str(a) for a in args])
        except SystemExit as exc:  # argparse's own usage errors exit from parse_args (code 2)
            code = exc.code
        cap = capsys.readouterr()
        return subprocess.CompletedProcess(args, code, cap.out, cap.err)
    return run


class Hang(BaseException):
    """Raised by :func:`no_hang` (not an OSError/ValueError, so the CLI cannot turn it into exit 2)."""


@contextmanager
def no_hang(seconds):
    """In-process stand-in for a subprocess timeout: SIGALRM interrupts a blocking call (e.g. opening a
    FIFO for reading, which waits for a writer forever) and fails the test."""
    def fail(signum, frame):
        raise Hang(f"blocked for {seconds} s")
    old = signal.signal(signal.SIGALRM, fail)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


def bad(proc, *words):
    """Exit 2, no traceback, and every word in the message."""
    assert proc.returncode == 2, (proc.returncode, proc.stdout, proc.stderr)
    assert "Traceback" not in proc.stderr, proc.stderr
    for w in words:
        assert w in proc.stderr, (w, proc.stderr)


def scene_file(tmp_path, body, name="s.toml"):
    p = tmp_path / name
    p.write_text(body)
    return p


GOOD = 'length = 1.5\nspan = [1.0, 0.0]\nsegments = 20\n[load]\ngravity = 1.0\npressure = -0.5\n'


def test_version():
    proc = run_cli("--version")
    from eqopt import __version__
    assert proc.returncode == 0 and proc.stdout.strip() == f"eqopt {__version__}"


def test_scene_file_that_is_a_folder_or_fifo_or_missing(tmp_path, cli):
    bad(cli("solve", tmp_path), "file", "folder")
    fifo = tmp_path / "scene.toml"
    os.mkfifo(fifo)
    # must not block: opening a FIFO for reading waits for a writer forever; the timeout catches a hang
    # (the real process once, then the other sub-commands in-process under the same guard)
    bad(run_cli("solve", fifo, timeout=60), "file", "not a regular file")
    with no_hang(60):
        bad(cli("theory", fifo), "not a regular file")
        bad(cli("sweep", fifo), "not a regular file")


@pytest.mark.skipif(os.geteuid() == 0, reason="root reads files whatever their mode")
def test_unreadable_scene_file(tmp_path, cli):
    p = scene_file(tmp_path, GOOD)
    p.chmod(0)
    bad(cli("solve", p), "file", str(p))


def test_unreadable_scene_file_in_process(tmp_path, monkeypatch, capsys):
    """The same path for root (who can read anything): the OSError of the open becomes exit 2."""
    from eqopt import files
    from eqopt.cli import main
    p = scene_file(tmp_path, GOOD)

    def denied(*a, **k):
        raise PermissionError(13, "Permission denied", str(p))
    monkeypatch.setattr(files.os, "open", denied)
    assert main(["solve", str(p)]) == 2
    assert "Permission denied" in capsys.readouterr().err


def test_scene_file_contents(tmp_path, cli):
    deep = scene_file(tmp_path, "length = 1.5\nspan = " + "[" * 50_000 + "]" * 50_000 + "\n", "deep.toml")
    bad(cli("solve", deep), "nested too deeply", str(deep))
    obst = scene_file(tmp_path, GOOD.replace("segments = 20\n", "segments = 20\nobstacle = 5\n"), "o.toml")
    bad(cli("solve", obst), "obstacle", "array of tables")
    huge = scene_file(tmp_path, GOOD.replace("[1.0, 0.0]", "[1e200, 0.0]").replace("1.5", "1.5e200"), "h.toml")
    bad(cli("solve", huge), "length", "1e+100")
    binary = tmp_path / "b.toml"
    binary.write_bytes(b"\xff\xfe\x00 not text")
    bad(cli("solve", binary), "UTF-8")


def test_scene_name_with_newline_survives_a_sweep_folder(tmp_path, cli):
    """The name is stored in the sweep manifest as TOML: it must be escaped, and resume must read it."""
    p = scene_file(tmp_path, 'name = "two\\nlines \\"quoted\\" \\\\ back"\n' + GOOD)
    out = tmp_path / "o"
    assert cli("sweep", p, *TENT_SMALL, "--out", out, "--no-plots").returncode == 0
    again = cli("sweep", p, *TENT_SMALL, "--out", out, "--no-plots", "--resume")
    assert again.returncode == 0, again.stderr
    from eqopt.continuation.sweeps import load_sweep
    assert load_sweep(out).scene.name == 'two\nlines "quoted" \\ back'


def test_output_paths_checked_before_solving(tmp_path, cli):
    afile = scene_file(tmp_path, "x", "afile")
    for flag in ("--out", "--plot"):
        bad(cli("solve", "--segments", "10", flag, tmp_path), flag, "folder")
        bad(cli("solve", "--segments", "10", flag, afile / "r.png"), flag, "is a file")
    bad(cli("sweep", *TENT_SMALL, "--out", afile), "--out", "is a file")
    bad(cli("sweep", *TENT_SMALL, "--out", afile / "sub"), "--out", "is a file")
    bad(cli("grid", *TENT_SMALL, "--lengths", "1.5", "--out", afile), "--out")


def test_unwritable_output(tmp_path, cli):
    """A read-only folder (as non-root) or /proc (as root: not writable even then) gives exit 2."""
    if os.geteuid() == 0:
        target = Path("/proc/eqopt-no-such-dir/r.json")
    else:
        ro = tmp_path / "ro"
        ro.mkdir()
        ro.chmod(0o555)
        target = ro / "r.json"
    bad(cli("solve", "--segments", "10", "--out", target), str(target.parent))


def test_steps_limit_and_ranges(cli):
    with no_hang(60):  # refused up front, not after building (or solving) ten million values
        bad(cli("sweep", "--steps", "10000000"), "--steps", "at most")
        bad(cli("grid", "--steps", "10000000"), "--steps", "at most")
        bad(cli("sweep", "--to", "inf"), "--from/--to")


@pytest.mark.dask
def test_unreachable_scheduler(tmp_path, cli):
    pytest.importorskip("distributed")  # the [test] extra installs it
    with no_hang(120):
        proc = cli("grid", *TENT_SMALL, "--lengths", "1.5", "--scheduler", "tcp://127.0.0.1:9",
                   "--connect-timeout", "1")
    bad(proc, "scheduler", "cannot reach")


def test_quick_start_runs_twice_with_overwrite(tmp_path, monkeypatch, cli):
    monkeypatch.chdir(tmp_path)  # the quick start's relative --out, where the user runs it
    args = ["sweep", "--both", *TENT_SMALL, "--out", "eqopt-out", "--no-plots"]
    first = cli(*args)
    assert first.returncode == 0, first.stderr
    # without --overwrite a second run is refused and says what to do
    bad(cli(*args), "already holds a sweep", "--overwrite")
    for _ in range(2):
        again = cli(*args, "--overwrite")
        assert again.returncode == 0, again.stderr
    rows = list(csv.DictReader((tmp_path / "eqopt-out" / "points.csv").open()))
    assert [int(r["index"]) for r in rows] == list(range(9))  # 5 up + 4 down, replaced, not appended
    bad(cli(*args, "--overwrite", "--resume"), "--overwrite")


# slow: two interpreters, each importing eqopt and one of them solving 21 points (~2 s of CPU); by default
# the lock's refusal of another running owner and its take-over of a stale one run in-process
# (test_lock_names_owner_and_stale_lock_is_taken_over), the refusal of a folder that already holds a sweep in
# test_quick_start_runs_twice_with_overwrite
@pytest.mark.slow
def test_second_writer_is_refused(tmp_path):
    """Two sweeps started together on one folder: one runs, the other exits 2 (lock, or 'already holds').
    The range stops at h/g = 1.0 (21 points, self-contact from 0.7, about a second of solving: the winner
    holds the lock while the loser, started with it, arrives); the sweep through the loop is in
    test_sweep.py (hysteresis tests) and the slow test below."""
    out = tmp_path / "o"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    cmd = [sys.executable, "-m", "eqopt", "sweep", "--both", "--segments", "30", "--steps", "11", "--to", "1.0",
           "--out", str(out), "--no-plots"]
    procs = [subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for _ in range(2)]
    results = [(p.wait(timeout=300), p.stderr.read()) for p in procs]
    assert sorted(r for r, _ in results) == [0, 2], results
    loser = next(err for r, err in results if r == 2)
    assert "another eqopt process" in loser or "already holds a sweep" in loser
    idx = [int(r["index"]) for r in csv.DictReader((out / "points.csv").open())]
    assert idx == list(range(21))  # no duplicate rows
    assert not (out / ".eqopt.lock").exists()  # released at the end


def test_lock_names_owner_and_stale_lock_is_taken_over(tmp_path, cli):
    """The lock's owner is another process that runs (a child ``sleep``), then one that has ended; the sweep
    runs in-process (main()), so the owner is never the sweeping process itself."""
    import socket
    out = tmp_path / "o"
    out.mkdir()
    lock = out / ".eqopt.lock"
    owner = subprocess.Popen(["sleep", "300"])
    try:
        lock.write_text(json.dumps({"pid": owner.pid, "host": socket.gethostname(), "created": "now"}))
        bad(cli("sweep", *TENT_SMALL, "--out", out, "--no-plots"), "another eqopt process", str(lock),
            f"pid {owner.pid}")
    finally:
        owner.kill()
        owner.wait()  # now a pid that no longer runs: its lock is stale
    lock.write_text(json.dumps({"pid": owner.pid, "host": socket.gethostname(), "created": "then"}))
    proc = cli("sweep", *TENT_SMALL, "--out", out, "--no-plots")
    assert proc.returncode == 0, proc.stderr
    assert not lock.exists()


def _sweep(cli, out, *extra):
    return cli("sweep", *TENT_SMALL, "--out", out, "--no-plots", *extra)


def test_resume_after_deleting_the_last_shape_reruns_it(tmp_path, cli):
    out = tmp_path / "o"
    assert _sweep(cli, out).returncode == 0
    last = out / "shapes" / "00004.npz"
    last.unlink()
    proc = _sweep(cli, out, "--resume")
    assert proc.returncode == 0, proc.stderr
    idx = [int(r["index"]) for r in csv.DictReader((out / "points.csv").open())]
    assert idx == [0, 1, 2, 3, 4] and last.exists()


def _refused_resume(cli, out, *words):
    """A resume refused with exit 2 naming ``words``; the refusal releases the folder's lock (in this one
    process too: test_refused_resume_releases_the_lock_in_process), so the next resume may run."""
    bad(_sweep(cli, out, "--resume"), *words)
    assert not (out / ".eqopt.lock").exists()


def test_damaged_or_edited_files_are_named(tmp_path, cli):
    out = tmp_path / "o"
    assert _sweep(cli, out).returncode == 0
    shape = out / "shapes" / "00002.npz"
    data = shape.read_bytes()
    shape.write_bytes(data[: len(data) // 2])  # truncated
    _refused_resume(cli, out, str(shape), "damaged")
    shape.write_bytes(data)
    table = out / "points.csv"
    text = table.read_text()
    rows = text.splitlines()
    cells = rows[3].split(",")
    cells[6] = repr(float(cells[6]) + 1e-6)  # sag of point 2, edited by hand
    table.write_text("\n".join(rows[:3] + [",".join(cells)] + rows[4:]) + "\n")
    _refused_resume(cli, out, str(table), "sag", "00002.npz")
    table.write_text(text)
    man = out / "manifest.json"
    man.write_text("{not json")
    _refused_resume(cli, out, str(man))


def test_refused_resume_releases_the_lock_in_process(tmp_path, cli):
    """A Python session that resumes a damaged sweep, repairs the file and resumes again must get the
    sweep, not 'another eqopt process is writing this folder' naming its own pid."""
    out = tmp_path / "o"
    assert _sweep(cli, out).returncode == 0
    shape = out / "shapes" / "00002.npz"
    data = shape.read_bytes()
    shape.write_bytes(data[: len(data) // 2])
    bad(_sweep(cli, out, "--resume"), str(shape), "damaged")
    shape.write_bytes(data)
    assert not (out / ".eqopt.lock").exists()
    assert _sweep(cli, out, "--resume").returncode == 0


def test_output_files_are_0644_and_stages_are_reported(tmp_path, cli):
    """Atomic writes go through mkstemp (mode 0600): the files must still get the ordinary 0644.  The
    figure stage after the progress bar is announced on stderr and the wall time printed."""
    old = os.umask(0o022)
    try:
        r, png = tmp_path / "r.json", tmp_path / "s.png"
        assert cli("solve", "catenary", "--segments", "20", "--out", r, "--plot", png).returncode == 0
        out = tmp_path / "o"
        proc = cli("sweep", "catenary", "--param", "p", *TENT_SMALL, "--out", out)
        assert proc.returncode == 0, proc.stderr
    finally:
        os.umask(old)
    assert "drawing the figures" in proc.stderr and "wall time :" in proc.stdout
    files = [r, png, out / "manifest.json", out / "points.csv", out / "shapes" / "00000.npz",
             out / "bifurcation.png"]
    for f in files:
        assert f.stat().st_mode & 0o777 == 0o644, (f, oct(f.stat().st_mode))
    assert not list(tmp_path.rglob("*.tmp"))


def test_default_solve_says_whether_it_is_stable(tmp_path, cli):
    """The built-in tent's default solve says whether its state is stable (a cold solve starts from the continuum
    double strand and lands on the stable staggered strand); the saddle messages: the in-process test below."""
    proc = cli("solve")
    assert proc.returncode == 0, proc.stderr
    assert "stability : stable" in proc.stdout


def test_the_cli_descends_from_a_saddle_and_says_so(monkeypatch, capsys):
    """With the pressure ramp (CONTACT.strand_start off) the built-in tent from the symmetric start stops on the
    symmetric double strand, a saddle: by default the CLI descends and says so; with --no-descend it says
    plainly that the state is a saddle and what to do."""
    from dataclasses import replace as dc_replace
    from eqopt.cli import main
    from eqopt.solvers import get_backend, settings
    monkeypatch.setattr(settings, "CONTACT", dc_replace(settings.CONTACT, strand_start=False))
    get_backend("nlp").continuation_cache.clear()
    assert main(["solve"]) == 0
    out = capsys.readouterr().out
    assert "stability : stable" in out and "descent   : the solver first stopped on a saddle" in out
    assert main(["solve", "--no-descend"]) == 0
    out = capsys.readouterr().out
    assert "stability : unstable" in out and "SADDLE" in out and "--no-descend" in out



def test_solve_stability_options_in_process(capsys):
    """The other stability switches (in-process main(): same code path as the subprocess, no start-up)."""
    from eqopt.cli import main
    assert main(["solve", "--no-descend", "--json"]) == 0
    cap = capsys.readouterr()
    assert json.loads(cap.out)["stability"]["verdict"] == "stable"   # the staggered strand (see above)
    assert main(["solve", "--no-stability"]) == 0
    assert "not assessed" in capsys.readouterr().out
    assert main(["solve", "--no-stability", "--descend"]) == 2
    assert "--no-stability" in capsys.readouterr().err


def test_default_sweep_range_reaches_past_the_loop():
    """Fast check of the defaults: the tent's up branch snaps at h/g = 1.84 (README, measured at N = 100),
    so the default --to must lie beyond it; the full sweep is the slow test below."""
    from eqopt.cli import build_parser
    args = build_parser().parse_args(["sweep"])
    assert args.stop >= 1.9 and (args.stop - args.start) / (args.steps - 1) <= 0.05


@pytest.mark.slow
def test_default_sweep_range_shows_the_hysteresis_loop(tmp_path):
    """The main command's default range must hold the tent's loop: up branch jumps at h/g ~ 1.8 (the
    self-contact branch persists to about 1.8), down branch snaps back at ~ 1.5 (README, Regimes; the
    discrete solver's loss of stability of the arch at h/g ~ L/x0).  Coarse (N = 30, step 0.1) for speed:
    the jumps are then located to one step."""
    proc = run_cli("sweep", "--both", "--segments", "30", "--steps", "21", "--json", "--out", tmp_path / "o")
    assert proc.returncode == 0, proc.stderr
    s = json.loads(proc.stdout)["summary"]
    jumps = {j["direction"]: j["value"] for j in s["branch_jumps"]}
    assert 1.7 <= jumps["up"] <= 1.95 and 1.35 <= jumps["down"] <= 1.6, jumps
    big = [lp for lp in s["hysteresis"]["loops"] if lp[2] > 0.3]
    assert big and big[0][0] <= 1.5 and big[0][1] >= 1.7, s["hysteresis"]
    for name in ("bifurcation.png", "shapes.png", "phase.png"):
        assert (tmp_path / "o" / name).stat().st_size > 10_000


