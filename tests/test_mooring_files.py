"""Mooring files and ``eqopt mooring`` (and ``eqopt solve`` on a file with a [mooring] table).

The reference numbers come from eqopt's own line and system solvers called directly (tested against closed
forms in test_mooring_multiseg.py / test_mooring_system.py): the file route must give the same answer to the
last digit (it calls them), and every bad field must be named with exit code 2 before any solve.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import eqopt
from eqopt.cli import main
from eqopt.mooring.files import is_mooring_file, read_mooring, report
from eqopt.mooring.multiline import multisegment
from eqopt.mooring.system import solve_system

EXAMPLES = Path(eqopt.__file__).parent / "examples" / "mooring"
LINE = EXAMPLES / "line.toml"
SYSTEM = EXAMPLES / "system.toml"


def test_example_line_file_is_the_multisegment_line():
    mf = read_mooring(LINE)
    res = solve_system(mf.system, nodes=mf.nodes)
    d = report(mf, res)["lines"][0]
    segs = [(s.length, s.weight, s.EA) for s in mf.system.lines[0].spec.segments]
    pts = [dict(joint=p.joint, weight=p.weight, buoyancy=p.buoyancy) for p in mf.system.lines[0].spec.points]
    assert {p.weight > 0 for p in mf.system.lines[0].spec.points} == {True, False}, "a clump and a buoy"
    fAH, fAV, fBH, fBV, info = multisegment(600.0, 130.0, segs, pts, CB=0.5, friction="range")
    assert (d["HF"], d["VF"], d["HA"], d["VA"], d["LBot"]) == (info["HF"], info["VF"], info["HA"], info["VA"],
                                                              info["LBot"])
    assert d["friction_range"]["fAH"] == list(info["range"]["fAH"])
    assert [s["stretch"] for s in d["segments"]] == list(info["segment_stretch"])


def test_cli_mooring_prints_the_engineer_outputs(tmp_path, capsys):
    png, out = tmp_path / "line.png", tmp_path / "r.json"
    assert main(["mooring", "line", "--plot", str(png), "--out", str(out)]) == 0
    text = capsys.readouterr().out
    for needle in ("HF, VF (end B)", "HA, VA (end A)", "LBot", "stiffness d(HF, VF)/d(XF, ZF)", "bottom chain",
                   "friction: anchor horizontal force admissible"):
        assert needle in text
    assert png.stat().st_size > 20_000
    assert json.loads(out.read_text())["lines"][0]["name"] == "leg 1"


def test_eqopt_solve_routes_a_mooring_file(capsys):
    assert main(["solve", str(SYSTEM), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert [p["name"] for p in d["points"] if not p["fixed"]] == ["west float", "east float"]
    assert d["imbalance_N"] < 1e-6


def test_eqopt_solve_refuses_string_options_on_a_mooring_file(capsys):
    assert main(["solve", str(SYSTEM), "--segments", "50"]) == 2
    assert "--segments: does not apply to a mooring file" in capsys.readouterr().err


def test_builtin_scene_mooring_is_still_a_string_scene():
    assert not is_mooring_file(Path(eqopt.__file__).parent / "examples" / "mooring.toml")
    assert eqopt.builtin_scene("mooring").segments == 100
    from eqopt.scene import builtin_names
    assert "line" not in builtin_names() and "system" not in builtin_names()


GOOD = LINE.read_text()


@pytest.mark.parametrize("old, new, field", [
    ("EA = 4.0e8", "EA = 0.0", "mooring.lines[0].segments[1].EA"),
    ("EA = 4.0e8", "EA = -4.0e8", "mooring.lines[0].segments[1].EA"),
    ("joint = 2", "joint = 3", "mooring.lines[0].points[1].joint=3 does not connect"),
    ('end = "fairlead"', 'end = "fairleed"', "mooring.lines[0].end='fairleed' is not a point"),
    ("depth = 150.0 ", "# no depth ", "mooring.seabed.depth is missing"),
    ("buoyancy = 120000.0", "buoyancy = 1.2e7", "mooring.lines[0].points[1].buoyancy: the buoys (total 1.2e+07 N) "
                                                "lift the whole line"),
    ("weight = 1100.0 ", "wieght = 1100.0 ", "mooring.lines[0].segments[0]: unknown key(s) ['wieght']"),
    ('friction_convention = "range"', 'friction_convention = "both"', "mooring.seabed.friction_convention"),
])
def test_bad_file_names_the_field(tmp_path, capsys, monkeypatch, old, new, field):
    import eqopt.mooring.system as sm
    assert old in GOOD
    f = tmp_path / "bad.toml"
    f.write_text(GOOD.replace(old, new, 1))
    calls = []
    real = sm.solve_system
    monkeypatch.setattr(sm, "solve_system", lambda *a, **k: calls.append(1) or real(*a, **k))
    code = main(["mooring", str(f)])
    err = capsys.readouterr().err
    assert code == 2 and not calls, err
    assert field in err, err


def test_friction_without_a_seabed_in_a_file(tmp_path, capsys):
    text = GOOD.replace("[mooring.seabed]\ndepth = 150.0", "[mooring.nothing]\ndepth = 150.0")
    f = tmp_path / "x.toml"
    f.write_text(text)
    assert main(["mooring", str(f)]) == 2
    assert "unknown key(s) ['nothing']" in capsys.readouterr().err
