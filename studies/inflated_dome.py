"""An air-supported dome under its own weight and snow against pressure (issue 23, study).

Scenes (R = 1, p = 1, clamped rim on the ground plane z = 0):

1. spherical-gore dome, polar angle 60 deg (rim radius sin 60): weight w per pattern area, w/p = 0 .. 1.2,
   followed by continuation (each solve starts from the previous shape); again standing on a floor z >= 0;
   the collapse load from the rim's T1 (extrapolated to the rim) at N = 40, 80, 160; the collapse traced under
   volume control (a sealed fill: the pressure is what the volume takes) with each state's stability under a
   gas supply (pressure control) and under volume control;
2. the same dome under snow q per horizontal projection landed on the taut dome, q/p = 0 .. 1.2;
3. a flat-disc dome (pattern radius 1) clamped at r = 0.9: weight w/p = 0 .. 1.2, against the independent ODE of
   the fully wrinkled membrane (eqopt.membrane.theory.wrinkled_meridian), and the end of its smooth branch;
4. the 2-D string of the same meridian (length 2 R theta over the span 2 R sin theta) under
   Gravity(w) - Pressure(p) (eqopt.solve), with the paper's exact range of no smooth equilibrium;
5. convergence in N of every reported quantity for three states (eqopt.membrane.convergence).

Membrane theory of the taut spherical dome (radius R, polar angle phi, tension positive):
weight:  T1 = p R / 2 - w R / (1 + cos phi),   T2 = p R / 2 + w R (1 / (1 + cos phi) - cos phi);
snow:    T1 = p R / 2 - q R / 2,               T2 = p R / 2 - (q R / 2) cos 2 phi  (q per horizontal area).
Tension-only taut states therefore exist up to w/p = (1 + cos theta) / 2 = 0.75 (T1 vanishes at the rim
first) and q/p = 1 (T1 vanishes everywhere at once).  The inextensible taut dome is rigid: its shape does
not change at all until then.  Beyond, no fully taut equilibrium exists: without a floor the model finds
the dome inverted below its rim, wrinkled; on a floor it touches down on a ring (kinks where it leaves the
floor) and, from w/p ~ 1, lies flat and wrinkled on it.

Run:  PYTHONPATH=. python studies/inflated_dome.py      (writes studies/output/inflated_dome.{md,json,png}; ~1 min)
"""

from __future__ import annotations

import json
import math
import os
import sys
import time

import numpy as np

import eqopt.membrane as em
from eqopt.membrane import Control, Verdict, stability

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "output")
R, TH, P = 1.0, math.pi / 3, 1.0
RIM = R * math.sin(TH)
DISC_RIM = 0.9


def scan(make, values, N):
    """Continuation in the load: each solve starts from the previous shape (a cold retry if that fails)."""
    rows, prev = [], None
    for v in values:
        res = em.solve(make(v), N=N, guess=prev)
        if not res.ok and prev is not None:  # continuation lost: retry from the default start
            res = em.solve(make(v), N=N)
        prev = res
        taut = (not res.wrinkled[np.isfinite(res.T2)].any()) and not res.slack.any()
        st = stability(res) if res.ok else None
        rows.append(dict(v=float(v), status=res.status.value, taut=taut, V=res.volume, z_pole=float(res.z[0]),
                         grounded=int(res.on_ground.sum()), G=float(res.ground_force.sum()),
                         wrinkled=res.wrinkled_fraction, T1_min=float(np.nanmin(res.T1)), T1_rim=res.T1_ends()[1],
                         T2_min=float(np.nanmin(res.T2)), kinks=res.kinks.size,
                         stable=st.verdict.value if st else "-", res=res))
    return rows


def collapse(rows, key="T1_rim"):
    """Load at which the taut branch ends: zero of ``key`` extrapolated from the last two taut rows."""
    t = [r for r in rows if r["taut"] and r["status"] == "solved"]
    if len(t) < 2:
        return float("nan")
    a, b = t[-2], t[-1]
    return b["v"] + (b["v"] - a["v"]) * b[key] / (a[key] - b[key])


def cap(w=0.0, q=0.0, ground=None, p=P):
    return em.Membrane(em.Pattern.spherical_cap(R, TH), em.Pole(), em.Clamped(RIM, 0.0), pressure=p, weight=w,
                       snow=q, name="spherical dome", ground=ground)


