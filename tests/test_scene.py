"""Scene validation (every error names the field and the value) and TOML round trips."""

import math

import numpy as np
import pytest

import eqopt
from eqopt import Disk, Gravity, Ground, HalfPlane, Pressure, Scene, SceneError, Weight

TENT = Gravity(1) - Pressure(0.8)


def test_valid_scene_and_derived_quantities():
    s = Scene(2.5, (2.0, 0.5), TENT, segments=40)
    assert s.x0 == 2.0 and s.y0 == 0.5
    assert s.chord == pytest.approx(math.hypot(2.0, 0.5))
    assert s.length_ratio == pytest.approx(1.25)
    assert s.boundary_slope == pytest.approx(math.atan(0.25))
    assert s.link_length == pytest.approx(2.5 / 40)
    assert s.arc.shape == (41,)


@pytest.mark.parametrize("kwargs, field, fragment", [
    (dict(length=1.0, span=(1.0, 0.0)), "length", "greater than the chord"),
    (dict(length=0.5, span=(1.0, 0.0)), "length", "greater than the chord"),
    (dict(length=2.0, span=(1.0, 1.8)), "length", "greater than the chord"),
    (dict(length=2.0, span=(0.0, 1.0)), "x0", "x0 > 0"),
    (dict(length=2.0, span=(-1.0, 0.0)), "x0", "x0 > 0"),
    (dict(length=float("nan"), span=(1.0, 0.0)), "length", "finite"),
    (dict(length="2", span=(1.0, 0.0)), "length", "real number"),
    (dict(length=2.0, span=(1.0, float("inf"))), "span[1]", "finite"),
    (dict(length=2.0, span=(1.0,)), "span", "pair"),
    (dict(length=2.0, span=5.0), "span", "pair"),
])
def test_bad_geometry_rejected_with_field_and_value(kwargs, field, fragment):
    with pytest.raises(SceneError) as info:
        Scene(kwargs["length"], kwargs["span"], TENT)
    msg = str(info.value)
    assert field in msg and fragment in msg
    assert isinstance(info.value, ValueError)


@pytest.mark.parametrize("segments, fragment", [(1, "at least 2"), (0, "at least 2"), (-5, "at least 2"),
                                                 (2.5, "integer"), ("100", "integer"), (True, "integer")])
def test_bad_segments_rejected(segments, fragment):
    with pytest.raises(SceneError, match=fragment) as info:
        Scene(1.5, (1.0, 0.0), TENT, segments=segments)
    assert "segments" in str(info.value) and repr(segments) in str(info.value)


def test_zero_load_and_non_load_rejected():
    with pytest.raises(SceneError, match="identically zero"):
        Scene(1.5, (1.0, 0.0), Gravity(1) - Gravity(1))
    with pytest.raises(SceneError, match="identically zero"):
        Scene(1.5, (1.0, 0.0), Weight([0.0, 0.0]))
    with pytest.raises(SceneError, match="load"):
        Scene(1.5, (1.0, 0.0), 1.0)


def test_unknown_option_rejected():
    with pytest.raises(SceneError, match="segmnts") as info:
        Scene(1.5, (1.0, 0.0), TENT, segmnts=10)
    assert "10" in str(info.value)
    with pytest.raises(SceneError, match="self_contact"):
        Scene(1.5, (1.0, 0.0), TENT, self_contact="yes")


def test_support_inside_obstacle_rejected():
    with pytest.raises(SceneError, match="ground"):
        Scene(1.5, (1.0, 0.0), Gravity(1), ground=Ground(height=0.1))
    with pytest.raises(SceneError, match=r"obstacles\[0\]"):
        Scene(1.5, (1.0, 0.0), Gravity(1), obstacles=[Disk((0.0, 0.0), 0.2)])
    with pytest.raises(SceneError, match="radius"):
        Disk((0.5, -0.5), -1.0)
    with pytest.raises(SceneError, match="normal"):
        HalfPlane((0, 0), (0, 0))


def test_scene_is_immutable_and_replace_revalidates():
    s = Scene(1.5, (1.0, 0.0), TENT)
    with pytest.raises(AttributeError):
        s.length = 2.0
    t = s.replace(length=2.0)
    assert t.length == 2.0 and s.length == 1.5
    with pytest.raises(SceneError, match="length"):
        s.replace(length=0.5)
    with pytest.raises(SceneError, match="colour"):
        s.replace(colour="red")


def test_toml_round_trip(tmp_path):
    s = Scene(1.7, (1.0, 0.2), Gravity(2.0) - Pressure(0.5) + Weight([0.0, 1.0, 0.5]), segments=64,
              ground=Ground(height=-0.8, slope=0.1), obstacles=[Disk((0.5, -0.3), 0.1)], name="demo")
    path = tmp_path / "s.toml"
    s.to_toml(path)
    back = Scene.from_toml(path)
    assert back.length == s.length and back.span == s.span and back.segments == 64
    assert back.load.intensity("g") == 2.0 and back.load.intensity("h") == -0.5
    np.testing.assert_allclose(back.load.weight_density(np.linspace(0, 1, 9)),
                               s.load.weight_density(np.linspace(0, 1, 9)))
    assert back.ground.normal == pytest.approx(s.ground.normal)
    assert back.ground.signed_distance(np.array([0.3, -0.5])) == pytest.approx(
        s.ground.signed_distance(np.array([0.3, -0.5])))
    assert back.obstacles == s.obstacles and back.name == "demo"


