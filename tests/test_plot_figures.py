"""Figures a user gets must be readable without the code (issue 12, 'Figures').  These tests inspect the
matplotlib objects (artists, labels, patches), not pixels: each checks one complaint of the issue."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.collections import QuadMesh
from matplotlib.patches import Circle

from eqopt import Disk, Gravity, Ground, Scene, builtin_scene, plot, solve
from eqopt.io import PointRecord
from eqopt.continuation.sweeps import SweepPoint, SweepResult


def _synthetic_sweep() -> SweepResult:
    """A small up-down g - h sweep with one jump per direction and two regimes (no solving: the figure
    code only reads records and shapes; the shapes are circular-ish arcs of the right length)."""
    scene = builtin_scene("tent").replace(segments=10)
    vals = [0.0, 0.5, 1.0, 1.5]
    plan = [(v, "up") for v in vals] + [(v, "down") for v in reversed(vals[:-1])]
    pts = []
    for k, (v, d) in enumerate(plan):
        sign = -1.0 if (d == "up" or v < 1.0) and v < 1.5 else 1.0
        t = np.linspace(0, np.pi, 11)
        nodes = np.c_[0.5 - 0.5 * np.cos(t), sign * 0.5 * np.sin(t)]
        rec = PointRecord(index=k, parameter="h", value=v, direction=d, status="solved",
                          regime="self_contact" if 0.5 < v < 1.5 else "smooth", sag=0.5 if sign < 0 else 0.0,
                          rise=0.0 if sign < 0 else 0.5, min_tension=0.1, max_tension=0.5, kinks=0,
                          contacts=0, obstacle_contacts=0, energy=-v, solve_time=0.0, iterations=1, substeps=1,
                          branch_jump=(d, v) in (("up", 1.5), ("down", 0.5)), events="", shape_change=0.0,
                          method="nlp")
        pts.append(SweepPoint(rec, nodes, np.full(10, 0.3)))
    return SweepResult(scene=scene, parameter="h", values=tuple(vals), directions="up-down", method="nlp",
                       points=tuple(pts))


def test_bifurcation_readable():
    fig = plot.bifurcation(_synthetic_sweep())
    ax0, ax1, ax2, ax3 = fig.axes[:4]
    # every data series in the slope panel has a legend entry (no unlabelled mirrored series)
    labelled = {h.get_label() for h in ax0.get_legend().legend_handles}
    for line in ax0.get_lines():
        if len(line.get_xdata()) > 2 and line.get_linestyle() != "None" or line.get_marker() == "o":
            assert line.get_label() in labelled, line.get_label()
    # up drawn above down, so the up markers are not hidden
    up = [ln for ln in ax1.get_lines() if ln.get_label().endswith(" up")][0]
    down = [ln for ln in ax1.get_lines() if ln.get_label().endswith(" down")][0]
    assert up.get_zorder() > down.get_zorder()
    # the two jump markers differ in shape and colour
    jumps = [ln for ln in ax1.get_lines() if "branch jump" in ln.get_label()]
    assert len(jumps) == 2 and jumps[0].get_marker() != jumps[1].get_marker()
    assert jumps[0].get_color() != jumps[1].get_color()
    # branches marked by regime: one bar per point in the regime strip (one collection per branch),
    # coloured by regime, with a legend
    strips = [c for c in ax3.collections if len(c.get_paths())]
    assert sum(len(c.get_paths()) for c in strips) == 8  # 4 up (with the turning point in both), 4 down
    assert len({tuple(f) for c in strips for f in c.get_facecolor()}) == 2
    assert {t.get_text() for t in ax3.get_legend().get_texts()} == {"smooth", "self_contact"}
    # units on the axes
    assert "x_0" in ax1.get_ylabel() and "g x_0" in ax2.get_ylabel() and "rad" in ax0.get_ylabel()


def test_phase_portrait_says_which_states_are_drawn():
    fig = plot.phase_portrait(_synthetic_sweep())
    texts = [t.get_text() for t in fig.axes[0].texts]
    assert any("of the 4 solved up-branch states" in t for t in texts), texts


def test_solution_draws_obstacles_and_magnifies_contact(tmp_path):
    scene = Scene(1.5, (1, 0), Gravity(1), segments=30, ground=Ground(-0.5, 0.2),
                  obstacles=[Disk((0.5, -0.3), 0.12)])
    eq = solve(scene)
    fig = plot.solution(eq)
    ax0 = fig.axes[0]
    assert any(isinstance(p, Circle) and np.isclose(p.radius, 0.12) for p in ax0.patches)
    assert any(ln.get_label() == "ground" for ln in ax0.get_lines())
    tent = solve(builtin_scene("tent"))
    assert tent.contacts  # the double strand
    fig = plot.solution(tent)
    insets = [a for a in fig.axes[0].child_axes if a.get_title() == "zoom: self-contact"]
    assert insets and np.ptp(insets[0].get_xlim()) < 0.3 * np.ptp(fig.axes[0].get_xlim())


def test_regime_map_draws_strips_only_where_computed():
    from eqopt.continuation.grids import GridResult
    scene = builtin_scene("tent").replace(segments=10)
    vals = (0.0, 0.5, 1.0)
    lines = []
    for L in (1.1, 1.5, 2.0):
        lines.append(tuple(PointRecord(index=k, parameter="h", value=v, direction="up", status="solved",
                                       regime="smooth", sag=0.5, rise=0.0, min_tension=0.1, max_tension=0.5,
                                       kinks=0, contacts=0, obstacle_contacts=0, energy=0.0, solve_time=0.0,
                                       iterations=1, substeps=1, branch_jump=False, events="",
                                       shape_change=0.0, method="nlp") for k, v in enumerate(vals)))
    res = GridResult(scene=scene, parameter="h", values=vals, lengths=(1.1, 1.5, 2.0), directions="up",
                     lines=tuple(lines), ranges=tuple({"corollary": None, "exact": None} for _ in range(3)))
    fig = plot.regime_map(res)
    ax = fig.axes[0]
    meshes = [c for c in ax.collections if isinstance(c, QuadMesh)]
    assert len(meshes) == 3
    for m, L in zip(meshes, (1.1, 1.5, 2.0)):
        ys = m.get_coordinates()[:, :, 1]
        assert ys.min() < L < ys.max() and ys.max() - ys.min() < 0.5 * 0.4  # a thin strip, not a block
    assert list(ax.get_yticks()) == pytest.approx([1.1, 1.5, 2.0])


def test_bifurcation_breaks_its_lines_at_gaps_and_draws_only_the_strips_it_has():
    """A one-way sweep of g - p with a point without equilibrium (p/g = 1.1 at N = 40, inside Corollary 1's
    range): the lines of the diagram break there (NaN between the solved points: before, a line was drawn
    across the gap as if the branch went on) and the regime strip has one row, not an empty 'down' one.
    Six points (1.8 s of CPU; the 14-point sweep 0.5..1.8 that was here took 4.7 s): solved ones on both
    sides of the gap are all the assertions need."""
    import numpy as np
    import eqopt
    from eqopt.continuation import sweep
    from eqopt.plot import bifurcation
    sc = eqopt.Scene(1.5, (1.0, 0.0), eqopt.Gravity(1), segments=40)
    res = sweep(sc, "p", np.array([0.5, 0.7, 0.9, 1.1, 1.6, 1.8]), directions="up", progress=False)
    assert [p.ok for p in res.points].count(False) >= 1
    fig = bifurcation(res)
    sag_ax, strip = fig.axes[1], fig.axes[3]
    line = next(ln for ln in sag_ax.get_lines() if len(ln.get_xdata()) == len(res.points))   # not the range marks
    y = np.asarray(line.get_ydata(), dtype=float)
    assert np.isnan(y[[not p.ok for p in res.points]]).all() and not np.isnan(y[[p.ok for p in res.points]]).any()
    assert [t.get_text() for t in strip.get_yticklabels()] == ["p/g up"]


def test_trace_diagram_switches_line_style_at_the_located_branch_point_and_explains_its_markers():
    """Issue 19 section 5: ``trace.png`` switched from solid to dashed at a traced point beside the branch point
    (h/g 1.39 or 1.46 for the tent's B at 1.5), and its F/B/E markers had no legend.  A synthetic trace (no
    solving): stable points at h = 2.0, 1.8, 1.6, unstable at 1.4, 1.2, the branch point located at 1.5."""
    from eqopt.continuation.branches import PointRow, SpecialPoint, TracePoint, TraceResult
    from eqopt.plot_trace import trace_diagram
    scene = builtin_scene("tent").replace(segments=10)
    vals = [2.0, 1.8, 1.6, 1.4, 1.2]
    pts = []
    for k, v in enumerate(vals):
        row = PointRow(k, 0.2 * k, v, 0.0, 0.1 * v, 0.0, 0.1, "stable" if v > 1.5 else "unstable", 0.0, 0,
                       "smooth", True, False, 10, 0, 0, 1, -1.0, 1)
        pts.append(TracePoint(row, np.zeros((11, 2)), np.ones(10)))
    bp = SpecialPoint("branch point", 1.5, 0.5, 1e-9, np.zeros((11, 2)), sag=0.0, rise=0.15)
    tr = TraceResult(scene, "h", 2.0, 1.2, tuple(pts), (bp,), "stop", "reached h = 1.2")
    ax = plot.new_figure(6, 4).add_subplot(1, 1, 1)
    trace_diagram(tr, ax=ax)
    solid = [ln for ln in ax.get_lines() if ln.get_linestyle() == "-" and len(ln.get_xdata()) > 1]
    dashed = [ln for ln in ax.get_lines() if ln.get_linestyle() == "--" and len(ln.get_xdata()) > 1]
    assert len(solid) == 1 and len(dashed) == 1
    assert solid[0].get_xdata()[-1] == pytest.approx(1.5) and dashed[0].get_xdata()[0] == pytest.approx(1.5)
    assert min(solid[0].get_xdata()) == pytest.approx(1.5) and max(dashed[0].get_xdata()) == pytest.approx(1.5)
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "B = branch point" in legend and not any(t.startswith("F =") for t in legend)   # only kinds drawn


def test_load_cycle_fan_has_axis_labels():
    """Issue 19 section 5: ``simulate``'s ``cycle.png`` had no axis labels."""
    from types import SimpleNamespace
    from eqopt.dynamics import plot as dplot
    t = np.linspace(0, np.pi, 11)
    levels = [SimpleNamespace(value=v, direction="up", settled=v < 1, nodes=np.c_[0.5 - 0.5 * np.cos(t),
                                                                                    -v * np.sin(t)])
              for v in (0.0, 0.5, 1.0)]
    ax = plot.new_figure(6, 4).add_subplot(1, 1, 1)
    dplot.cycle_fan(ax, levels, "p")
    assert ax.get_xlabel() == "x / x0" and ax.get_ylabel() == "y / x0"
