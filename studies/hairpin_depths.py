"""Study: the support hairpin's depth family (issue 20; eqopt/discovery/folds.py, hairpins.py).

For each scene, every depth k = 2 ... N/4 of the left-support hairpin is built (hairpins.hairpin_shape), solved by
Newton on its pairs (starts.probe_newton) and then by the equations back-end on the root's active set (stability
on), as discover's hairpin source does.  Recorded per depth: whether the shape exists and Newton converged, the
back-end's status, energy, smallest reduced-Hessian eigenvalue and verdict, the contact pairs, their blocks and the
fold depth of the support block (folds.hairpin_blocks: None when no block hangs folded from the support), and the
depth step to the previous solved depth (folds.depth_step).  Then whether the energy along fold depth has an
interior minimum.  Scenes: the tent (L/x0 = 1.5, g - h) at h/g 1.45, N = 40, 60, 100, and h/g 1.6, N = 50.

Writes studies/output/hairpin_depths.json.  Run:  OPENBLAS_NUM_THREADS=1 python studies/hairpin_depths.py
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import json  # noqa: E402
from pathlib import Path  # noqa: E402

OUT = Path(__file__).resolve().parent / "output"
CASES = ((40, 1.45), (60, 1.45), (100, 1.45), (50, 1.6))


def measure(N, h):
    import numpy as np
    import eqopt
    from eqopt.continuation.sweeps import scene_at
    from eqopt.discovery.folds import contact_blocks, depth_step, hairpin_blocks
    from eqopt.discovery.hairpins import hairpin_pairs, hairpin_shape
    from eqopt.discovery.starts import probe_newton, root_start, warm_start
    from eqopt.solve import solve
    opt = eqopt.SolveOptions(stability=True, descend=False, verify=False, restart=False, method="equations")
    sc = scene_at(eqopt.builtin_scene("tent").replace(segments=N), "h", h)
    rows, prev = [], None
    for k in range(2, N // 4 + 1):
        row = {"built_depth": k}
        X = hairpin_shape(sc, k, "left")
        got = None if X is None else probe_newton(sc, *(lambda w: (w.nodes, w.tension))(warm_start(sc, X, "hp")),
                                                  pairs=hairpin_pairs(N, k))
        if got is None:
            row["outcome"] = "no shape" if X is None else "Newton fails"
            rows.append(row)
            continue
        res = solve(sc, options=opt, warm_start=root_start(sc, got[0], "hairpin"))
        pairs = sorted((c.i, c.j) for c in res.contacts)
        hb = [b for b in hairpin_blocks(pairs, N) if b is not None] if pairs else []
        exact = pairs == sorted(map(tuple, hairpin_pairs(N, k).tolist()))
        row.update(outcome=res.status.name, energy=res.energy, pairs=pairs,
                   blocks=contact_blocks(pairs) if pairs else [], fold_depth=hb[0][1] if hb else None,
                   exact_hairpin=exact,
                   verdict=None if res.stability is None else res.stability.verdict.value,
                   smallest_eigenvalue=None if res.stability is None else float(np.min(res.stability.eigenvalues)),
                   step_from_previous=None if prev is None or not pairs else depth_step(prev, pairs, N))
        if pairs:
            prev = pairs
        rows.append(row)
    fam = sorted({r["fold_depth"]: r["energy"] for r in rows if r.get("fold_depth") is not None
                  and r.get("verdict") == "stable"}.items())
    E = [e for _, e in fam]
    interior = [fam[i][0] for i in range(1, len(E) - 1) if E[i] < E[i - 1] and E[i] < E[i + 1]]
    return {"N": N, "h_over_g": h, "rows": rows, "family": fam, "interior_minima": interior,
            "least_energy_depth": fam[int(np.argmin(E))][0] if E else None,
            "held_depths": [d for d, _ in fam]}


def main():
    out = [measure(N, h) for N, h in CASES]
    OUT.mkdir(exist_ok=True)
    (OUT / "hairpin_depths.json").write_text(json.dumps(out, indent=1, default=str))
    for c in out:
        print(f"N = {c['N']}, h/g {c['h_over_g']}: fold depth -> energy {[(d, round(e, 6)) for d, e in c['family']]}; "
              f"interior minima {c['interior_minima']}, least at {c['least_energy_depth']}; failed/other: "
              + ", ".join(f"{r['built_depth']}: {r['outcome']}" for r in c["rows"] if r.get("fold_depth") is None))


if __name__ == "__main__":
    main()
