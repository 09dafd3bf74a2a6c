"""The g - p and g - w bifurcation diagrams by pseudo-arclength continuation (eqopt.continuation.trace).

For L/x0 = 1.5 (and 1.1, 2.0) at N = 100, every branch the trace can follow:

g - p  the sagging branch traced up from p/g = 0 (through its end near p/g = 1, where the discrete states
       keep near-zero tension), the arch traced down from above L/x0 (to the wedge at p/g = L/x0, where
       the apex tension goes to 0), and the degenerate family inside (1, L/x0) traced from the state
       ``eqopt.solve`` returns there (a family at ONE parameter value: the trace slides along it);
g - w  the hanging catenary traced up from w/g = 0 into the kinked V (two links at the kink go slack at
       w/g ~ 1 and the branch continues with them slack, through and beyond cosh z, to the fold of the
       kinked family and back), and the inverted catenary traced down from above cosh z (to where its
       supports go slack; beyond, the trace turns at corners among near-tensionless states).
Self-contact is on (the scene default): the trace treats contacts as active-set events.

Compared with a sweep's regimes (N = 100, up, L/x0 = 1.5), the exact ranges of eqopt.theory.ranges,
the limiting shapes of Section 3 (flat rectangle, wedge; hanging / inverted catenary), and the
continuum kinked V of two catenary arcs (one scipy root per w/g, tests/reference_pairs.py, independent
of eqopt).  The ends of the branches are measured against N = 50 ... 400.

Writes studies/output/trace/: pair_diagrams.png (L/x0 = 1.5, both pairs), pair_diagrams_L1.1.png,
pair_diagrams_L2.png, pair_diagrams.md (tables and reading).

Run:  python studies/pair_diagrams.py [--quick]   (sets OPENBLAS_NUM_THREADS=1 unless set)
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import math  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

import eqopt  # noqa: E402
from eqopt.continuation import scene_at, sweep, trace  # noqa: E402
from eqopt.continuation.events import CORNER  # noqa: E402
from eqopt.plot import _finish, new_figure  # noqa: E402
from eqopt.plot_trace import trace_diagram  # noqa: E402
from eqopt.theory.ranges import catenary_parameter, nonsmooth_range  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from reference_pairs import catenary_depth, kinked_v, kinked_v_fold, wedge_rise  # noqa: E402  (continuum references)

OUT = Path(__file__).resolve().parent / "output" / "trace"
QUICK = "--quick" in sys.argv
N_DIAGRAM = 100
NS = (50, 100) if QUICK else (50, 100, 200, 400)
TRACE = dict(ds=0.05, ds_max=0.15)
#: p/g values inside (1, L/x0) tried for a discrete degenerate g - p state to trace (the first that solve
#: returns as degenerate; 1.2 is one at N = 50 and 100 for L/x0 = 1.5, docs/regimes.md)
DEGENERATE_TRIES = {1.5: (1.2,), 1.1: (1.05, 1.02, 1.08), 2.0: (1.2, 1.5, 1.8)}


def string(ell, N):
    """Gravity only over a level span x0 = 1 (the trace sets the p or w ratio)."""
    return eqopt.Scene(ell, (1.0, 0.0), eqopt.Load(g=1.0), segments=N)


# ---------------------------------------------------------------------------------------------------------
def branches(ell, N, stability=True):
    """The traced branches of both pairs at one length ratio: {pair: [(label, TraceResult)]}."""
    z = catenary_parameter(ell)
    p_top, w_top = max(3.0, ell + 1.5), math.cosh(z) + 1.5
    out = {"p": [], "w": []}
    kw = dict(TRACE, stability=stability)
    out["p"].append(("sagging, traced up from p/g = 0", trace(string(ell, N), "p", 0.0, p_top, max_points=120, **kw)))
    out["p"].append((f"arch, traced down from p/g = {p_top:g}", trace(string(ell, N), "p", p_top, 1.0, max_points=120,
                                                                       **kw)))
    for mid in DEGENERATE_TRIES[ell]:   # the discrete family exists only where the link counts fit
        eq = eqopt.solve(scene_at(string(ell, N), "p", mid))
        if eq.success and eq.regime.value == "degenerate":
            break
    if eq.success and eq.regime.value == "degenerate":
        # solve's state there may be the constructed zero-tension chain with two slack links, whose family at
        # fixed p/g has more than one dimension (no unique tangent): then start from the strands + downward V
        # of legs at +-theta_p (eqopt.families), which the trace's corrector converges onto the family
        from eqopt.families import candidate_starts
        legs = [c.nodes for c in candidate_starts(scene_at(string(ell, N), "p", mid)) if "downward V" in c.name]
        for label, start in ((f"solve's {eq.regime.value} state", eq), ("strands + downward V of legs", *legs[:1])):
            try:
                fam = trace(string(ell, N), "p", mid, ell, initial=start, max_points=25, **kw)
                out["p"].append((f"{label} at p/g = {mid:g}, traced", fam))
                break
            except (RuntimeError, ValueError) as exc:
                out.setdefault("notes", []).append(f"g - p, L/x0 = {ell}: the {label} at p/g = {mid} "
                                                   f"cannot start a trace: {exc}")
    else:
        out.setdefault("notes", []).append(f"g - p, L/x0 = {ell}: solve at p/g = {mid} gives {eq.status.value} / "
                                           f"{eq.regime.value if eq.success else '-'}: no family to trace there")
    out["w"].append(("hanging catenary, then kinked V, traced up from w/g = 0",
                     trace(string(ell, N), "w", 0.0, w_top, max_points=150, **kw)))
    out["w"].append((f"inverted catenary, traced down from w/g = {w_top:.3g}",
                     trace(string(ell, N), "w", w_top, 1.0, max_points=60, **kw)))
    return out


def sweep_markers(ell, N):
    """A sweep up each pair's ratio (N, L/x0): points per regime as markers, and the table rows."""
    z = catenary_parameter(ell)
    grids = {"p": np.round(np.linspace(0.0, max(3.0, ell + 1.5), 16 if not QUICK else 7), 6),
             "w": np.round(np.linspace(0.0, math.cosh(z) + 1.0, 18 if not QUICK else 7), 6)}
    marks, rows = {}, []
    styles = {"smooth": dict(marker="o", color="tab:cyan"), "kinked": dict(marker="D", color="tab:orange"),
              "degenerate": dict(marker="s", color="tab:olive"), "self_contact": dict(marker="P", color="tab:pink")}
    for kind, vals in grids.items():
        t0 = time.perf_counter()
        sw = sweep(string(ell, N), kind, vals, directions="up", progress=False)
        el = time.perf_counter() - t0
        by = {}
        for p in sw.points:
            r = p.record
            rows.append((kind, r.value, r.status, r.regime, r.sag, r.rise, r.min_tension))
            if p.ok:
                by.setdefault(r.regime, ([], []))
                by[r.regime][0].append(r.value)
                by[r.regime][1].append(r.rise - r.sag)
        marks[kind] = ([(v, y, dict(ms=5, mfc="none", **styles.get(reg, dict(marker="x", color="k"))),
                         f"sweep (up): {reg}") for reg, (v, y) in by.items()], el, len(sw))
    return marks, rows


