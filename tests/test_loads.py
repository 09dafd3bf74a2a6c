"""Load algebra and the paper's load components (eqs. 15, 17, 19, 22 of Csanyi & Domokos)."""

import math

import numpy as np
import pytest

import eqopt
from eqopt import Bridge, Gravity, Load, Pressure, Weight, Wind

ALPHA = np.linspace(-math.pi, math.pi, 721)


def test_classical_loads_match_the_paper_for_slopes_up_to_vertical():
    # For |alpha| <= pi/2 the paper's forms hold: g cos, p cos^2, w cos^2, h (normal); g sin, p cos sin, 0, 0.
    a = np.linspace(-math.pi / 2, math.pi / 2, 181)
    g, p, w, h = 1.3, 0.7, 2.1, 0.4
    np.testing.assert_allclose(Gravity(g).f_n(a), g * np.cos(a), atol=1e-15)
    np.testing.assert_allclose(Gravity(g).f_t(a), g * np.sin(a), atol=1e-15)
    np.testing.assert_allclose(Bridge(p).f_n(a), p * np.cos(a) ** 2, atol=1e-15)
    np.testing.assert_allclose(Bridge(p).f_t(a), p * np.cos(a) * np.sin(a), atol=1e-15)
    np.testing.assert_allclose(Wind(w).f_n(a), w * np.cos(a) ** 2, atol=1e-15)
    np.testing.assert_allclose(Wind(w).f_t(a), 0.0, atol=0)
    np.testing.assert_allclose(Pressure(h).f_n(a), h, atol=0)
    np.testing.assert_allclose(Pressure(h).f_t(a), 0.0, atol=0)


def test_bridge_and_wind_stay_physical_past_vertical():
    # A load per horizontal projection acts downward whatever the direction of travel: past vertical
    # (cos < 0) the normal component changes sign with cos, unlike the paper's cos^2 form.
    a = np.array([0.75 * math.pi, -0.75 * math.pi])
    c = math.cos(0.75 * math.pi)
    np.testing.assert_allclose(Bridge(1.0).f_n(a), c * abs(c))
    assert np.all(Bridge(1.0).f_n(a) < 0)
    np.testing.assert_allclose(Wind(1.0).f_n(a), c * abs(c))
    # the vertical resultant of the bridge load, -f_t sin(a) - f_n cos(a) ... equals -p|cos a| (downward, per arc)
    fn, ft = Bridge(2.0).f_n(ALPHA), Bridge(2.0).f_t(ALPHA)
    vertical = -(ft * np.sin(ALPHA) + fn * np.cos(ALPHA))
    np.testing.assert_allclose(vertical, -2.0 * np.abs(np.cos(ALPHA)), atol=1e-14)


def test_gravity_resultant_is_vertical_at_every_slope():
    fn, ft = Gravity(1.0).f_n(ALPHA), Gravity(1.0).f_t(ALPHA)
    horizontal = -(ft * np.cos(ALPHA) - fn * np.sin(ALPHA))
    np.testing.assert_allclose(horizontal, 0.0, atol=1e-15)


def test_algebra_is_linear():
    a = Gravity(1) - Pressure(0.8)
    assert a.intensity("g") == 1.0 and a.intensity("h") == -0.8 and a.intensity("p") == 0.0
    b = 2 * (Gravity(1) - Bridge(1.5)) + Wind(0.5)
    assert tuple(b.intensity(k) for k in "gpwh") == (2.0, -3.0, 0.5, 0.0)
    np.testing.assert_allclose((a + b).f_n(ALPHA), a.f_n(ALPHA) + b.f_n(ALPHA), atol=1e-14)
    np.testing.assert_allclose((a - a).f_n(ALPHA), 0.0, atol=0)
    assert (a - a).is_zero
    np.testing.assert_allclose((a / 2).f_t(ALPHA), 0.5 * a.f_t(ALPHA))


def test_conservative_flags():
    assert (Gravity(1) - Pressure(0.8)).is_conservative
    assert not (Gravity(1) - Bridge(0.8)).is_conservative
    assert not Wind(1).is_conservative
    assert Gravity(1).is_dead and not Pressure(1).is_dead
    assert Weight([1.0, 2.0]).is_dead and not Weight([1.0, 2.0]).is_slope_only


