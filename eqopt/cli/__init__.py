"""Command-line interface: ``eqopt theory|solve|sweep|grid``.

Each sub-command lives in its own module exposing ``register(subparsers)``;
this module only assembles them.  Numerics never import from here.
"""

from __future__ import annotations

import argparse
import importlib
import sys

#: sub-command name -> module (relative to eqopt.cli) providing register(subparsers)
COMMANDS = ("theory", "solve", "sweep", "grid", "simulate", "trace")


def build_parser() -> argparse.ArgumentParser:
    from .. import __version__
    parser = argparse.ArgumentParser(prog="eqopt", description="Equilibria of flexible, inextensible strings "
                                     "under combined smooth loads (Csanyi & Domokos).")
    parser.add_argument("--version", action="version", version=f"eqopt {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    for name in COMMANDS:
        try:
            module = importlib.import_module(f"eqopt.cli.{name}_cmd")
        except ModuleNotFoundError as exc:
            if exc.name != f"eqopt.cli.{name}_cmd":
                raise
            continue  # sub-command not available in this build
        module.register(sub)
    return parser


def main(argv=None) -> int:
    from .common import run_command
    parser = build_parser()
    args = parser.parse_args(argv)
    # bad input (ValueError) and unusable files (OSError): one clear line, exit code 2 (see .common)
    return run_command(args.command, args.func, args)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