def draw(ell, br, path, marks=None):
    fig = new_figure(13.0, 7.6)
    fig.subplots_adjust(left=0.06, right=0.98, top=0.95, bottom=0.3, wspace=0.18)
    z = catenary_parameter(ell)
    for k, kind in enumerate(("p", "w")):
        ax = fig.add_subplot(1, 2, k + 1)
        trs = [t for _, t in br[kind]]
        rng = nonsmooth_range(kind, ell, exact=True)
        ax.axvspan(rng.lower, rng.upper, color="0.92", zorder=0,
                   label=f"exact range without smooth states [{rng.lower:.3g}, {rng.upper:.3g}]")
        if kind == "p":
            ax.plot([1.0], [-(ell - 1.0) / 2.0], "kx", ms=9, mew=2, zorder=7, label="limit: flat rectangle (p/g = 1)")
            ax.plot([ell], [wedge_rise(ell)], "k+", ms=11, mew=2, zorder=7,
                    label="limit: wedge (p/g = L/x0)")
        else:
            d = catenary_depth(ell)
            top = max(t.points[-1].value for t in trs)
            ax.plot([0, 1], [-d, -d], "k:", lw=1, label="continuum hanging catenary (w/g < 1)")
            ax.plot([math.cosh(z), top], [d, d], "k:", lw=1)
            wf = kinked_v_fold(ell)
            near = wf - np.geomspace(1e-3, 1e-8, 25)    # the fold: a square-root turn
            ws = np.concatenate([1.0 + np.geomspace(1e-6, 0.05, 40), np.linspace(1.05, wf - 1e-3, 150)[1:], near])
            kv = np.array([kinked_v(ell, w) for w in ws])
            ws2 = np.concatenate([np.linspace(math.cosh(z) + 1e-9, wf - 1e-3, 100), near])
            kv2 = np.array([kinked_v(ell, w, upper=True) for w in ws2])
            height = np.concatenate([kv[:, 1] - kv[:, 0], (kv2[:, 1] - kv2[:, 0])[::-1]])
            ax.plot(np.concatenate([ws, ws2[::-1]]), height,
                    "k-.", lw=1, label=f"continuum kinked V (two catenary arcs; fold {wf:.4f})")
        extra = marks[kind][0] if marks else None
        trace_diagram(trs, None, ax=ax, labels=[lab for lab, _ in br[kind]], markers=extra,
                      title=f"g - {kind}, L/x0 = {ell}, N = {N_DIAGRAM}")
        ax.legend(fontsize=6, loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=2)   # below the axes
        if kind == "p":
            zoom_p1(ax, br["p"][0][1])
    return _finish(fig, path)