def disc(w, p=P):
    return em.Membrane(em.Pattern.disc(1.0), em.Pole(), em.Clamped(DISC_RIM, 0.0), pressure=p, weight=w,
                       name="disc dome")


def volume_path(N, w=0.5):
    """The collapse traced under volume control: V from the taut volume down, continuation."""
    rows, prev = [], None
    # start just below the taut volume: at the taut volume itself the rigid dome balances any w/p <= 0.75 and the
    # pressure is not determined by the volume
    V0 = em.solve(cap(w=w), N=N).volume - 0.005
    for V in np.arange(V0, -0.451, -0.025):
        res = em.solve(cap(w=w), N=N, volume=float(V), guess=prev)
        if not res.ok and prev is not None:  # continuation lost: retry from the default start
            res = em.solve(cap(w=w), N=N, volume=float(V))
        prev = res
        sp, sv = stability(res, Control.PRESSURE), stability(res, Control.VOLUME)
        rows.append(dict(V=float(V), status=res.status.value, ratio=w / res.membrane.pressure, z_pole=float(res.z[0]),
                         wrinkled=res.wrinkled_fraction, kinks=res.kinks.size, slack=int(res.slack.sum()),
                         eigP=sp.smallest, P=sp.verdict.value, eigV=sv.smallest, Vst=sv.verdict.value))
    return rows


# ----------------------------------------------------------------------------------- the flat disc's ODE
def _disc_rim_radius(C0, w):
    """r at the rim of the fully wrinkled meridian with pole force C0 (the ODE of theory.wrinkled_meridian)."""
    from scipy.integrate import solve_ivp

    def rhs(s, y):
        r, z, th, C = y
        return [math.cos(th), math.sin(th), (-P * r + w * s * math.cos(th)) / C, w * s * math.sin(th)]

    sol = solve_ivp(rhs, (0.0, 1.0), [0.0, 0.0, 0.0, C0], rtol=1e-11, atol=1e-12, method="DOP853")
    return sol.y[0, -1] if sol.success and sol.y[3].min() > 0 else math.nan


def disc_fold():
    """The load w/p at which the smooth fully wrinkled branch of the clamped disc ends (a fold: the two pole
    forces that reach the rim merge; r_rim(C0) has a local minimum there equal to the rim radius)."""
    from scipy.optimize import brentq, minimize_scalar

    def rmin(w):
        return minimize_scalar(lambda c: _disc_rim_radius(c, w), bounds=(0.07, 0.14), method="bounded",
                               options={"xatol": 1e-10}).fun - DISC_RIM
    return brentq(rmin, 0.85, 0.90, xtol=1e-8)


def self_intersects(r, z) -> bool:
    """Whether the polyline (r, z) crosses itself (non-adjacent segments)."""
    p = np.column_stack([r, z])
    a, b = p[:-1], p[1:]
    for i in range(len(a)):
        for j in range(i + 2, len(a)):
            d1, d2 = b[i] - a[i], b[j] - a[j]
            den = d1[0] * d2[1] - d1[1] * d2[0]
            if den == 0:
                continue
            e = a[j] - a[i]
            t, u = (e[0] * d2[1] - e[1] * d2[0]) / den, (e[0] * d1[1] - e[1] * d1[0]) / den
            if 0 < t < 1 and 0 < u < 1:
                return True
    return False


def _fmt_conv(name, tab, Ns):
    out = [f"**{name}** (N = {', '.join(map(str, Ns))})", "",
           "| quantity | " + " | ".join(f"N = {n}" for n in Ns) + " | order | extrapolated | error estimate |",
           "|---|" + "---|" * (len(Ns) + 3)]
    for q, e in tab.items():
        vals = " | ".join(f"{v:.8g}" for v in e["values"])
        order = "exact" if e["order"] == math.inf else ("-" if not math.isfinite(e["order"]) else f"{e['order']:.3f}")
        ext = "-" if not math.isfinite(e["extrapolated"]) else f"{e['extrapolated']:.8g}"
        err = "-" if not math.isfinite(e["error"]) else f"{e['error']:.2g}"
        out.append(f"| {q} | {vals} | {order} | {ext} | {err} |")
    return out + [""]


