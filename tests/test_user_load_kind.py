"""Load kinds defined outside the package (here, in this test file) work everywhere a built-in kind does.

* ``deck`` (letter ``d``): a vertical load per unit horizontal projection, written as a user would, with
  ``xp.abs``; physically it is the bridge load, so every answer must equal the answer for ``Bridge``.
  It is not conservative: ``equations`` solves it, ``nlp`` says why it does not apply.
* ``side`` (letter ``u``): a uniform horizontal load per unit arc length (gravity tilted sideways): live,
  conservative, with an energy, so the NLP (CasADi energy) and ``equations`` (numpy + forward-mode
  Jacobian) must agree; its critical roots are ``g cos a + u sin a = 0``.

Both are used in a Scene, solved, given to the theory's critical roots, swept and traced over their
parameter, written to a scene file and read back, and solved from the command line (in-process).  The
recipe of docs/extending.md ("A load kind of your own") is run as written and its kind is then used the same way.  The
shared link-force expressions are checked against CasADi's automatic differentiation.

The kinds are registered when this file is imported (as a user's module would register them), so they stay
registered for the test session, on every xdist worker (collection imports every test file): their letters
(d, u, and the recipe's s) are ones no other test uses.
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

import eqopt
from eqopt import Bridge, Gravity, Load, Pressure, Scene, Status, Wind, solve
from eqopt.cli import main as cli_main
from eqopt.continuation import PARAMETERS, scene_at
from eqopt.continuation.arclength import trace
from eqopt.discrete import LoadModel
from eqopt.loads import LOAD_KINDS
from eqopt.loads.base import ClassicalTerm, abs_cos_poly, cos_abs_cos
from eqopt.loads import expression
from eqopt.loads.expression import CASADI
from eqopt.loads.registry import LoadKind, get_load_kind, load_kinds, register_load_kind
from eqopt.loads.toml import TOML_TERMS
from eqopt.theory import critical_roots

RECIPE = Path(__file__).resolve().parents[1] / "docs" / "extending.md"   # "A load kind of your own"


# ---- the user's kinds (outside eqopt/) -------------------------------------------------------------------
@dataclass(frozen=True, repr=False)
class DeckTerm(ClassicalTerm, kind="d", name="deck", factory="Deck", toml_key="deck", ranks=(6, 4),
               dead=False, conservative=False, parameter="d"):
    """A deck load q per unit horizontal projection, vertical (positive downward, like gravity)."""

    intensity: float

    def f_n(self, alpha, sigma=None):
        return self.intensity * cos_abs_cos(alpha)

    def f_t(self, alpha, sigma=None):
        return self.intensity * np.abs(np.cos(alpha)) * np.sin(alpha)

    def cos_poly(self):
        return abs_cos_poly(self.intensity)

    @staticmethod
    def link_force(q, dx, dy, l, xp):
        return 0.0, -(q * xp.abs(dx))


def Deck(q: float) -> Load:
    return Load(terms=(DeckTerm(q),))


@dataclass(frozen=True, repr=False)
class SideTerm(ClassicalTerm, kind="u", name="side load", factory="Side", toml_key="side", ranks=(7, 5),
               dead=False, conservative=True, parameter="u", description="side load / gravity, u/g"):
    """A uniform horizontal load u per unit arc length, pushing towards +x."""

    intensity: float

    # load vector (u, 0) per unit arc length: f_t = -(q . t) = -u cos a, f_n = q_x sin a - q_y cos a = u sin a
    def f_n(self, alpha, sigma=None):
        return self.intensity * np.sin(alpha)

    def f_t(self, alpha, sigma=None):
        return -self.intensity * np.cos(alpha)

    @staticmethod
    def link_force(q, dx, dy, l, xp):
        return q * l, 0.0

    def energy(self, nodes, link_length):
        x = np.asarray(nodes, dtype=float)[:, 0]
        return -float(self.intensity * link_length * np.sum(0.5 * (x[:-1] + x[1:])))

    def casadi_energy(self, xv, yv, link_length, p):
        import casadi as ca
        return -p[0] * link_length * ca.sum1(0.5 * (xv[:-1] + xv[1:]))


def Side(u: float) -> Load:
    return Load(terms=(SideTerm(u),))


def _scene(load, N=40, **kw):
    return Scene(1.3, (1.0, 0.0), load, segments=N, **kw)


def _same_shape(a, b, atol=1e-9):
    np.testing.assert_allclose(a.nodes, b.nodes, atol=atol)
    np.testing.assert_allclose(a.tension, b.tension, atol=atol)


# ---- registry --------------------------------------------------------------------------------------------
def test_the_user_kinds_are_registered_and_listed_everywhere():
    assert get_load_kind("d").term is DeckTerm and get_load_kind("u").name == "side load"
    assert {"d", "u"} <= set(LOAD_KINDS) and {"deck", "side"} <= set(TOML_TERMS)
    assert {"d", "u", "h", "p", "w", "L"} <= set(PARAMETERS) and PARAMETERS["u"] == "side load / gravity, u/g"
    assert "deck / gravity" in PARAMETERS["d"]
    assert [k.kind for k in load_kinds()][:4] == ["g", "p", "w", "h"]
    load = Load(d=0.5) + Load(g=1.0)
    assert load == Gravity(1) + Deck(0.5) and load.intensity("d") == 0.5
    assert load.with_intensity("d", -0.25).intensity("d") == -0.25
    assert "d=0.5" in load.describe() and repr(Deck(2)) == "Deck(2)"


def test_a_clash_with_a_registered_kind_is_refused_and_a_rerun_replaces():
    with pytest.raises(ValueError, match="letter 'p' already belongs to load kind 'bridge'"):
        @dataclass(frozen=True, repr=False)
        class OtherBridge(ClassicalTerm, kind="p", name="other", factory="X", toml_key="other", ranks=(9, 9),
                          dead=False, conservative=False):
            intensity: float
    with pytest.raises(ValueError, match="toml_key 'deck'"):
        register_load_kind(LoadKind("zz", "zz", type("ZZ", (), {}), toml_key="deck"))
    before = get_load_kind("d")
    register_load_kind(LoadKind("d", "deck", DeckTerm, letter="d", toml_key="deck", keyword="d", parameter="d"))
    assert get_load_kind("d").term is before.term  # the same class again: replaced, not refused
    with pytest.raises(TypeError, match="unexpected keyword argument 'nope'"):
        Load(nope=1.0)


# ---- one expression, three evaluations -------------------------------------------------------------------
def _casadi_jacobian(term, d, l):
    import casadi as ca
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    fx, fy = term.casadi_link_forces(x, y, l)
    F = ca.Function("J", [x, y], [ca.jacobian(ca.vertcat(fx, fy), ca.vertcat(x, y)), ca.vertcat(fx, fy)])
    out = [F(dx, dy) for dx, dy in d]
    return np.array([np.array(J) for J, _ in out]), np.array([np.array(f).ravel() for _, f in out])


#: every registered kind with a link-force expression (built-in and this file's), one instance each
_LIVE = [k.term(-0.7 if i % 2 else 1.3) for i, k in enumerate(load_kinds())
         if getattr(k.term, "link_force", None) is not None and issubclass(k.term, ClassicalTerm)]


def test_the_live_kinds_checked_below_include_the_built_in_and_the_user_ones():
    assert {type(t) for t in _LIVE} >= {DeckTerm, SideTerm, type(Bridge(1).terms[0]), type(Wind(1).terms[0]),
                                        type(Pressure(1).terms[0])}


@pytest.mark.parametrize("term", _LIVE, ids=repr)
def test_link_force_expression_numpy_casadi_and_jacobians_agree(term):
    rng = np.random.default_rng(7)
    l = 0.2
    ang = rng.uniform(-np.pi, np.pi, 25)
    d = l * rng.uniform(0.3, 1.0, (25, 1)) * np.column_stack([np.cos(ang), np.sin(ang)])
    f = term.link_forces(d, l)
    J = term.link_jacobian(d, l)
    J_ad, f_ca = _casadi_jacobian(term, d, l)
    np.testing.assert_allclose(f, f_ca, rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(J, J_ad, rtol=1e-13, atol=1e-14)   # link_jacobian (an override or the forward-
    np.testing.assert_allclose(expression.jacobian(term.link_force, term.intensity, d, l), J_ad,  # mode AD)
                               rtol=1e-13, atol=1e-14)            # and the forward-mode AD vs CasADi's AD
    h = 1e-7                                                     # and both against finite differences
    for k in range(2):
        e = np.zeros(2)
        e[k] = h
        fd = (term.link_forces(d + e, l) - term.link_forces(d - e, l)) / (2 * h)
        np.testing.assert_allclose(J[:, :, k], fd, atol=1e-6)
    assert CASADI.name == "casadi"


def test_the_shooting_recursion_uses_the_same_expression():
    from eqopt.solvers.shooting import _closed_form
    l = 0.05
    a = np.linspace(-3.0, 3.0, 13) + 1e-3
    c, s = np.cos(a), np.sin(a)
    for term in (DeckTerm(0.9), SideTerm(-0.3)):
        fx, fy, gx, gy = _closed_form(term)(c, s, np.abs(c))
        d = l * np.column_stack([c, s])
        f = term.link_forces(d, l)
        np.testing.assert_allclose(l * np.broadcast_to(fx, a.shape), f[:, 0], atol=1e-15)
        np.testing.assert_allclose(l * np.broadcast_to(fy, a.shape), f[:, 1], atol=1e-15)
        dfa = np.einsum("mij,mj->mi", term.link_jacobian(d, l), np.column_stack([-d[:, 1], d[:, 0]]))
        np.testing.assert_allclose(l * np.broadcast_to(gx, a.shape), dfa[:, 0], atol=1e-14)
        np.testing.assert_allclose(l * np.broadcast_to(gy, a.shape), dfa[:, 1], atol=1e-14)


# ---- solve, theory -------------------------------------------------------------------------------------
def test_deck_solves_like_bridge_on_the_equations_backend_and_nlp_says_why_not():
    mine = solve(_scene(Gravity(1) - Deck(0.6)), method="equations")
    ref = solve(_scene(Gravity(1) - Bridge(0.6)), method="equations")
    assert mine.status is Status.SOLVED and mine.residuals.ok
    _same_shape(mine, ref)
    assert solve(_scene(Gravity(1) - Deck(0.6))).status is Status.SOLVED  # auto
    with pytest.raises(Exception, match="not conservative"):
        solve(_scene(Gravity(1) - Deck(0.6)), method="nlp")


def test_deck_through_the_casadi_transcription_matches_bridge():
    from eqopt.solvers.base import DiscreteProblem
    N = 12
    r = np.column_stack([np.linspace(0, 1, N + 1), -0.2 * np.sin(np.linspace(0, np.pi, N + 1))])
    import casadi as ca
    X = ca.SX.sym("X", N + 1, 2)
    out = []
    for load in (Gravity(1) - Deck(0.6), Gravity(1) - Bridge(0.6)):
        model = DiscreteProblem.from_scene(_scene(load, N=N)).model
        Fx, Fy = model.casadi_forces(X)
        F = ca.Function("F", [X], [ca.horzcat(Fx, Fy)])
        out.append(np.array(F(r)))
        np.testing.assert_allclose(out[-1], model.forces(r), atol=1e-15)
    np.testing.assert_array_equal(out[0], out[1])


def test_side_load_solves_on_nlp_and_equations_alike():
    sc = _scene(Gravity(1) + Side(0.5))
    a = solve(sc, method="nlp")
    b = solve(sc, method="equations")
    assert a.status is Status.SOLVED and b.status is Status.SOLVED and a.residuals.ok and b.residuals.ok
    _same_shape(a, b, atol=1e-7)
    model = LoadModel.from_load(sc.load, sc.length, sc.segments)
    assert model.is_conservative and model.has_live_terms


def test_critical_roots_of_the_user_kinds():
    np.testing.assert_allclose(critical_roots(Gravity(1) - Deck(2.0)), critical_roots(Gravity(1) - Bridge(2.0)))
    roots = critical_roots(Gravity(1) + Side(0.5))  # cos a + 0.5 sin a = 0: tan a = -2 (numerical: no cos_poly)
    np.testing.assert_allclose(roots, [math.atan(-2.0), math.atan(-2.0) + math.pi], atol=1e-9)


# ---- sweep, trace --------------------------------------------------------------------------------------
def test_sweep_over_the_user_parameter_matches_the_bridge_sweep():
    sc = _scene(Gravity(1), N=30)
    assert scene_at(sc, "d", 0.4).load == Gravity(1) - Deck(0.4)
    mine = eqopt.sweep(sc, "d", [0.0, 0.3, 0.6], directions="up", progress=False)
    ref = eqopt.sweep(sc, "p", [0.0, 0.3, 0.6], directions="up", progress=False)
    assert [p.record.status for p in mine.points] == ["solved"] * 3
    for a, b in zip(mine.points, ref.points):
        _same_shape(a, b)
    assert "deck / gravity" in mine.summary()


def test_trace_over_the_user_parameter():
    sc = _scene(Gravity(1), N=30)
    tr = trace(sc, "u", 0.0, 0.6, ds=0.1, stability=False)
    assert tr.parameter == "u" and len(tr) >= 3
    lam = np.array([p.value for p in tr.points])
    assert lam.max() >= 0.6 - 1e-9, tr.message
    last = tr.points[-1]
    ref = solve(scene_at(sc, "u", float(lam[-1])), method="equations")
    np.testing.assert_allclose(last.nodes, ref.nodes, atol=1e-7)


# ---- files and the command line --------------------------------------------------------------------------
def test_scene_file_round_trip_and_cli_solve(tmp_path, capsys):
    sc = _scene(Gravity(1) - Deck(0.6) + Side(0.1))
    path = tmp_path / "deck.toml"
    text = sc.to_toml(path)
    assert "deck = -0.6" in text and "side = 0.1" in text
    back = Scene.from_toml(path)
    assert back.load == sc.load and back == sc
    assert cli_main(["solve", str(path), "--json", "--no-stability", "--no-descend"]) == 0
    out = json.loads(capsys.readouterr().out)
    ref = solve(sc)
    assert out["status"] == "solved"
    np.testing.assert_allclose(np.asarray(out["nodes"]), ref.nodes, atol=1e-9)


def test_cli_sweep_accepts_the_user_parameter(tmp_path, capsys):
    path = tmp_path / "g.toml"
    _scene(Gravity(1), N=20).to_toml(path)
    code = cli_main(["sweep", str(path), "--param", "d", "--from", "0", "--to", "0.4", "--steps", "2", "--json",
                     "--direction", "up"])
    assert code == 0
    assert "d" in capsys.readouterr().out
    assert cli_main(["sweep", str(path), "--param", "nope", "--steps", "2"]) == 2
    assert "d, u" in capsys.readouterr().err


# ---- the docs recipe (docs/extending.md) -----------------------------------------------------------------------------------
def _recipe_blocks() -> list[str]:
    text = RECIPE.read_text(encoding="utf-8")
    section = re.search(r"^## A load kind of your own\n(.*?)^## ", text, flags=re.S | re.M).group(1)
    return re.findall(r"^```python\n(.*?)^```", section, flags=re.S | re.M)


def test_the_readme_recipe_registers_a_kind_that_works_everywhere(tmp_path):
    blocks = _recipe_blocks()
    assert blocks and "ClassicalTerm" in blocks[0]
    ns = {"__name__": "readme_recipe"}
    exec(compile(blocks[0], "docs/extending.md, A load kind of your own", "exec", dont_inherit=True), ns)
    kind = get_load_kind("c")
    assert kind.toml_key == "current" and "c" in PARAMETERS
    Current = ns["Current"]
    sc = _scene(Gravity(1) - Current(0.3))
    path = tmp_path / "current.toml"
    sc.to_toml(path)
    assert Scene.from_toml(path) == sc
    res = solve(sc, method="equations")
    assert res.status is Status.SOLVED and res.residuals.ok
    np.testing.assert_allclose(critical_roots(Gravity(1) + Current(0.5)),
                               [math.atan(-2.0), math.atan(-2.0) + math.pi], atol=1e-9)
    sw = eqopt.sweep(_scene(Gravity(1), N=20), "c", [0.0, 0.2], directions="up", progress=False)
    assert all(p.record.status == "solved" for p in sw.points)


def _everything(q, dx, dy, l, xp):
    """A made-up link force using every function of the namespace."""
    r = xp.hypot(dx, dy)
    a = xp.atan2(dy, dx)
    fx = q * xp.where(dx > 0.0, xp.sqrt(r) * xp.cos(a), xp.exp(dy / l) * xp.sign(dx)) + dy ** 3 / (1.0 + r)
    fy = -(q * xp.abs(dx) * xp.sin(a)) - 2.0 / (3.0 + dx * dx) + (1.0 - dy) * l
    return fx, fy


def test_every_namespace_function_differentiates_like_casadi():
    import casadi as ca
    rng = np.random.default_rng(3)
    d = rng.uniform(-1.0, 1.0, (30, 2))
    d = d[np.abs(d[:, 0]) > 1e-3]
    l = 0.7
    f = expression.evaluate(_everything, 1.1, d, l)
    J = expression.jacobian(_everything, 1.1, d, l)
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    fx, fy = expression.casadi_forces(_everything, 1.1, x, y, l)
    F = ca.Function("F", [x, y], [ca.vertcat(fx, fy), ca.jacobian(ca.vertcat(fx, fy), ca.vertcat(x, y))])
    for k, (dx, dy) in enumerate(d):
        val, jac = F(dx, dy)
        np.testing.assert_allclose(f[k], np.array(val).ravel(), rtol=1e-13, atol=1e-14)
        np.testing.assert_allclose(J[k], np.array(jac), rtol=1e-12, atol=1e-13)
    # the rate along a direction is the Jacobian contracted with it
    t = rng.normal(size=d.shape)
    vx, vy, gx, gy = expression.rate(_everything, 1.1, d[:, 0], d[:, 1], t[:, 0], t[:, 1], l)
    np.testing.assert_allclose(np.column_stack([gx, gy]), np.einsum("mij,mj->mi", J, t), rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(np.column_stack([vx, vy]), f, rtol=1e-15)


def test_python_m_eqopt_with_a_plugin_file_solves_a_scene_of_its_kind(tmp_path):
    """The command line in its own process: ``--plugin`` imports the user's file (here the docs recipe)
    before the parser is built, so its TOML key and --param choice exist."""
    import subprocess
    import sys
    plugin = tmp_path / "current.py"
    plugin.write_text(_recipe_blocks()[0], encoding="utf-8")
    scene = tmp_path / "scene.toml"
    scene.write_text("length = 1.3\nspan = [1.0, 0.0]\nsegments = 30\n\n[load]\ngravity = 1.0\ncurrent = -0.3\n",
                     encoding="utf-8")
    env = {**__import__("os").environ, "PYTHONPATH": str(Path(eqopt.__file__).resolve().parents[1])}
    run = subprocess.run([sys.executable, "-m", "eqopt", "--plugin", str(plugin), "solve", str(scene), "--json",
                          "--no-stability", "--no-descend"], capture_output=True, text=True, env=env, timeout=120)
    assert run.returncode == 0, run.stderr
    assert json.loads(run.stdout)["status"] == "solved"
    bad = subprocess.run([sys.executable, "-m", "eqopt", "solve", str(scene)], capture_output=True, text=True,
                         env=env, timeout=120)
    assert bad.returncode == 2 and "load.current" in bad.stderr  # without the plugin: an unknown load, named


def test_a_missing_plugin_is_bad_input(tmp_path, capsys):
    assert cli_main(["--plugin", str(tmp_path / "nope.py"), "solve"]) == 2
    assert "--plugin" in capsys.readouterr().err


def test_figures_theory_cli_and_a_stored_sweep_of_the_user_parameter(tmp_path, capsys):
    from eqopt.continuation import load_sweep
    from eqopt.plot import sweep_figures
    sc = _scene(Gravity(1), N=20)
    sw = eqopt.sweep(sc, "d", [0.0, 0.3], directions="up", progress=False, out=tmp_path / "sw")
    paths = sweep_figures(sw, tmp_path / "sw")
    assert paths and all(p.stat().st_size > 0 for p in paths)
    back = load_sweep(tmp_path / "sw")
    assert back.parameter == "d" and back.scene == sc
    path = tmp_path / "deck.toml"
    _scene(Gravity(1) - Deck(0.6)).to_toml(path)
    assert cli_main(["theory", str(path)]) == 0
    assert "critical roots" in capsys.readouterr().out


def test_a_refused_registration_changes_nothing_and_ids_and_letters_share_a_namespace():
    before = load_kinds()
    with pytest.raises(ValueError, match="already belongs to load kind 'weight'"):
        register_load_kind(LoadKind("zz", "zz", type("ZZ", (), {}), letter="weight"))
    with pytest.raises(ValueError, match="already belongs to load kind 'bridge'"):
        register_load_kind(LoadKind("d", "deck", DeckTerm, letter="d", toml_key="bridge"))  # a re-run, but clashes
    assert load_kinds() == before and get_load_kind("d").term is DeckTerm
