"""The quick start's speed-ups keep their promises: --overwrite's background clearing, the batched table
fsync (rows readable at once, synced on close) and the remembered pressure continuation (same answer)."""

from __future__ import annotations

import numpy as np

import eqopt
from eqopt import io as eio
from eqopt.continuation.sweeps import scene_at
from eqopt.solvers import get_backend

from test_io import MANIFEST, _record


def _two_points(folder, **kw):
    with eio.SweepWriter(folder, MANIFEST, **kw) as w:
        for i in range(2):
            w.write(_record(i), np.full((3, 2), float(i)), np.ones(2))


def test_overwrite_removes_old_shapes_and_leaves_no_trash(tmp_path):
    with eio.SweepWriter(tmp_path, MANIFEST) as w:
        for i in range(5):
            w.write(_record(i), np.zeros((3, 2)), np.ones(2))
    _two_points(tmp_path, overwrite=True)
    assert sorted(p.name for p in (tmp_path / eio.SHAPES).iterdir()) == ["00000.npz", "00001.npz"]
    assert not list(tmp_path.glob(eio.TRASH_PREFIX + "*")), "the background deletion was joined on close"
    assert [r.index for r in eio.read_points(tmp_path)] == [0, 1]
    assert float(eio.read_shape(tmp_path, 1)["nodes"][0, 0]) == 1.0  # the new point, not the old one


def test_leftover_trash_of_an_interrupted_overwrite_is_removed(tmp_path):
    _two_points(tmp_path)
    trash = tmp_path / (eio.TRASH_PREFIX + "123-456")  # as a kill during the background deletion leaves it
    trash.mkdir()
    (trash / "00007.npz").write_bytes(b"old")
    _two_points(tmp_path, overwrite=True)
    assert not trash.exists()


def test_overwrite_keeps_a_users_file_in_the_shapes_folder(tmp_path):
    _two_points(tmp_path)
    note = tmp_path / eio.SHAPES / "notes.txt"
    note.write_text("mine")
    _two_points(tmp_path, overwrite=True)  # not only shape files: deleted one by one, the note stays
    assert note.read_text() == "mine"
    assert sorted(p.name for p in (tmp_path / eio.SHAPES).iterdir()) == ["00000.npz", "00001.npz", "notes.txt"]


def test_rows_are_readable_before_the_table_is_synced(tmp_path):
    # a row counts once it is flushed (what a killed process leaves); fsync is batched
    w = eio.SweepWriter(tmp_path, MANIFEST)
    try:
        for i in range(3):
            w.write(_record(i), np.zeros((3, 2)), np.ones(2))
            w.flush()  # the point is on disk (the writer thread has run), the table not fsynced yet
            assert [r.index for r in eio.read_points(tmp_path)] == list(range(i + 1))
    finally:
        w.close()


#: an odd number of links: no middle node for the continuum double strand's fold, so a cold g - h solve in the
#: self-contact range ramps the pressure (what these tests are about)
RAMPED_SEGMENTS = 101


def test_remembered_continuation_gives_the_same_answer():
    # the tent at h/g = 1.2 from a cold start: the direct round crosses itself, the pressure is ramped
    # from 0; the second solve of the same scene reuses that ramp (marked "reused") and must return
    # exactly the same state as the first.  N odd: at even N the continuum double strand
    # (eqopt.solvers.strand_start) is solved instead of the ramp
    sc = scene_at(eqopt.builtin_scene("tent"), "h", 1.2).replace(segments=RAMPED_SEGMENTS)
    get_backend("nlp").continuation_cache.clear()
    a = eqopt.solve(sc, method="nlp")
    b = eqopt.solve(sc, method="nlp")
    ha, hb = a.evidence.contact_history, b.evidence.contact_history
    assert any(e["stage"].startswith("tau=") for e in ha) and not any(e.get("reused") for e in ha)
    assert [e.get("reused", False) for e in hb if e["stage"].startswith("tau=")] == \
        [True] * sum(e["stage"].startswith("tau=") for e in hb)
    assert a.status is b.status and a.regime is b.regime
    assert np.array_equal(a.nodes, b.nodes) and np.array_equal(a.tension, b.tension)
    assert b.stats.iterations < a.stats.iterations  # the reused rounds are not counted as work


def test_the_continuation_is_reused_across_pipeline_only_options():
    # the pipeline's own options (stability, descent, the verdict, auto-resolution, error estimate, throw) are read
    # by no back-end, so a solve differing only there runs the same pressure ramp: it is reused (discover's two
    # first solves differ in descend); the ramp's own settings (here tol) still make another run (N odd: the ramp)
    sc = scene_at(eqopt.builtin_scene("tent"), "h", 1.2).replace(segments=RAMPED_SEGMENTS)
    get_backend("nlp").continuation_cache.clear()
    a = eqopt.solve(sc, method="nlp", stability=False, verify=False)
    b = eqopt.solve(sc, method="nlp", stability=True, descend=False, verify=True)
    reused = [e.get("reused", False) for e in b.evidence.contact_history if e["stage"].startswith("tau=")]
    assert reused and all(reused)
    assert np.array_equal(a.nodes, b.nodes)
    c = eqopt.solve(sc, method="nlp", tol=1e-8, verify=False)    # the default is 1e-9
    assert not any(e.get("reused") for e in c.evidence.contact_history)
