"""``python -m eqopt.membrane SCENE [--segments N] [--figure PNG] [--json JSON]``.

SCENE is a membrane TOML file (see :mod:`eqopt.membrane.io`) or a built-in name (mylar, dome).  Prints the
result's summary; exit status 0 when SOLVED (converged and the independent check passed), 1 otherwise,
2 for a bad scene or arguments.
"""

from __future__ import annotations

import argparse
import sys


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m eqopt.membrane", description="Solve an axisymmetric membrane scene.")
    ap.add_argument("scene", help="TOML file or built-in name (mylar, dome)")
    ap.add_argument("--segments", "-N", type=int, default=None, help="meridian links (default: the scene's)")
    ap.add_argument("--figure", default=None, help="write the three-panel figure (PNG) here")
    ap.add_argument("--json", default=None, help="write the result as JSON here")
    args = ap.parse_args(argv)
    from . import solve
    from .io import load_scene, write_result
    try:
        membrane, N = load_scene(args.scene)
        res = solve(membrane, N=args.segments or N)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(res.summary())
    if res.ok:
        from .stability import stability
        print(f"stability: {stability(res).message}")
    if args.figure:
        from .plot import figure
        print(f"figure: {figure(res, args.figure)}")
    if args.json:
        print(f"json: {write_result(res, args.json)}")
    return 0 if res.ok else 1


if __name__ == "__main__":
    sys.exit(main())
