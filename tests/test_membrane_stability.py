"""eqopt.membrane (issue 23), second part: stability, volume control, sewn sheets, the fully wrinkled ODE,
``eqopt solve`` on a membrane TOML, the convergence table.

Where the reference numbers come from:
* the stiffness matrix: central differences of the Lagrangian gradient (written here from the revolved volume
  and the link lengths), step 1e-6 -> agreement to ~1e-8 relative (truncation h^2 and round-off eps/h);
* the fully wrinkled clamped disc: an independent ODE solve (eqopt.membrane.theory.wrinkled_meridian: scipy
  DOP853 at rtol 1e-12 with shooting; a different method - a continuous string of tension r T1 under loads p r
  and w R0 - from the solver's discrete energy minimisation); the discrete error is O(1/N^2), asserted through
  ratios per doubling in [3.5, 4.5] (measured 4.00);
* two discs sewn pole to pole against the mirrored (Seam) Mylar balloon with half the links: the same discrete
  problem, so agreement to IPOPT's tolerance (measured 1e-14; asserted 1e-9);
* stability verdicts: strict minima (positive multipliers on a rigid set, or a positive reduced Hessian) and a
  saddle found by volume control whose unstable mode leads to a lower energy (asserted: lower by > 1e-5 of
  |E|, measured 2e-3 relative).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import eqopt.membrane as em
from eqopt.membrane import Clamped, Membrane, Pattern, Pole, solve
from eqopt.membrane.check import revolved_volume, volume_gradient
from eqopt.membrane.stability import Control, Verdict, stability, stiffness, volume_hessian

RIM = math.sin(math.pi / 3)


def _cap(w=0.0, q=0.0, p=1.0):
    return Membrane(Pattern.spherical_cap(1.0, math.pi / 3), Pole(), Clamped(RIM, 0.0), pressure=p, weight=w, snow=q)


def _disc(w=0.0, p=1.0):
    return Membrane(Pattern.disc(1.0), Pole(), Clamped(0.9, 0.0), pressure=p, weight=w)


def _energy(res, r=None, z=None):
    r = res.r if r is None else r
    z = res.z if z is None else z
    a = res.band_split
    return -res.membrane.pressure * revolved_volume(r, z) + float(np.sum(res.band_weight * (a * z[:-1] + (1 - a) * z[1:])))


# --------------------------------------------------------------------------------------------- stiffness
def test_stiffness_is_the_lagrangian_hessian():
    """K = d2/dx2 (E + sum T_j d_j) at the reported T, against central differences of the analytic gradient."""
    res = solve(_disc(0.3), N=12)
    n = res.N + 1
    T = res.T

    def grad(x):
        r, z = x[:n], x[n:]
        g = -res.membrane.pressure * volume_gradient(r, z)
        gv = np.concatenate([g[:, 0], g[:, 1]])
        d = np.diff(np.column_stack([r, z]), axis=0)
        u = d / np.hypot(d[:, 0], d[:, 1])[:, None]
        for j in range(n - 1):
            gv[[j, n + j]] -= T[j] * u[j]
            gv[[j + 1, n + j + 1]] += T[j] * u[j]
        return gv                                        # weight is linear in z: no curvature

    x0 = np.concatenate([res.r, res.z])
    h = 1e-6
    K_fd = np.column_stack([(grad(x0 + h * e) - grad(x0 - h * e)) / (2 * h) for e in np.eye(2 * n)])
    K = stiffness(res)
    assert np.allclose(K, K.T, atol=1e-12)
    assert np.max(np.abs(K - K_fd)) < 1e-7 * np.max(np.abs(K))
    # the volume Hessian alone, against differences of the volume gradient
    Hv_fd = np.column_stack([(np.concatenate(volume_gradient(*np.split(x0 + h * e, 2)).T)
                              - np.concatenate(volume_gradient(*np.split(x0 - h * e, 2)).T)) / (2 * h)
                             for e in np.eye(2 * n)])
    assert np.max(np.abs(volume_hessian(res.r, res.z) - Hv_fd)) < 1e-7


# --------------------------------------------------------------------------------------------- verdicts
def test_stable_states():
    """Rigid taut shapes (sphere, capsule, taut dome: positive multipliers, no free direction) and fully wrinkled
    ones (Mylar, the clamped disc, the inverted dome: a positive reduced Hessian) are stable; an unloaded
    membrane (K = 0) is marginal."""
    for m in (Membrane.sphere(), Membrane.capsule(), _cap(0.3)):
        st = stability(solve(m, N=40))
        assert st.verdict is Verdict.STABLE and st.free_directions == 0, st.message
    for m in (Membrane.mylar_balloon(), _disc(0.5), _cap(0.9)):
        res = solve(m, N=40)
        st = stability(res)
        assert res.ok and st.verdict is Verdict.STABLE and st.free_directions > 0 and st.smallest > 1e-4, st.message
    idle = solve(Membrane(Pattern.disc(1.0), Pole(), Clamped(0.9, 0.0)), N=20)
    assert stability(idle).verdict is Verdict.MARGINAL
    with pytest.raises(ValueError, match="control must be a Control"):
        stability(idle, "volume")


def test_saddle_under_pressure_control_found_by_volume_control():
    """The collapsing 60-degree dome traced by volume (w = 0.5, N = 40, continuation from the taut volume): the
    kink that forms next to the rim moves node by node, and between two positions the state is a saddle under
    a gas supply (pressure control: a negative reduced-Hessian eigenvalue, measured -0.020 at V = 0.525) while
    stable under volume control (the volume constraint removes that mode).  Leaving along the mode and
    re-minimising under pressure control reaches a stable state of lower energy."""
    prev, saddles = None, []
    for V in (0.55, 0.525, 0.5, 0.475, 0.45):
        res = solve(_cap(0.5), N=40, volume=V, guess=prev)
        prev = res
        assert res.ok and res.volume == pytest.approx(V, abs=1e-9), res.message
        assert stability(res, Control.VOLUME).verdict is Verdict.STABLE
        st = stability(res)
        if st.verdict is Verdict.UNSTABLE:
            saddles.append((res, st))
    assert saddles, "no pressure-unstable state on the volume-controlled path (measured: at V = 0.525 and 0.45)"
    for res, st in saddles:
        assert st.smallest_weak < -1e-3 and st.mode.shape == (res.N + 1, 2)
        out = solve(res.membrane, N=res.N, guess=(res.r + 1e-2 * st.mode[:, 0], res.z + 1e-2 * st.mode[:, 1]))
        assert out.ok and stability(out).verdict is Verdict.STABLE
        assert _energy(out) < _energy(res) - 1e-5 * abs(_energy(res))


def test_volume_control_reproduces_pressure_control():
    """Solving at the volume a pressure-controlled solve found returns that pressure and shape."""
    ref = solve(_disc(0.5), N=40)
    res = solve(_disc(0.5, p=0.3), N=40, volume=ref.volume)         # 0.3: only the start
    assert res.ok and res.membrane.pressure == pytest.approx(1.0, rel=1e-8)
    assert np.allclose(res.z, ref.z, atol=1e-8) and np.allclose(res.r, ref.r, atol=1e-8)
    # a seam: the volume is of both sheets.  The Mylar balloon's shape does not depend on p, so below its
    # largest volume an unloaded balloon is in equilibrium only at p = 0 (a slack, partly deflated bag)
    mylar = solve(Membrane.mylar_balloon(), N=40)
    less = solve(Membrane.mylar_balloon(pressure=2.0), N=40, volume=0.8 * mylar.volume)
    assert less.ok and less.volume == pytest.approx(0.8 * mylar.volume, rel=1e-9)
    assert abs(less.membrane.pressure) < 1e-6
    with pytest.raises(ValueError, match=r"solve.volume must be finite, got nan"):
        solve(_disc(0.5), N=10, volume=float("nan"))


# --------------------------------------------------------------------------------------------- theory
def test_fully_wrinkled_disc_dome_against_the_ode():
    """A flat disc (a = 1) clamped at r = 0.9 under pressure and weight w = 0.3 p: fully wrinkled (T2 = 0), its
    meridian a string of tension C = r T1 under p r and w R0.  Pole height, volume and C converge O(1/N^2) to the
    independent ODE solve (measured ratios 4.00; errors 4.7e-6, 6.3e-6 at N = 160)."""
    ref = em.theory.wrinkled_meridian(Pattern.disc(1.0), 0.9, 1.0, 0.3)
    errs = []
    for N in (40, 80, 160):
        res = solve(_disc(0.3), N=N)
        assert res.ok and res.wrinkled_fraction == 1.0 and res.check.passed
        # C at the link centroids (where T1 is read) from the ODE's dense output
        a, b = res.r[:-1], res.r[1:]
        sc = res.s[:-1] + (a + 2 * b) / (3 * (a + b)) * np.diff(res.s)
        C = ref["sol"].sol(sc)[3]
        errs.append((res.z[0] - ref["pole_height"], res.volume - ref["volume"],
                     np.max(np.abs(res.T[1:] / (2 * math.pi) - C[1:]))))
    for k in range(3):
        e = [abs(x[k]) for x in errs]
        assert 3.5 < e[0] / e[1] < 4.5 and 3.5 < e[1] / e[2] < 4.5, (k, e)
    assert abs(errs[-1][0]) < 1e-5 and abs(errs[-1][1]) < 1e-5


def test_equal_tensions_reduce_to_the_papers_equation():
    """T1 k1 + T2 k2 = f_n on the sphere (T1 = T2 = p R / 2, k1 = k2 = 1/R): the paper's k1 + k2 = f_n / T; and on
    the discrete sphere result with k1 from its turning angles, k2 = n_r / r: both sides agree to O(1/N^2)."""
    assert em.theory.normal_balance(0.5, 0.5, 1.0, 1.0, 1.0) == pytest.approx(0.0, abs=1e-15)
    T = 0.5
    assert (1.0 + 1.0) - 1.0 / T == pytest.approx(em.theory.normal_balance(T, T, 1.0, 1.0, 1.0) / T, abs=1e-15)
    worst = []
    for N in (50, 100):
        res = solve(Membrane.sphere(), N=N)
        i = np.arange(N // 10, N - N // 10)
        x = np.column_stack([res.r, res.z])
        t = x[i + 1] - x[i - 1]
        t /= np.hypot(t[:, 0], t[:, 1])[:, None]
        ln = np.hypot(*np.diff(x, axis=0).T)
        k1 = -res.turning[i] / (0.5 * (ln[i - 1] + ln[i]))
        k2 = -t[:, 1] / res.r[i]
        Tn = 0.5 * (res.T1[i - 1] + res.T1[i])
        assert np.allclose(Tn, res.T2[i], rtol=1e-3)                  # equal tensions on the sphere
        worst.append(np.max(np.abs((k1 + k2) - 1.0 / res.T2[i])))     # k1 + k2 = f_n / T, f_n = p = 1
    assert worst[0] / worst[1] > 3.5 and worst[1] < 1e-3, worst


# --------------------------------------------------------------------------------------------- sewn sheets
def test_two_sheets_sewn_at_their_rims():
    """Two discs sewn pole to pole are the Mylar balloon; a disc sewn to a spherical cap (same rim) is a pillow
    whose flat side wrinkles and whose curved side stays taut."""
    for N in (20, 40):
        a = solve(Membrane.mylar_balloon(), N=N)
        b = solve(Membrane.sewn(Pattern.disc(1.0), Pattern.disc(1.0)), N=2 * N)
        assert b.ok and b.wrinkled_fraction == 1.0
        for q in ("radius", "height", "volume"):
            assert getattr(b, q) == pytest.approx(getattr(a, q), rel=1e-9)
    R = 1.0 / math.sin(1.0)
    res = solve(Membrane.sewn(Pattern.disc(1.0), Pattern.spherical_cap(R, 1.0)), N=80)
    assert res.ok and res.check.passed, res.message
    top = res.s < 0.95
    assert res.wrinkled[1:][top[1:]].all()
    with pytest.raises(ValueError, match=r"Pattern.sewn: the rims differ"):
        Pattern.sewn(Pattern.disc(1.0), Pattern.disc(1.2))


# --------------------------------------------------------------------------------------------- CLI
def test_eqopt_solve_routes_membrane_toml(tmp_path, capsys):
    """`eqopt solve FILE.toml` with a [membrane] table is solved by eqopt.membrane; bad input exits 2 naming the
    field before solving; string-only options are refused (run in process, through eqopt.cli.main)."""
    from types import SimpleNamespace
    from eqopt.cli import main
    from eqopt.membrane.io import EXAMPLES

    def run(*a):
        code = main(["solve", *a])
        cap = capsys.readouterr()
        return SimpleNamespace(returncode=code, stdout=cap.out, stderr=cap.err)
    out = tmp_path / "m.json"
    p = run(f"{EXAMPLES}/mylar.toml", "--segments", "30", "--out", str(out), "--plot", str(tmp_path / "m.png"))
    assert p.returncode == 0, p.stderr
    assert "stability : stable" in p.stdout
    data = json.loads(out.read_text())
    assert data["N"] == 30 and data["status"] == "solved" and data["stability"]["verdict"] == "stable"
    assert (tmp_path / "m.png").read_bytes()[:4] == b"\x89PNG"
    bad = tmp_path / "bad.toml"
    for text, msg in (('kind = "disc"\na = 1.0', "clamped rim radius r = 1.5 is outside the pattern"),
                      ('kind = "table"\ns = [0.0, 1.0]\nR0 = [0.5, -0.1]', "R0[1] = -0.1"),):
        bad.write_text(f'[membrane]\n[membrane.pattern]\n{text}\n[membrane.start]\nsupport = "pole"\n'
                       '[membrane.end]\nsupport = "clamped"\nr = 1.5\n[membrane.load]\npressure = 1.0\n')
        p = run(str(bad))
        assert p.returncode == 2 and msg in p.stderr, p.stderr
    bad.write_text('[membrane]\n[membrane.pattern]\nkind = "disc"\na = 1.0\n[membrane.start]\nsupport = "pole"\n'
                   '[membrane.end]\nsupport = "seam"\n[membrane.load]\npressure = nan\n')
    p = run(str(bad))
    assert p.returncode == 2 and "Membrane.pressure must be finite, got nan" in p.stderr
    p = run(f"{EXAMPLES}/mylar.toml", "--method", "socp")
    assert p.returncode == 2 and "--method: not an option for a membrane scene" in p.stderr


# --------------------------------------------------------------------------------------------- convergence
def test_convergence_table_reports_every_quantity():
    """Richardson orders of every reported scalar (Mylar, N = 40, 80, 160; the mid-meridian point is a node at
    every level, as it must be for a regular error expansion): order 2 where it is smooth (measured 1.99-2.00)."""
    tab = em.convergence(Membrane.mylar_balloon(), (40, 80, 160))
    for q in ("radius", "height", "volume", "energy", "pole_z", "C_start", "C_mid", "C_end", "T1_mid", "T1_end"):
        assert tab[q]["order"] == pytest.approx(2.0, abs=0.1), (q, tab[q])
    assert tab["wrinkled_fraction"]["values"] == [1.0, 1.0, 1.0] and tab["kinks"]["values"] == [0, 0, 0]
    assert tab["T2_mid"]["order"] == math.inf and tab["T2_mid"]["values"] == [0.0, 0.0, 0.0]   # exact zero
    # the taut dome under weight: T1 and T2 at the ends against the classical shell solution, O(1/N^2)
    tab = em.convergence(_cap(0.3), (40, 80, 160))
    ph = math.pi / 3
    # (T1 at the rim is 3e-6 off at N = 40 already, 3e-7 at N = 160: near IPOPT's noise, so its order is not asserted)
    assert tab["T1_end"]["values"][-1] == pytest.approx(0.5 - 0.3 / (1 + math.cos(ph)), abs=2e-6)
    assert tab["T2_end"]["extrapolated"] == pytest.approx(0.5 + 0.3 * (1 / (1 + math.cos(ph)) - math.cos(ph)), abs=1e-6)
    assert tab["T2_start"]["extrapolated"] == pytest.approx(0.5 + 0.3 * (0.5 - 1.0), abs=1e-4)
    for q in ("T1_mid", "T2_mid", "T2_end", "C_mid", "volume"):
        assert tab[q]["order"] == pytest.approx(2.0, abs=0.3), (q, tab[q])
    with pytest.raises(ValueError, match="constant ratio"):
        em.convergence(_cap(0.3), (40, 80, 100))
    assert all(tab[q]["status"] == ["solved"] * 3 for q in ("radius",))


def test_compiled_nlp_is_shared_between_scenes():
    """One compiled NLP per N serves every scene (the data are parameters): a scene solved after another one with
    the same N gives bit-for-bit what it gives alone (the cache cannot leak one scene's data into the next)."""
    from eqopt.membrane.solve import _SOLVERS
    _SOLVERS.clear()
    alone = solve(_cap(0.3, 0.1), N=30)
    n_alone = len(_SOLVERS)
    solve(Membrane.mylar_balloon(), N=30)
    solve(_disc(0.5), N=30)
    again = solve(_cap(0.3, 0.1), N=30)
    assert len(_SOLVERS) == n_alone == 1                             # one entry for N = 30, cold options
    assert np.array_equal(alone.z, again.z) and np.array_equal(alone.T, again.T)
