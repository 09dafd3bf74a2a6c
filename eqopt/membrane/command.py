"""``eqopt solve SCENE.toml`` for a membrane scene (a TOML file with a ``[membrane]`` table).

Called by :mod:`eqopt.cli.solve_cmd` after it has checked the output paths; prints the summary, the stability
verdict and the convergence note, writes the JSON result / figure.  Exit code 0 when SOLVED (IPOPT converged and
the independent balance check passed), 1 otherwise.  Options of the string solver that mean nothing here
(``--method`` other than auto, ``--rtol``, ``--error``, ``--tol``, ``--no-polish``) are refused by name.
"""

from __future__ import annotations

import json
import sys

__all__ = ["run", "STRING_ONLY"]

#: (flag, attribute, value that means "not given")
STRING_ONLY = (("--method", "method", "auto"), ("--rtol", "rtol", None), ("--error", "error", False),
               ("--tol", "tol", None), ("--no-polish", "no_polish", False), ("--no-descend", "no_descend", False))


def run(args, out=None, plot=None) -> int:
    """Solve the membrane scene ``args.scene`` (``out``/``plot``: checked paths or None)."""
    from . import solve
    from .io import load_scene, result_to_dict
    from .stability import stability
    for flag, attr, unset in STRING_ONLY:
        if getattr(args, attr, unset) != unset:
            raise ValueError(f"{flag}: not an option for a membrane scene ({args.scene} has a [membrane] table); "
                             "membranes are solved by eqopt.membrane (CasADi/IPOPT) with --segments, --json, --out, "
                             "--plot, --no-stability")
    membrane, N = load_scene(args.scene)
    if args.segments is not None:
        if args.segments < 2:
            raise ValueError(f"--segments: must be at least 2 (got {args.segments})")
        N = args.segments
    res = solve(membrane, N=N)
    st = None if args.no_stability or not res.ok else stability(res)
    data = result_to_dict(res)
    if st is not None:
        data["stability"] = st.as_dict()
    text = json.dumps(data, indent=1, allow_nan=False)
    if out is not None:
        from .io import write_result
        write_result(res, out, extra={"stability": data.get("stability")})
    if plot is not None:
        from .plot import figure
        figure(res, plot)
    if args.json:
        print(text)
    else:
        lines = [res.summary(), f"stability : {st.message}" if st is not None else
                 ("stability : not assessed (--no-stability)" if res.ok else "")]
        lines += [f"{label:<10}: {p}" for label, p in (("result", out), ("plot", plot)) if p]
        print("\n".join(x for x in lines if x))
    if not res.ok:
        print(f"eqopt solve: {res.status.value}: {res.message}\n  what to try: {res.status.advice}", file=sys.stderr)
        return 1
    return 0