def main(argv=()):
    t0 = time.perf_counter()
    summary = {}
    lines = ["# Inflated dome: weight and snow against pressure", "",
             "Generated by `studies/inflated_dome.py` (eqopt.membrane).  R = 1, p = 1, 60-degree spherical-gore "
             "dome clamped at its rim; flat-disc dome (a = 1) clamped at r = 0.9; the 2-D string of the same "
             "meridian.  Theory: see the script's docstring.  Every state below passed the independent balance "
             "check unless its status says otherwise; 'stability' is the reduced-Hessian test under a gas supply "
             "(pressure control).", ""]
    ws = np.round(np.arange(0.0, 1.201, 0.05), 3)

    # 1. weight, with the collapse load's convergence in N
    lines += ["## 1. Spherical dome under its weight (N = 80)", "",
              "| w/p | status | taut | T1 min | T1 at the rim (theory) | T2 min | wrinkled | z pole | volume | stability |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    weight = scan(lambda w: cap(w=w), ws, 80)
    for r in weight:
        th = P * R / 2 - r["v"] * R / (1 + math.cos(TH))
        rim = f"{r['T1_rim']:.5f} ({th:.5f})" if r["taut"] else f"{r['T1_rim']:.4f} (-)"
        lines.append(f"| {r['v']:.2f} | {r['status']} | {'yes' if r['taut'] else 'no'} | {r['T1_min']:.4f} | {rim} | "
                     f"{r['T2_min']:.4f} | {r['wrinkled']:.2f} | {r['z_pole']:.4f} | {r['V']:.4f} | {r['stable']} |")
    wc = {}
    for N in (40, 80, 160):
        rows = scan(lambda w: cap(w=w), np.round(np.arange(0.60, 0.801, 0.025), 4), N)
        wc[N] = (collapse(rows, "T1_rim"), collapse(rows, "T1_min"))
    e = [abs(wc[N][0] - 0.75) for N in (40, 80, 160)]
    summary["weight_collapse"] = {str(N): v[0] for N, v in wc.items()}
    lines += ["", "Collapse load (end of the taut branch: T1 -> 0 at the rim), theory w/p = (1 + cos 60)/2 = 0.75:", "",
              "| N | from T1 extrapolated to the rim | error | from the rim link's T1 (at its centroid) |",
              "|---|---|---|---|"]
    lines += [f"| {N} | {wc[N][0]:.7f} | {abs(wc[N][0] - 0.75):.2e} | {wc[N][1]:.5f} |" for N in wc]
    lines += ["", f"Ratios of the errors per doubling: {e[0] / e[1]:.2f}, {e[1] / e[2]:.2f} (O(1/N^2) with the "
              "extrapolated T1; the end link's own T1, read l/2 from the rim, converges O(1/N)).", ""]

    # 1b. the floor
    lines += ["### 1b. The same dome standing on a floor (ground z = 0; N = 80, and N = 40, 160 at w/p = 0.8)", "",
              "| w/p | status | taut | nodes on the floor | floor force [N] | wrinkled | kinks | z pole | volume | stability |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    floor = scan(lambda w: cap(w=w, ground=0.0), ws[ws >= 0.6], 80)
    for r in floor:
        lines.append(f"| {r['v']:.2f} | {r['status']} | {'yes' if r['taut'] else 'no'} | {r['grounded']} | {r['G']:.4f} | "
                     f"{r['wrinkled']:.2f} | {r['kinks']} | {r['z_pole']:.4f} | {r['V']:.4f} | {r['stable']} |")
    for N in (40, 160):
        res = em.solve(cap(w=0.8, ground=0.0), N=N)
        lines.append(f"| 0.80 (N = {N}, cold) | {res.status.value} | - | {int(res.on_ground.sum())} | "
                     f"{res.ground_force.sum():.4f} | {res.wrinkled_fraction:.2f} | {res.kinks.size} | {res.z[0]:.4f} | "
                     f"{res.volume:.4f} | {stability(res).verdict.value} |")
    lines += ["", "Past the collapse load the dome comes down on the floor next to its rim: a partly wrinkled state "
              "with a band on the floor and kinks where it leaves it, whose height differs between N and between "
              "starts (0.38 - 0.40 at w/p = 0.8): the meridian tension is ~0 there, so the energy is nearly flat "
              "and the solver picks one of many neighbouring minima.  From w/p ~ 1 the whole dome lies flat, "
              "wrinkled, on the floor.", ""]

    # 1c. volume control through the collapse
    paths = {N: volume_path(N) for N in (40, 80)}
    lines += ["### 1c. The collapse under volume control (w = 0.5, continuation in V from the taut volume)", "",
              "The load ratio w/p the volume takes, and the state's stability under a gas supply (P) and a sealed "
              "fill (V); N = 80, every other step:", "",
              "| V | status | w/p | z pole | wrinkled | kinks | slack links | eig (P) | P | eig (V) | V |",
              "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in paths[80][::2]:
        lines.append(f"| {r['V']:.3f} | {r['status']} | {r['ratio']:.4f} | {r['z_pole']:.4f} | {r['wrinkled']:.2f} | "
                     f"{r['kinks']} | {r['slack']} | {r['eigP']:.3g} | {r['P']} | {r['eigV']:.3g} | {r['Vst']} |")
    lines += [""]
    for N, rows in paths.items():
        good = [r for r in rows if r["status"] == "solved"]
        post = [r for r in good if r["wrinkled"] > 0 and r["z_pole"] > 0]          # folding in, still up
        inv = [r for r in good if r["z_pole"] < 0 and r["P"] == "stable"]           # hanging below the rim
        unst = [k for k, r in enumerate(rows) if r["P"] == "unstable" and r["status"] == "solved"]
        vst = sum(r["Vst"] == "stable" for r in rows)
        ok = sum(r["status"] == "solved" for r in rows)
        # the classical criterion under a gas supply: stable only where p grows with V, i.e. (w fixed) where the
        # ratio w/p grows as V falls along the path; compare with the reduced-Hessian verdicts
        falls = [k for k in range(1, len(rows) - 1) if rows[k + 1]["ratio"] < rows[k - 1]["ratio"]]
        agree = sum(k in falls for k in unst)
        summary[f"volume_path_N{N}"] = {"partly_wrinkled_ratio": [min(r["ratio"] for r in post), max(r["ratio"] for r in post)],
                                       "inverted_min_ratio": min(r["ratio"] for r in inv), "pressure_unstable": len(unst),
                                       "unstable_where_ratio_falls": agree}
        lines.append(f"* N = {N}: {ok}/{len(rows)} solved; the partly wrinkled (collapsing, pole still up) states take w/p in "
                     f"[{min(r['ratio'] for r in post):.3f}, {max(r['ratio'] for r in post):.3f}]; the fully wrinkled "
                     f"inverted dome (pole below the rim) is found stable under pressure control from w/p = "
                     f"{min(r['ratio'] for r in inv):.3f} on; {len(unst)} states are "
                     f"unstable under pressure control ({agree} of them where w/p falls as V falls, i.e. p rises as the "
                     f"volume drops), {vst}/{len(rows)} stable under volume control.")
    bands = {N: v["partly_wrinkled_ratio"] for N, v in ((40, summary["volume_path_N40"]), (80, summary["volume_path_N80"]))}
    lines += ["", "Reading: the taut dome (rigid) holds its shape up to w/p = 0.75; past it, at fixed volume, the "
              "dome folds in next to its rim and the fold travels inwards as the volume drops, at nearly the same "
              "load ratio (a band " + ", ".join(f"{b[1] - b[0]:.3f} wide at N = {N}" for N, b in bands.items())
              + ": no load reserve once the first wrinkle forms), until the whole dome hangs inverted.  Under a gas supply the collapse is therefore a snap at "
              "w/p = 0.75.  Back from the inverted side the fully wrinkled dome stays down to a lower ratio (a "
              "hysteresis; the lowest ratio found is not converged in N).  The states unstable under pressure "
              "control (small negative eigenvalues, see the table) line up only in part with the sign of the change "
              "of w/p between steps (the counts above): the discrete path steps between neighbouring states (the fold moving from one "
              "node to the next) rather than following one smooth branch, so the classical criterion (under a gas "
              "supply stable where p grows with V along a branch) cannot be read off it.  All are stable under "
              "volume control.", ""]

    # 2. snow landed on the taut dome
    qs = np.round(np.arange(0.0, 1.201, 0.1), 3)
    lines += ["## 2. Spherical dome under snow landed on the taut dome (N = 80)", "",
              "| q/p | status | taut | T1 min (theory) | T2 min | wrinkled | z pole | stability |", "|---|---|---|---|---|---|---|---|"]
    snow = scan(lambda q: cap(q=q), qs, 80)
    for r in snow:
        lines.append(f"| {r['v']:.2f} | {r['status']} | {'yes' if r['taut'] else 'no'} | {r['T1_min']:.4f} "
                     f"({P * R / 2 - r['v'] * R / 2:.4f}) | {r['T2_min']:.4f} | {r['wrinkled']:.2f} | {r['z_pole']:.4f} | "
                     f"{r['stable']} |")
    qc = {N: collapse(scan(lambda q: cap(q=q), (0.8, 0.9), N)) for N in (40, 80)}
    summary["snow_collapse"] = {str(N): v for N, v in qc.items()}
    lines += ["", "Collapse snow load (theory q/p = 1; T1 = p R/2 - q R/2 is uniform, so the extrapolation is exact "
              "up to IPOPT's tolerance): " + ", ".join(f"N = {N}: {v:.7f}" for N, v in qc.items()), ""]

    # 3. flat disc dome against the ODE
    fold = disc_fold()
    summary["disc_fold"] = fold
    loops = {}
    for w in (0.8, 0.85, 0.88):
        ode = em.theory.wrinkled_meridian(em.Pattern.disc(1.0), DISC_RIM, P, w)
        loops[w] = (math.degrees(ode["theta"].min()), self_intersects(ode["r"][::2], ode["z"][::2]))
    lines += ["## 3. Flat-disc dome clamped at r = 0.9 a: fully wrinkled at every load (N = 80)", "",
              "Against the independent ODE of the fully wrinkled membrane (T2 = 0: the meridian is a string of "
              "tension C = r T1 under p r and w R0; `theory.wrinkled_meridian`, largest pole force):", "",
              "| w/p | status | wrinkled | C min | z pole | ODE z pole | difference | volume | ODE volume | ODE: min slope angle | stability |",
              "|---|---|---|---|---|---|---|---|---|---|---|"]
    disc_rows = scan(disc, ws[::2], 80)
    dz = {}
    for r in disc_rows:
        try:
            ode = em.theory.wrinkled_meridian(em.Pattern.disc(1.0), DISC_RIM, P, r["v"])
            oz, oV = ode["pole_height"], ode["volume"]
            oth = f"{math.degrees(ode['theta'].min()):.0f} deg" + (" (loops)" if self_intersects(ode["r"], ode["z"]) else "")
        except ValueError:
            oz = oV = math.nan
            oth = "no solution"
        Cmin = float(np.min(r["res"].T)) / (2 * math.pi)
        dz[round(r["v"], 2)] = abs(r["z_pole"] - oz)
        lines.append(f"| {r['v']:.2f} | {r['status']} | {r['wrinkled']:.2f} | {Cmin:.4f} | {r['z_pole']:.5f} | {oz:.5f} | "
                     f"{r['z_pole'] - oz:.1e} | {r['V']:.5f} | {oV:.5f} | {oth} | {r['stable']} |")
    last = {}
    for N in (40, 80, 160):
        rows = scan(disc, np.round(np.arange(0.70, 0.9001, 0.01), 3), N)
        up = [r for r in rows if r["z_pole"] > 0.1]
        last[N] = up[-1]["v"] if up else math.nan
    summary["disc_last_up"] = {str(N): v for N, v in last.items()}
    lines += ["", f"The smooth fully wrinkled branch (ODE) ends at a fold at w/p = {fold:.5f} (two pole forces merge).  "
              "Before that its meridian turns past the vertical near the rim (min slope angle < -90 deg: a pocket "
              "hangs there); ODE at " + ", ".join(f"w/p = {w}: min slope {a:.0f} deg, "
                                                  f"{'crosses itself' if x else 'no self-crossing'}" for w, (a, x) in loops.items())
              + " (a self-crossing meridian is not a physical state; the model has no self-contact).  eqopt's "
              "continuation in steps of 0.01 keeps the dome up to w/p = "
              + ", ".join(f"{v:.2f} (N = {N})" for N, v in last.items())
              + " and then snaps to the hanging, inverted state; up to w/p = 0.6 eqopt and the ODE agree to O(1/N^2) "
              "(tests/test_membrane_stability.py at w/p = 0.3); the difference grows where the meridian turns past "
              f"the vertical ({dz[0.7]:.1e} at 0.7, {dz[0.8]:.1e} at 0.8 in the pole height at N = 80).", ""]

    # 4. the 2-D string of the same meridian
    import eqopt
    from eqopt import Gravity, Pressure, Scene
    from eqopt.theory.ranges import nonsmooth_range
    L, span = 2 * R * TH, 2 * RIM
    rng = nonsmooth_range("p", L / span, exact=True)
    lines += ["## 4. The 2-D string of the same meridian (eqopt.solve, N = 80)", "",
              f"Length {L:.5f} over the span {span:.5f} (L/x0 = {L / span:.5f}); the paper's exact range without a "
              f"smooth equilibrium: {rng}, i.e. w/p in [{1 / rng.upper:.4f}, {1 / rng.lower:.4f}].", "",
              "| w/p | status | regime | T min | T max | apex height |", "|---|---|---|---|---|---|"]
    for w in ws[::2]:
        load = Gravity(w) - Pressure(P) if w > 0 else -Pressure(P)
        s = eqopt.solve(Scene(L, (span, 0.0), load, segments=80))
        reg = getattr(s, "regime", None)
        lines.append(f"| {w:.2f} | {s.status.value} | {getattr(reg, 'value', reg)} | {float(np.min(s.tension)):.4f} | "
                     f"{float(np.max(s.tension)):.4f} | {float(np.max(s.nodes[:, 1])):.4f} |")
    lines += ["", "Reading: the string arch has twice the membrane's meridian tension at w = 0 (T = p R against "
              "T1 = p R / 2, the hoops carry the other half), adapts its shape as w grows (the apex drops) and "
              f"stays smooth up to w/p = {1 / rng.upper:.3f}; the taut membrane dome cannot change shape at all (its "
              "circles and meridians are both taut and inextensible) until T1 reaches zero at the rim at w/p = 0.75 "
              "- earlier than its string - then it collapses at once to a wrinkled state (inverted without a "
              "floor, touched down with one).  The flat-disc dome, whose hoops never carry anything, behaves like "
              "its meridian string under the load r (p - w R0/r ...): it adapts its shape and ends at a fold.", ""]

    # 5. convergence in N of every reported quantity
    lines += ["## 5. Convergence in N of every reported quantity (`eqopt.membrane.convergence`)", ""]
    conv = {}
    for name, m, Ns in (("taut dome, w = 0.3 p, snow 0.1 p", cap(w=0.3, q=0.1), (40, 80, 160)),
                        ("flat-disc dome, w = 0.5 p", disc(0.5), (40, 80, 160)),
                        ("inverted dome, w = 1.0 p (no floor)", cap(w=1.0), (40, 80, 160))):
        tab = em.convergence(m, Ns)
        conv[name] = {q: {k: v for k, v in e.items() if k != "status"} for q, e in tab.items()}
        lines += _fmt_conv(name, tab, Ns)
    lines += ["'exact': the same on all three levels (the taut dome is rigid: its shape is the pattern's, whatever "
              "N).  Fields are read at fixed material points (`convergence.field_at`: s = 0, L/2, L, interpolated "
              "or extrapolated from the link centroids / nodes), so their orders are those of the model, ~2; "
              "'-': no order (a count, a residual at round-off, or a value at round-off such as T2 of a "
              "wrinkled state or C at a pole).", "", f"Run time {time.perf_counter() - t0:.1f} s."]

    os.makedirs(OUT, exist_ok=True)
    with open(os.path.join(OUT, "inflated_dome.md"), "w") as fh:
        fh.write("\n".join(lines) + "\n")
    summary["convergence"] = conv
    with open(os.path.join(OUT, "inflated_dome.json"), "w") as fh:
        json.dump(_clean(summary), fh, indent=1, allow_nan=False)
    _figure(weight, snow, disc_rows, floor, paths)
    print("\n".join(lines))


def _clean(x):
    """JSON-safe: non-finite floats -> None (an 'exact' order is inf), numpy scalars -> Python."""
    if isinstance(x, dict):
        return {str(k): _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if isinstance(x, (float, np.floating)):
        return float(x) if math.isfinite(x) else None
    if isinstance(x, np.integer):
        return int(x)
    return x


def _figure(weight, snow, disc_rows, floor, paths):
    from eqopt.membrane.plot import _new
    fig = _new(16.0, 8.5)
    ax = fig.add_subplot(2, 3, 1)
    for r in weight[::4]:
        res = r["res"]
        ax.plot(res.r, res.z, "-", lw=1, label=f"w/p = {r['v']:.2f}")
        ax.plot(res.r[res.wrinkled], res.z[res.wrinkled], ".", ms=2, color="r")
    ax.set_aspect("equal")
    ax.set_title("spherical dome under weight (red: wrinkled)", fontsize=9)
    ax.legend(fontsize=6)
    ax = fig.add_subplot(2, 3, 2)
    ax.plot([r["v"] for r in weight], [r["T1_rim"] for r in weight], "o-", ms=3, label="T1 at the rim, weight")
    ax.plot([r["v"] for r in snow], [r["T1_min"] for r in snow], "s-", ms=3, label="min T1, snow")
    x = np.linspace(0, 1.2, 50)
    ax.plot(x, P * R / 2 - x * R / (1 + math.cos(TH)), "k--", lw=0.7, label="taut theory (weight)")
    ax.plot(x, P * R / 2 - x * R / 2, "k:", lw=0.7, label="taut theory (snow)")
    ax.axhline(0, color="0.6", lw=0.5)
    ax.set_xlabel("load / p")
    ax.set_ylabel("T1 [p R]")
    ax.set_title("meridian resultant: collapse at 0.75 (weight), 1 (snow)", fontsize=9)
    ax.legend(fontsize=6)
    ax.grid(alpha=0.3)
    ax = fig.add_subplot(2, 3, 3)
    for r in floor[3::2]:
        res = r["res"]
        ax.plot(res.r, res.z, "-", lw=1, label=f"w/p = {r['v']:.2f}")
        ax.plot(res.r[res.on_ground], res.z[res.on_ground], "k.", ms=3)
        if res.kinks.size:
            ax.plot(res.r[res.kinks], res.z[res.kinks], "r^", ms=5)
    ax.axhline(0.0, color="0.5", lw=0.8)
    ax.set_aspect("equal")
    ax.set_title("on a floor (black: on it, red: kinks)", fontsize=9)
    ax.legend(fontsize=6)
    ax = fig.add_subplot(2, 3, 4)
    for r in [r for r in disc_rows if round(r["v"], 2) in (0.0, 0.4, 0.6, 0.8)]:
        ax.plot(r["res"].r, r["res"].z, "-", lw=1, label=f"w/p = {r['v']:.2f}")
        try:
            ode = em.theory.wrinkled_meridian(em.Pattern.disc(1.0), DISC_RIM, P, r["v"])
            ax.plot(ode["r"], ode["z"], "k--", lw=0.6)
        except ValueError:
            pass
    ax.set_aspect("equal")
    ax.set_title("flat-disc dome (fully wrinkled); dashed: ODE", fontsize=9)
    ax.legend(fontsize=6)
    ax = fig.add_subplot(2, 3, 5)
    for N, rows in paths.items():
        V = np.array([r["V"] for r in rows])
        q = np.array([r["ratio"] for r in rows])
        un = np.array([r["P"] == "unstable" for r in rows])
        ax.plot(V, q, "-", lw=0.8, label=f"N = {N}")
        ax.plot(V[un], q[un], "rx", ms=5)
    ax.axhline(0.75, color="k", lw=0.5, ls="--")
    ax.set_xlabel("enclosed volume V")
    ax.set_ylabel("w / p")
    ax.set_title("collapse under volume control (x: unstable under pressure)", fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    ax = fig.add_subplot(2, 3, 6, projection="3d")
    res = paths and em.solve(cap(w=0.5), N=80, volume=0.3)
    th = np.linspace(0, 2 * np.pi, 40)
    Rm, TT = np.meshgrid(res.r, th)
    Z = np.meshgrid(res.z, th)[0]
    import matplotlib.cm as cm
    col = np.where(np.meshgrid(res.wrinkled, th)[0], 0.85, 0.35)
    ax.plot_surface(Rm * np.cos(TT), Rm * np.sin(TT), Z, facecolors=cm.coolwarm(col), linewidth=0, shade=True)
    ax.set_box_aspect((1, 1, 0.45))
    ax.set_axis_off()
    ax.set_title("collapsing dome, V = 0.3 (red: wrinkled)", fontsize=9)
    fig.tight_layout()
    fig.savefig(os.path.join(OUT, "inflated_dome.png"))


if __name__ == "__main__":
    main(sys.argv[1:])
