"""Shared pytest configuration: BLAS threads, and how parallel runs are split.

Parallel runs (``python -m pytest -q -n 2``, pytest-xdist from the ``test`` extra): every test file goes
to one worker as a whole (xdist's ``loadfile`` scheduling) unless ``--dist`` is given.  xdist's default
for ``-n`` (``load``) hands single tests to whichever worker is free, so a module-scoped fixture (a traced
branch, a settled bead simulation, a serial grid) is computed once per worker that runs any of its tests:
measured on the suite, ``load`` costs about 20 s of CPU more than a serial run, ``loadfile`` about 3 s.
"""

from __future__ import annotations

import os

import pytest

# One BLAS thread per test process, set before numpy is first imported (conftest.py is read before any test
# module; xdist workers inherit it and read it too).  The tests' matrices are small: OpenBLAS's extra
# threads only spin, and with two workers on two cores they compete with the other worker.  Measured on the
# whole default run with -n 2 on the shared 2-core machine: 109 s of CPU with the default threads, 82 s
# with one.  An explicit setting in the environment wins.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS"):
    os.environ.setdefault(_var, "1")


def _dist_given(config) -> bool:
    return any(a == "-d" or a.startswith("--dist") for a in config.invocation_params.args)


@pytest.hookimpl(optionalhook=True)  # an xdist hook: ignored when pytest-xdist is not installed
def pytest_xdist_make_scheduler(config, log):
    if config.getvalue("dist") == "load" and not _dist_given(config):
        from xdist.scheduler import LoadFileScheduling
        return LoadFileScheduling(config, log)
    return None