def zoom_p1(ax, tr):
    """Inset: the sagging g - p branch's end near p/g = 1 (its near-zero-tension kinked states)."""
    rows = [p.row for p in tr.points if p.value > 0.995]
    if len(rows) < 2:
        return
    ins = ax.inset_axes([0.09, 0.5, 0.36, 0.36])
    x = np.array([r.value for r in rows])
    y = np.array([r.rise - r.sag for r in rows])
    st = [r.stability for r in rows]
    for k in range(len(rows) - 1):
        ins.plot(x[k:k + 2], y[k:k + 2], "-" if st[k] == "stable" else "--", color="tab:blue", lw=1.2)
    for sp in tr.special:
        if sp.value > 0.995:
            ins.plot([sp.value], [sp.rise - sp.sag], {"fold": "o", "branch point": "s"}.get(sp.kind, "^"),
                     ms=4, mfc="tab:blue" if sp.kind != "event" else "none", mec="k")
    ins.axvline(1.0, color="k", lw=0.6, ls=":")
    ins.set_title("zoom: near p/g = 1 (kinked, T ~ 1e-3)", fontsize=6)
    ins.tick_params(labelsize=5)
    ins.grid(alpha=0.3)


def describe(tr):
    sps = "; ".join(f"{s.kind} {s.value:.6f}" + (f" ({s.detail.replace(CORNER, ': corner')})" if s.kind == "event"
                                                  else "") for s in tr.special[:6])
    sps += f"; ... ({len(tr.special)} in all)" if len(tr.special) > 6 else ""
    first_unstable = next((p.value for p in tr.points if p.row.stability != "stable"), None)
    return sps or "-", first_unstable


