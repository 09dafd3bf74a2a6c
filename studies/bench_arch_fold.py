"""Cost of theory.arch.pressure_arch_end per L/x0: CPU, members solved, members failed, Newton solves.

Usage: PYTHONPATH=<tree> python studies/bench_arch_fold.py studies/output/bench_arch_fold.json 1.05 1.1 1.2 1.5 2 2.5
(run once per branch and compare the JSONs: member and failure counts are robust; CPU ratios on a loaded
machine move by 10-15 %)."""
import sys, time, json, dataclasses
import eqopt.theory.arch as A
print(A.__file__, file=sys.stderr)
out = {}
calls = {"member": 0, "fail": 0, "newton": 0}
orig_member, orig_newton = A.arch_member, A._newton
def member(*a, **k):
    calls["member"] += 1
    m = orig_member(*a, **k)
    if m is None: calls["fail"] += 1
    return m
def newton(*a, **k):
    calls["newton"] += 1
    return orig_newton(*a, **k)
A.arch_member = member; A._newton = newton
for ell in [float(x) for x in sys.argv[2:]]:
    for k in calls: calls[k] = 0
    t0 = time.process_time()
    r = A.pressure_arch_end(ell)
    dt = time.process_time() - t0
    d = {k: (v.value if hasattr(v, "value") else v) for k, v in dataclasses.asdict(r).items()}
    d.update(cpu=dt, **calls)
    out[ell] = d
    print(ell, d, file=sys.stderr, flush=True)
json.dump(out, open(sys.argv[1], "w"), indent=1)
