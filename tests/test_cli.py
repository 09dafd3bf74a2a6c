"""CLI smoke tests: ``eqopt solve|sweep|grid`` via eqopt.cli.main (exit codes, files, JSON)."""

from __future__ import annotations

import json
import sys

import pytest

from eqopt.cli import main
from eqopt.io import read_points


def _need(method="nlp"):
    """Every back-end ships with eqopt: a missing one is a broken install and must fail, not skip."""
    from eqopt.solvers import get_backend
    get_backend(method)


def test_solve_builtin_tent_writes_json_and_plot(tmp_path, capsys):
    _need()
    out, png = tmp_path / "r.json", tmp_path / "shape.png"
    assert main(["solve", "--segments", "40", "--json", "--out", str(out), "--plot", str(png)]) == 0
    printed = json.loads(capsys.readouterr().out)  # --json: stdout is exactly one JSON document
    stored = json.loads(out.read_text())
    assert printed["status"] == stored["status"] == "solved"
    assert len(stored["nodes"]) == 41 and len(stored["tension"]) == 40
    assert png.stat().st_size > 10_000


def test_solve_failure_exit_code_and_advice(tmp_path, capsys, monkeypatch):
    """A solve limited to one solver iteration is not SOLVED: exit 1, the status and advice on stderr."""
    _need()
    import sys
    mod = sys.modules["eqopt.solve"]  # the module (eqopt.solve the attribute is the function)
    real = mod.solve
    monkeypatch.setattr(mod, "solve", lambda *a, **k: real(*a, **dict(k, max_iter=1, polish=False)))
    scene = tmp_path / "s.toml"
    scene.write_text('length = 1.5\nspan = [1.0, 0.0]\nsegments = 30\n[load]\ngravity = 1.0\npressure = -0.5\n')
    assert main(["solve", str(scene)]) == 1
    err = capsys.readouterr().err
    assert "iteration_limit" in err and "what to try" in err