def main():
    OUT.mkdir(parents=True, exist_ok=True)
    t_all = time.perf_counter()
    md = ["# The g - p and g - w diagrams by pseudo-arclength continuation", "",
          f"Gravity g = 1 against a bridge load p or a Newtonian wind w (upwards), x0 = 1, y0 = 0, self-contact on "
          "(the scene default; the trace handles it as events), "
          f"N = {N_DIAGRAM} unless stated. Machine: {platform.machine()}, {os.cpu_count()} cores (shared), "
          f"Python {platform.python_version()}. Stability: eigenvalues of the reduced force Jacobian (unit masses, "
          "undamped): stable iff all real and positive; `unstable` with 0 negative eigenvalues is flutter "
          "(a complex pair).", ""]
    for ell in ((1.5,) if QUICK else (1.5, 1.1, 2.0)):
        z = catenary_parameter(ell)
        t0 = time.perf_counter()
        br = branches(ell, N_DIAGRAM)
        el = time.perf_counter() - t0
        marks = None
        if ell == 1.5:
            marks, rows = sweep_markers(ell, N_DIAGRAM)
        name = "pair_diagrams.png" if ell == 1.5 else f"pair_diagrams_L{ell:g}.png"
        draw(ell, br, OUT / name, marks)
        md += [f"## L/x0 = {ell} (traces {el:.1f} s)", "",
               f"Exact ranges without smooth states: g - p [1, {ell:g}] (Corollary 1), g - w [1, cosh z = "
               f"{math.cosh(z):.6f}] (sinh z / z = L/x0). Figure: `{name}`.", "",
               "| pair | branch | points | special points (kind value) | first non-stable point | end of the trace |",
               "|---|---|---|---|---|---|"]
        for kind in ("p", "w"):
            for label, tr in br[kind]:
                sps, fu = describe(tr)
                md.append(f"| g - {kind} | {label} | {len(tr)} | {sps} | {'-' if fu is None else f'{fu:.6f}'} | "
                          f"{tr.status}: {tr.message} at {kind}/g = {tr.points[-1].value:.6f} "
                          f"(min tension {tr.points[-1].row.min_tension:.2e}) |")
        for note in br.get("notes", []):
            md.append(f"\nNote: {note}")
        fam = [t for lab, t in br["p"] if lab.startswith("solve's")]
        if fam:
            v = fam[0].column("value")
            sag = fam[0].column("sag")
            md += ["", f"Degenerate g - p state at p/g = {v[0]:g}: the traced curve keeps p/g within "
                       f"{np.ptp(v):.1e} of it over {len(v)} points while the sag moves over [{sag.min():.4f}, "
                       f"{sag.max():.4f}] (the V slides, trading strand lengths): it follows the family at one "
                       f"parameter value (its active-set events: {len(fam[0].events)}). Folds and branch points "
                       "located "
                       f"on it: {len(fam[0].folds) + len(fam[0].branch_points)} (the tangent's parameter component is "
                       "round-off there, ~1e-13, and the trace locates none where it is below FAMILY_TANGENT_FLOOR; "
                       "before that guard it reported 'folds' at 1.2 every few points)."]
        kink = [t for lab, t in br["w"] if lab.startswith("hanging")][0]
        cmp_ = []
        for w in sorted({1.25, ell, 2.0, 2.5, 3.0}):
            pts = [p for p in kink.points if p.row.active_links < N_DIAGRAM and
                   (not kink.folds or p.row.arclength < kink.folds[0].arclength)]   # the lower half, to its fold
            if not pts or not pts[0].value <= w <= pts[-1].value:
                continue
            vals = np.array([p.value for p in pts])
            sag_t = float(np.interp(w, vals, [p.row.sag for p in pts]))
            cmp_.append(f"w/g = {w:g}: traced sag {sag_t:.4f}, continuum {kinked_v(ell, w)[0]:.4f}")
        md += ["", "Kinked V (traced lower half, interpolated in w/g) against the continuum kinked V: " +
               ("; ".join(cmp_) or "not reached") + "."]
        after = [sp for sp in kink.events if kink.folds and sp.arclength > kink.folds[0].arclength]
        if after:
            e = after[0]
            md += ["", f"The kinked V's fold: traced {kink.folds[0].value:.6f}, continuum {kinked_v_fold(ell):.6f}. "
                       "Beyond "
                       f"it the branch returns to w/g = {e.value:.6f} ({e.detail.replace(CORNER, ': a corner')}), rise "
                       f"{e.rise:.4f}, sag {e.sag:.4f}: the continuum's upper half ends at w/g = cosh z = "
                       f"{math.cosh(z):.6f} as two "
                       f"half-size inverted catenaries side by side, rise {catenary_depth(ell) / 2:.4f}, tensionless at "
                       "the supports and at the kink - where the inverted catenary also ends (supports tensionless)."]
        md.append("")
        if marks:
            md += [f"Sweep up (N = {N_DIAGRAM}, L/x0 = {ell}; {marks['p'][2]} g - p points in {marks['p'][1]:.1f} s, "
                   f"{marks['w'][2]} g - w points in {marks['w'][1]:.1f} s):", "",
                   "| pair | value | status | regime | sag | rise | min tension |", "|---|---|---|---|---|---|---|"]
            md += [f"| g - {k} | {v:g} | {st} | {reg} | {s:.4f} | {r:.4f} | {t:.2e} |"
                   for k, v, st, reg, s, r, t in rows]
            md.append("")

    # ---- the ends of the branches against N ----
    ell = 1.5
    z = catenary_parameter(ell)
    md += ["## Where the branches end, against N (L/x0 = 1.5, no stability)", "",
           f"Continuum: w/g = 1, cosh z = {math.cosh(z):.6f}, kinked V fold {kinked_v_fold(ell):.6f} "
           "(tests/reference_pairs.py), p/g = L/x0 = 1.5.", "",
           "| N | hanging catenary: first slack link at w/g | - 1 | inverted catenary: end links slack at w/g | "
           "cosh z - it | kinked V fold w/g | - continuum | arch: first special point at p/g | - L/x0 | "
           "min tension before it | "
           "sagging g - p: first special point | time [s] |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    wf = kinked_v_fold(ell)
    for N in NS:
        t0 = time.perf_counter()
        up = trace(string(ell, N), "w", 0.0, 4.0, max_points=200, stability=False, max_folds=1, **TRACE)
        down = trace(string(ell, N), "w", math.cosh(z) + 1.5, 1.0, max_points=200, stability=False, **TRACE)
        arch = trace(string(ell, N), "p", 3.0, 1.0, max_points=200, stability=False, **TRACE)
        sag = trace(string(ell, N), "p", 0.0, 3.0, max_points=60, stability=False, **TRACE)
        e_up = next((s.value for s in up.events), math.nan)
        e_dn = next((s.value for s in down.events), math.nan)
        a_sp = arch.special[0] if arch.special else None   # the smooth arch's end: its first special point
        a_end = (a_sp.value if a_sp else arch.points[-1].value,
                 min(p.row.min_tension for p in arch.points if a_sp is None or p.row.arclength < a_sp.arclength))
        f_up = up.folds[0].value if up.folds else math.nan
        s1 = sag.special[0] if sag.special else None
        md.append(f"| {N} | {e_up:.8f} | {e_up - 1:.2e} | {e_dn:.6f} | {math.cosh(z) - e_dn:.2e} | "
                  f"{f_up:.6f} ({up.status}) | {f_up - wf:+.2e} | "
                  f"{a_end[0]:.8f} ({a_sp.kind if a_sp else arch.status}) | {a_end[0] - ell:+.1e} | {a_end[1]:.1e} | "
                  f"{'-' if s1 is None else f'{s1.kind} {s1.value:.6f}'} | {time.perf_counter() - t0:.1f} |")
    md += ["", "How to read the figures: y = rise - sag (the height of the string above its chord; negative: "
           "hanging). Solid: stable, dashed: unstable (flutter counts), grey: fails the independent check; "
           "F fold, B branch point, E active-set event (a link goes slack), labels of nearby points merged "
           "(kinds with counts, value range). Grey band: the exact range without smooth states. Black marks "
           "and dotted / dash-dotted lines: the continuum (limiting shapes; catenaries; the kinked V of two "
           "catenary arcs with both halves of its family). Open markers: a sweep's points by regime.", "",
           f"Total {time.perf_counter() - t_all:.0f} s.", ""]
    (OUT / "pair_diagrams.md").write_text("\n".join(md) + "\n")
    print("\n".join(md))


if __name__ == "__main__":
    main()
