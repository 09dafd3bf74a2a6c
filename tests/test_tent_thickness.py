"""The offset zipper's fold converges at second order or better once the self-contact distance is held fixed.

At c = 1 (eqopt.tolerances.CONTACT_DISTANCE: nodes two or more links apart keep >= c l) the discrete tent is a
string of thickness d = L/N, and its contact branches' special points converge at first order (the offset
zipper's fold: 1.8261, 1.8335, 1.8372 at N = 50, 100, 200, order 1.00; docs/tent_complete.md).  Held at a fixed
thickness d (c = d N / L), the node-pair contact differs from a tube of diameter d only by the half-link offset
of the two strands, whose separation d - sqrt(d^2 - l^2 / 4) ~ l^2 / (8 d) is second order in l: so the order at
fixed d must be about 2 or more (measured 3.0 at d = 0.03: 1.82611, 1.82531, 1.82491 at N = 50, 60, 70;
studies/tent_thickness.py).  The assertion p >= 1.5 separates that from the first order of c = 1 with a wide
margin; round-off in the located folds (~1e-9) is far below the differences (~4e-4).

Each (N, c) runs in its own process (studies/tent_thickness.py --worker): c is a module constant baked into
compiled problems, so changing it inside the test process could leak into other tests.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq

ROOT = Path(__file__).resolve().parents[1]
STUDY = ROOT / "studies" / "tent_thickness.py"
D = 0.03
RUNS = ((50, 1.0), (60, 1.2), (70, 1.4))   # N, c with c l = c * 1.5 / N = 0.03


def _worker(N, c):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    out = subprocess.run([sys.executable, str(STUDY), "--worker", str(N), repr(c)], capture_output=True, text=True,
                         env=env, timeout=1200)
    assert out.returncode == 0, out.stderr[-2000:]
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.mark.slow
def test_offset_zipper_fold_converges_at_second_order_at_fixed_thickness():
    rows = [_worker(N, c) for N, c in RUNS]
    for r in rows:
        assert abs(r["d"] - D) < 1e-12
    f = np.array([r["offset zipper fold"] for r in rows], dtype=float)
    assert np.all(np.isfinite(f)), rows
    n = np.array([N for N, _c in RUNS], dtype=float)
    q = (f[0] - f[1]) / (f[1] - f[2])
    assert q > 0, f   # monotone in N
    p = brentq(lambda p: (n[0] ** -p - n[1] ** -p) / (n[1] ** -p - n[2] ** -p) - q, 0.05, 12.0)
    assert p >= 1.5, (p, f)
    # the fold is near the c = 1 string's (1.826 at N = 50): the same branch, not another one the trace found
    assert np.all(np.abs(f - 1.826) < 0.01), f
