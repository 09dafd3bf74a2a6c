"""Sweep files: CSV/NPZ round-trip, the write order that makes kills harmless, manifests."""

from __future__ import annotations

import json

import numpy as np
import pytest

from eqopt import io as eio
from eqopt.warm import WarmState


def _record(i, **kw):
    base = dict(index=i, parameter="h", value=0.1 * i + 1e-17 * i, direction="up", status="solved",
                regime="self_contact", sag=0.1 + i / 3, rise=0.0 if i % 2 else 0.05 * i, min_tension=float("nan") if i == 2 else 1e-3 * i,
                max_tension=2.0 / 3.0, kinks=i % 2, contacts=i, obstacle_contacts=0, energy=-np.pi * i,
                solve_time=1e-3, iterations=7, substeps=1 + i, branch_jump=bool(i % 2),
                events="snap+contact_on" if i % 2 else "", shape_change=1.0 / 7.0, method="nlp")
    base.update(kw)
    return eio.PointRecord(**base)


MANIFEST = {"kind": "sweep", "scene": "length = 1.5\n", "parameter": "h", "values": [0.0, 0.1],
            "directions": "up", "method": "auto", "segments": 10}


def test_csv_npz_round_trip(tmp_path):
    rng = np.random.default_rng(0)
    shapes = []
    with eio.SweepWriter(tmp_path, MANIFEST) as w:
        for i in range(4):
            nodes, T = rng.normal(size=(11, 2)), rng.random(10)
            warm = WarmState(method="nlp", x=rng.normal(size=5), active=np.array([True, False]), obstacle_kinds=(),
                             non_crossing=True)
            w.write(_record(i), nodes, T, contacts=np.array([[1, 5, 0.25]]), kinks=np.array([3]), warm=warm)
            shapes.append((nodes, T, warm))
    back = eio.read_points(tmp_path)
    assert len(back) == 4
    for i, rec in enumerate(back):
        ref = _record(i)
        for name in eio.COLUMNS:  # floats written with repr: bit-exact round trip (NaN stays NaN)
            a, b = getattr(rec, name), getattr(ref, name)
            assert (a == b) or (isinstance(a, float) and np.isnan(a) and np.isnan(b)), name
        shape = eio.read_shape(tmp_path, i)
        nodes, T, warm = shapes[i]
        assert np.array_equal(shape["nodes"], nodes) and np.array_equal(shape["tension"], T)
        assert shape["contacts"].tolist() == [[1.0, 5.0, 0.25]] and shape["kinks"].tolist() == [3]
        back_warm = shape["warm"]
        assert np.array_equal(back_warm.x, warm.x) and back_warm.active.tolist() == [True, False]
        assert back_warm.obstacle_kinds == () and back_warm.method == "nlp" and back_warm.non_crossing
        assert back_warm.lam_links is None  # fields never set stay unset
    man = eio.read_manifest(tmp_path)
    assert man["parameter"] == "h" and man["format_version"] == eio.FORMAT_VERSION
    assert not list(tmp_path.glob("shapes/*.tmp")), "no temporary files left behind"


def test_partial_row_dropped_and_repaired(tmp_path):
    with eio.SweepWriter(tmp_path, MANIFEST) as w:
        for i in range(2):
            w.write(_record(i), np.zeros((3, 2)), np.ones(2))
    table = tmp_path / eio.TABLE
    with open(table, "a") as fh:  # a kill in the middle of writing row 2
        fh.write("2,h,0.2,up,sol")
    assert [r.index for r in eio.read_points(tmp_path)] == [0, 1]
    with eio.SweepWriter(tmp_path, MANIFEST, resume=True) as w:  # resume truncates the partial row
        w.write(_record(2), np.zeros((3, 2)), np.ones(2))
    assert [r.index for r in eio.read_points(tmp_path)] == [0, 1, 2]
    assert table.read_text().count("\n") == 4  # header + 3 rows


def test_row_without_shape_is_not_finished(tmp_path):
    with eio.SweepWriter(tmp_path, MANIFEST) as w:
        for i in range(3):
            w.write(_record(i), np.zeros((3, 2)), np.ones(2))
    eio.shape_path(tmp_path, 2).unlink()
    assert [r.index for r in eio.read_points(tmp_path)] == [0, 1]
    assert len(eio.read_points(tmp_path / eio.TABLE)) == 3  # the bare CSV reader does not look at shapes


def test_manifest_checks(tmp_path):
    with eio.SweepWriter(tmp_path, MANIFEST) as w:
        w.write(_record(0), np.zeros((3, 2)), np.ones(2))
    with pytest.raises(ValueError, match="already holds a sweep"):
        eio.SweepWriter(tmp_path, MANIFEST)
    with pytest.raises(ValueError, match=r"differs in \['values'\]"):
        eio.SweepWriter(tmp_path, dict(MANIFEST, values=[0.0, 0.2]), resume=True)
    with pytest.raises(ValueError, match="no sweep manifest"):
        eio.read_manifest(tmp_path / "elsewhere")
    bad = tmp_path / "bad.csv"
    bad.write_text("a,b\n1,2\n")
    with pytest.raises(ValueError, match="unexpected columns"):
        eio.read_points(bad)
    json.loads((tmp_path / eio.MANIFEST).read_text())