def test_callable_weight_cannot_be_written():
    s = Scene(1.5, (1.0, 0.0), Weight(lambda x: 1 + x))
    with pytest.raises(SceneError, match="callable"):
        s.to_toml()


@pytest.mark.parametrize("text, key", [
    ("length = 1.5\nspan = [1.0, 0.0]\n[load]\ngravity = 1.0\ncolour = 3\n", "load.colour"),
    ("length = 1.5\nspan = [1.0, 0.0]\nsegmentz = 3\n[load]\ngravity = 1.0\n", "segmentz"),
    ("span = [1.0, 0.0]\n[load]\ngravity = 1.0\n", "length"),
    ("length = 0.5\nspan = [1.0, 0.0]\n[load]\ngravity = 1.0\n", "length"),
    ("length = 1.5\nspan = [1.0, 0.0]\n[load]\ngravity = 'heavy'\n", "load.gravity"),
    ("length = 1.5\nspan = [1.0, 0.0]\n[load]\ngravity = 1.0\n[ground]\nheight = 0.5\n", "ground"),
    ("length = 1.5\nspan = [1.0, 0.0]\n[load]\ngravity = 1.0\n[[obstacle]]\nkind = 'cube'\n", "obstacle[0].kind"),
    ("length = 1.5\nspan = [1.0, 0.0]\n[load]\ngravity = 1.0\n[[obstacle]]\nkind = 'disk'\ncenter = [0.5, -0.5]\n"
     "radius = -2\n", "obstacle[0].radius"),
    ("length = 1.5\nspan = [1.0, 0.0\n", "file"),
])
def test_toml_errors_name_key_and_file(tmp_path, text, key):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(SceneError) as info:
        Scene.from_toml(path)
    assert key in str(info.value)
    assert str(path) in str(info.value)


def test_missing_file():
    with pytest.raises(SceneError, match="not found"):
        Scene.from_toml("/nonexistent/scene.toml")


def test_builtin_scenes_load():
    tent = eqopt.builtin_scene("tent")
    assert tent.load.intensity("g") == 1.0 and tent.load.intensity("h") == -0.8 and tent.length_ratio == 1.5
    for name in ("catenary", "bridge", "mooring"):
        assert isinstance(eqopt.builtin_scene(name), Scene)
    with pytest.raises(SceneError, match="available"):
        eqopt.builtin_scene("nope")


def test_mirrored_and_scaled():
    s = Scene(1.5, (1.0, 0.3), Weight([1.0, 2.0]), ground=Ground(-0.5, 0.2))
    m = s.mirrored()
    assert m.span == (1.0, -0.3)
    np.testing.assert_allclose(m.load.weight_density([0.0, 1.0]), [2.0, 1.0])
    # a point on the original ground maps to a point on the mirrored ground
    p = np.array([0.25, -0.5 + 0.2 * 0.25])
    q = np.array([1.0 - p[0], p[1] - 0.3])
    assert m.ground.signed_distance(q) == pytest.approx(0.0, abs=1e-12)
    big = s.scaled(100.0, 50.0)
    assert big.length == pytest.approx(150.0) and big.load.weight_density([0.0])[0] == pytest.approx(50.0)


def test_scene_pickles_through_the_constructor():
    import pickle
    s = Scene(1.7, (1.0, 0.2), Gravity(1) - Pressure(0.5) + Weight([1.0, 2.0]), segments=30,
              ground=Ground(-0.8), obstacles=[Disk((0.5, -0.3), 0.1)], self_contact=False, name="p")
    back = pickle.loads(pickle.dumps(s))
    assert back == s and back.name == "p" and back.self_contact is False


def test_weight_profile_non_finite_at_a_discretisation_point_rejected():
    # 1/(s - 0.55) is finite at the 11 probe points of WeightProfile.make (0, 0.1, ..., 1) but infinite
    # at node 11 of 20 links (s/L = 0.55): it used to reach the SOCP and come back as numerical_error
    load = Weight(lambda s: 1.0 / (s - 0.55))
    with pytest.raises(SceneError) as exc:
        Scene(1.5, (1.0, 0.0), load, segments=20)
    assert exc.value.field == "load" and "0.55" in str(exc.value)
    # 0.55 is no sample point of 21 links: accepted, but the singularity between the samples is reported
    from eqopt.loads.weight import UnresolvedWeightWarning
    with pytest.warns(UnresolvedWeightWarning):
        assert Scene(1.5, (1.0, 0.0), load, segments=21).segments == 21