def test_bad_input_exit_code_2_names_field(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('length = 0.5\nspan = [1.0, 0.0]\n[load]\ngravity = 1.0\n')
    assert main(["solve", str(bad)]) == 2
    assert "length" in capsys.readouterr().err
    assert main(["sweep", "--steps", "1"]) == 2
    assert "--steps" in capsys.readouterr().err
    assert main(["sweep", "--param", "q"]) == 2
    assert "--param" in capsys.readouterr().err
    assert main(["grid", "--lengths", "1.5,abc"]) == 2
    assert "--lengths" in capsys.readouterr().err
    assert main(["solve", str(tmp_path / "missing.toml")]) == 2
    assert "file" in capsys.readouterr().err


def test_sweep_both_writes_table_and_figures(tmp_path, capsys):
    """What is checked (point count, files, resume, summary) does not depend on the range: h/g up to 1.0
    still reaches the tent's self-contact branch (contacts from h/g = 0.7 at N = 30) but stops before the
    snap-through near 1.84 and its refined sub-steps.  Sweeps through the loop run by default in-process in
    test_sweep.py (hysteresis tests), and the CLI's default range with its jumps in test_cli_robust's slow test."""
    _need()
    out = tmp_path / "eqopt-out"
    argv = ["sweep", "--both", "--segments", "30", "--steps", "11", "--to", "1.0", "--out", str(out), "--json"]
    assert main(argv) == 0
    captured = capsys.readouterr()
    data = json.loads(captured.out)
    if sys.platform.startswith("linux"):
        assert "drawing them in this process" not in captured.err  # the (forked) figure worker drew them
    assert data["figures"] == [str(out / n) for n in ("bifurcation.png", "shapes.png", "phase.png")]
    assert data["summary"]["points"] == 21 and len(data["points"]) == 21
    assert len(read_points(out)) == 21
    for name in ("bifurcation.png", "shapes.png", "phase.png", "manifest.json", "points.csv"):
        assert (out / name).exists(), name
    # resume of a finished sweep: nothing new, same table
    assert main(argv + ["--resume", "--no-plots"]) == 0
    assert len(read_points(out)) == 21
    capsys.readouterr()
    # a plain summary otherwise
    assert main(["sweep", "--segments", "20", "--steps", "3", "--to", "0.4"]) == 0
    assert "statuses" in capsys.readouterr().out


def test_grid_cli(tmp_path, capsys):
    _need()
    out = tmp_path / "g"
    assert main(["grid", "--segments", "20", "--steps", "3", "--to", "1.0", "--lengths", "1.3,1.6",
                 "--workers", "1", "--out", str(out), "--json", "--no-exact"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["summary"]["points"] == 6 and (out / "regimes.png").exists() and (out / "grid.csv").exists()


def test_solve_descend_reports_a_stable_state(tmp_path, capsys):
    """The built-in tent (h/g = 0.8): --descend implies --stability and ends on a non-unstable state."""
    assert main(["solve", "--descend", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["status"] == "solved" and out["stability"]["verdict"] in ("stable", "neutral")


def test_solve_rtol_and_read_outs_in_json(capsys):
    """--rtol chooses N for the requested accuracy and the JSON carries the error estimate, the support
    reactions (their vertical parts carry the whole weight g L = 1.5 of the built-in catenary) and the
    typed evidence."""
    assert main(["solve", "catenary", "--rtol", "1e-5", "--no-stability", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["error"]["relative"] <= 1e-5 and data["segments"] > 100
    R = data["reactions"]
    assert R["left"][1] + R["right"][1] == pytest.approx(1.5, rel=1e-12)
    assert data["evidence"]["accuracy"]["met"] is True


def test_sweep_rtol_from_the_command_line(tmp_path, capsys):
    """--rtol reaches the sweep: every stored shape of the catenary sweep over L/x0 has more links than the
    scene's 20 (N = 20 misses 1e-4 against the string: its error is ~1e-3 x0, O(1/N^2)), and a value outside
    [1e-12, 1) is refused with exit 2 naming the option before anything is solved."""
    out = tmp_path / "sw"
    assert main(["sweep", "catenary", "--param", "L", "--from", "1.2", "--to", "1.4", "--steps", "3",
                 "--segments", "20", "--rtol", "1e-4", "--out", str(out), "--no-plots"]) == 0
    import numpy as np
    shapes = sorted((out / "shapes").glob("*.npz"))
    assert len(shapes) == 3
    assert all(np.load(f)["nodes"].shape[0] - 1 > 20 for f in shapes)
    capsys.readouterr()
    assert main(["sweep", "catenary", "--param", "L", "--rtol", "2", "--out", str(tmp_path / "bad")]) == 2
    assert "--rtol" in capsys.readouterr().err and not (tmp_path / "bad").exists()


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the figure worker forks (Linux only)")
def test_figure_worker_failure_is_reported_and_cancel_ends_it(tmp_path):
    """The figure worker (eqopt.cli.figure_worker) answers an unreadable folder with an error the caller
    reports (the CLI then draws in its own process), and a cancelled worker exits cleanly."""
    from eqopt.cli.figure_worker import FigureWorker

    w = FigureWorker("h", 1.5)
    assert w.draw(None, tmp_path / "no-such-sweep") is None
    assert "figure worker failed" in w.error and "no-such-sweep" in w.error
    w2 = FigureWorker("h", 1.5)
    w2.cancel()
    assert w2.exitcode == 0


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the figure worker forks (Linux only)")
def test_figure_worker_draws_all_figures_and_reports_a_failed_fork(tmp_path, monkeypatch):
    """The worker draws the bifurcation itself and the other two figures in a fork of itself (same files as
    eqopt.plot.sweep_figures in-process, byte for byte); a figure that fails in the fork makes the whole
    answer an error, so the caller draws in its own process instead of reporting a missing figure."""
    from eqopt import plot
    from eqopt.cli.figure_worker import FigureWorker
    from test_plot_figures import _synthetic_sweep

    res = _synthetic_sweep()
    w = FigureWorker("h", res.scene.length_ratio)
    got = w.draw(res, tmp_path)
    assert got == [str(tmp_path / n) for n in ("bifurcation.png", "shapes.png", "phase.png")], w.error
    ref = tmp_path / "ref"
    for path in plot.sweep_figures(res, ref):
        assert path.read_bytes() == (tmp_path / path.name).read_bytes(), path.name

    def broken(*a, **k):
        raise RuntimeError("no shapes today")

    monkeypatch.setattr(plot, "SWEEP_FIGURES", tuple((n, broken if n == "shapes.png" else f, o)
                                                     for n, f, o in plot.SWEEP_FIGURES))
    w = FigureWorker("h", res.scene.length_ratio)  # forked after the patch: the fork draws with it
    assert w.draw(res, tmp_path / "again") is None
    assert "fork failed" in w.error


def test_sweep_and_simulate_say_which_loads_they_apply(capsys):
    """Issue 19 section 5: ``eqopt sweep --param p`` on the default tent (g - 0.8 h) applies g - 0.8 h - p; the
    command says so (on stderr, before solving), and a sweep over h says it replaces the scene's h."""
    assert main(["sweep", "--param", "p", "--steps", "2", "--to", "0.2", "--segments", "20", "--no-plots"]) == 0
    err = capsys.readouterr().err
    assert "loads     : g=1 - h=0.8 (fixed) - p swept against gravity, p/g from 0 to 0.2" in err
    assert main(["sweep", "--steps", "2", "--to", "0.2", "--segments", "20", "--no-plots"]) == 0
    err = capsys.readouterr().err
    assert "g=1 (fixed) - h swept" in err and "replacing the scene's -h=0.8" in err
    assert main(["simulate", "--max-time", "0.05", "--segments", "10"]) in (0, 1)
    assert "loads     : g=1 - h=0.8" in capsys.readouterr().err
