"""``eqopt discover [SCENE] [--param h --value 1.2] [--segments N] [--rounds R] [--bead-runs B] [--json]``.

Every distinct equilibrium found at one parameter (eqopt.discover): stability, energy, contact and kink
pattern, symmetry, the string's verdict, and what was searched.  Without ``--param`` the scene's own load is
used (default scene: the built-in tent).  With ``--out FILE.png`` the states are drawn, stable solid,
unstable dashed.  Exit code 0 also when nothing is found (an empty result is an answer); 2 for bad input.
"""

from __future__ import annotations

from .common import check_param, param_help
from .solve_cmd import load_scene, to_json

__all__ = ["register", "run"]


def register(subparsers) -> None:
    p = subparsers.add_parser("discover", help="every equilibrium found at one parameter (deflation, seeds, beads)",
                              description=__doc__.split("\n\n")[1] if __doc__ else None)
    p.add_argument("scene", nargs="?", default=None, help="scene TOML file or built-in name (default: tent)")
    p.add_argument("--param", default=None, help=param_help(length=True) + " (with --value)")
    p.add_argument("--value", type=float, default=None, help="the parameter's value")
    p.add_argument("--segments", type=int, default=None, help="number of links N (overrides the scene)")
    p.add_argument("--rounds", type=int, default=None, help="expansion rounds at most (default 4)")
    p.add_argument("--bead-runs", type=int, default=None, help="random bead runs per round (default 4)")
    p.add_argument("--time-budget", type=float, default=None, help="stop expanding after this many seconds")
    p.add_argument("--no-verify", action="store_true", help="skip each state's verdict (second resolution)")
    p.add_argument("--out", default=None, help="a PNG file: the states drawn (stable solid, unstable dashed)")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.set_defaults(func=run)


def run(args) -> int:
    from ..discovery import discover
    from ..discovery.search import BEAD_RUNS, MAX_ROUNDS
    if (args.param is None) != (args.value is None):
        raise ValueError("--param and --value go together (e.g. --param h --value 1.2), or neither")
    if args.param is not None:
        check_param(args.param, length=True)
    if args.out is not None and not str(args.out).endswith(".png"):
        raise ValueError(f"--out: must name a .png file (got {args.out!r})")
    scene = load_scene(args.scene, args.segments)
    res = discover(scene, parameter=args.param, value=args.value,
                   max_rounds=MAX_ROUNDS if args.rounds is None else args.rounds,
                   bead_runs=BEAD_RUNS if args.bead_runs is None else args.bead_runs,
                   time_budget=args.time_budget, verify=not args.no_verify)
    if args.out is not None:
        from ..plot_discovery import states_figure
        states_figure(res, args.out)
    if args.json:
        print(to_json(res.as_dict()))
    else:
        print(res.summary())
        if args.out is not None:
            print(f"  figure: {args.out}")
    return 0
