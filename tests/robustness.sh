#!/usr/bin/env bash
# The robustness check: the default test suite again, with every start perturbed by 1e-10
# (EQOPT_TEST_PERTURB, tests/conftest.py), one BLAS thread, and the OpenBLAS Haswell kernel (AVX2, which
# every x86-64 machine of the last decade runs) unless the environment already chose a kernel - a kernel
# the machine's environment sets is never overridden, and an AVX-512 kernel is never forced.  A test that
# passes only on the round-off path of one machine fails here.  Each test's perturbation is drawn from a seed and
# its test id (tests/conftest.py), so a failure reproduces whatever ran before it; EQOPT_TEST_PERTURB_SEED=<int>
# draws other perturbations (to look for fragile solves).  Run from the repository root:
#     bash tests/robustness.sh            (about a minute on two cores; .ci/run runs it after the tests;
#     extra arguments go to pytest, e.g. a list of test files)
set -euo pipefail
cd "$(dirname "$0")/.."
export EQOPT_TEST_PERTURB=1e-10 OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1
if [ -z "${OPENBLAS_CORETYPE:-}" ]; then export OPENBLAS_CORETYPE=Haswell; fi
echo "robustness check: starts perturbed by $EQOPT_TEST_PERTURB, one thread, OPENBLAS_CORETYPE=$OPENBLAS_CORETYPE"
exec python -m pytest -q -n 2 -p no:cacheprovider "$@"