def test_non_uniform_weight_from_callable_and_array_agree():
    f = Weight(lambda s: 1.0 + 2.0 * s)
    arr = Weight([1.0, 3.0])  # linear interpolation of the same profile
    sigma = np.linspace(0, 1, 11)
    np.testing.assert_allclose(f.weight_density(sigma), arr.weight_density(sigma), atol=1e-15)
    a = np.linspace(-1, 1, 11)
    np.testing.assert_allclose(f.f_n(a, sigma), (1 + 2 * sigma) * np.cos(a), atol=1e-15)
    with pytest.raises(ValueError, match="sigma"):
        f.f_n(a)


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), "1.0", None, True])
def test_non_finite_or_non_numeric_intensity_rejected(bad):
    with pytest.raises(ValueError, match="load.g"):
        Load(g=bad)


def test_bad_weight_profiles_rejected():
    with pytest.raises(ValueError, match="weight profile"):
        Weight([1.0])
    with pytest.raises(ValueError, match="finite"):
        Weight([1.0, float("nan")])
    with np.errstate(invalid="ignore"), pytest.raises(ValueError, match="weight profile"):
        Weight(lambda s: np.log(s - 2.0))


def test_describe_and_repr():
    assert (Gravity(1) - Pressure(0.8)).describe() == "g=1 - h=0.8"
    assert "Pressure(-0.8)" in repr(Gravity(1) - Pressure(0.8))
    assert isinstance(eqopt.Load().describe(), str)


def test_load_is_a_sum_of_terms():
    load = Gravity(1) - Pressure(0.8) + Weight([1.0, 3.0]) + Bridge(0.1)
    assert [t.kind for t in load.terms] == ["g", "p", "h", "weight"]  # canonical order, like terms merged
    assert load.intensity("h") == -0.8 and load.intensity("w") == 0.0
    assert load.dead_part() == Gravity(1) + Weight([1.0, 3.0])
    # the keyword constructor sets one kind on top of the terms (what dataclasses.replace relies on)
    assert Load(g=2.0, terms=load.terms) == load + Gravity(1)
    weights = tuple((t.intensity, t.profile) for t in load.terms if t.kind == "weight")
    assert Load(g=1.0, weights=weights) == load.dead_part()


def test_weight_tangential_component_and_mirroring():
    # f_t = g(sigma) sin(alpha) for a weight; mirroring reverses g along the string
    f = Weight(lambda s: 1.0 + 2.0 * s)
    a, sigma = np.linspace(-1, 1, 11), np.linspace(0, 1, 11)
    np.testing.assert_allclose(f.f_t(a, sigma), (1 + 2 * sigma) * np.sin(a), atol=1e-15)
    np.testing.assert_allclose(f.mirrored().weight_density(sigma), 3.0 - 2.0 * sigma, atol=1e-15)
    arr = Weight([1.0, 3.0, 2.0]) - Pressure(0.5)
    assert arr.mirrored() == Weight([2.0, 3.0, 1.0]) - Pressure(0.5)


def test_mirrored_scene_keeps_every_term():
    slope = eqopt.SlopeLoad(np.cos, np.sin, name="g")
    s = eqopt.Scene(1.5, (1.0, 0.2), Gravity(1) + 0.3 * slope + Weight([1.0, 0.0]))
    m = s.mirrored()
    assert m.load == Gravity(1) + 0.3 * slope + Weight([0.0, 1.0])


def test_boolean_weight_samples_refused():
    # TOML `weight = [true, false]` reached the model as weights 1, 0
    with pytest.raises(ValueError, match="not booleans"):
        Weight([True, False])


@pytest.mark.parametrize("profile,why", [
    (lambda s: 3e8 * np.exp(-((s - 1 / 256) / 1e-6) ** 2), "peaks at"),       # a spike between sample points
    (lambda s: 1.0 / (s - 0.3001), "changes its lumped link weights"),          # not integrable near s = 0.3
])
def test_profile_varying_below_the_link_length_warns_and_is_not_silently_wrong(profile, why):
    """The lumped model cannot see a weight that varies below the link length: a warning says so, and
    the check measures against the model's own nodal loads (the spike used to inflate the check's load
    scale, so a wrong state with compressed links passed)."""
    import eqopt
    from eqopt.loads.weight import UnresolvedWeightWarning
    with pytest.warns(UnresolvedWeightWarning, match=why):
        scene = eqopt.Scene(1.5, (1.0, 0.0), Gravity(1.0) + Weight(profile), segments=100)
    res = eqopt.solve(scene)
    if res.success:
        assert res.residuals.force <= 1e-6 and res.residuals.compression == 0.0


def test_smooth_profile_does_not_warn():
    import warnings
    import eqopt
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert eqopt.solve(eqopt.Scene(1.5, (1.0, 0.0), Weight(lambda s: 1.0 + s), segments=50)).success
