"""Command-line interface: ``eqopt [--plugin FILE] theory|solve|sweep|grid|simulate|trace|mooring|discover``.

Each sub-command lives in its own module exposing ``register(subparsers)``;
this module only assembles them.  Numerics never import from here.  ``--plugin``
files or modules are imported before the parser is built, so load kinds they
register are ``--param`` choices and scene-file keys.
"""

from __future__ import annotations

import argparse
import importlib
import sys

#: sub-command name -> module (relative to eqopt.cli) providing register(subparsers)
COMMANDS = ("theory", "solve", "sweep", "grid", "simulate", "trace", "mooring", "discover")


def build_parser() -> argparse.ArgumentParser:
    from .. import __version__
    parser = argparse.ArgumentParser(prog="eqopt", description="Equilibria of flexible, inextensible strings "
                                     "under combined smooth loads (Csanyi & Domokos).")
    parser.add_argument("--version", action="version", version=f"eqopt {__version__}")
    parser.add_argument("--plugin", action="append", default=[], metavar="FILE_OR_MODULE",
                        help="a Python file or module to import first (before the sub-command), e.g. one that "
                             "registers a load kind (eqopt.loads.registry); repeatable")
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


def plugin_names(argv) -> list[str]:
    """The ``--plugin`` values given before the sub-command."""
    out, it = [], iter(argv)
    for token in it:
        if token in COMMANDS:
            break
        if token == "--plugin":
            out.append(next(it, ""))
        elif token.startswith("--plugin="):
            out.append(token.split("=", 1)[1])
    return out


def load_plugin(name: str):
    """Import a plugin: a ``.py`` file (run as module ``eqopt_plugin_<stem>``) or an importable module name."""
    import importlib.util
    from pathlib import Path
    path = Path(name)
    if name.endswith(".py") or path.is_file():
        if not path.is_file():
            raise ValueError(f"--plugin {name}: no such file")
        module_name = f"eqopt_plugin_{path.stem}"
        spec = importlib.util.spec_from_file_location(module_name, path)
        module = importlib.util.module_from_spec(spec)
        sys.modules[module_name] = module  # before running it: dataclasses look their module up
        try:
            spec.loader.exec_module(module)
        except BaseException:
            del sys.modules[module_name]
            raise
        return module
    return importlib.import_module(name)


def main(argv=None) -> int:
    from . import common
    # the printed wall time counts from the process's start when this is the command line itself
    common.start_clock(process=argv is None)
    args_given = sys.argv[1:] if argv is None else list(argv)
    for name in plugin_names(args_given):
        try:
            load_plugin(name)
        except Exception as exc:  # noqa: BLE001 - one line naming the plugin, like any bad input
            print(f"eqopt: error: --plugin {name}: {type(exc).__name__}: {exc}", file=sys.stderr)
            return common.EXIT_BAD_INPUT
    parser = build_parser()
    try:
        try:
            args = parser.parse_args(argv)
        except SystemExit:   # --help, --version, usage errors: flush here, where a closed pipe is caught
            sys.stdout.flush()
            raise
    except BrokenPipeError:   # ``eqopt --help | head``
        return common._quiet_exit()
    if argv is None:   # the command line: a warning is one line naming the command, not a code excerpt
        import warnings

        def one_line(message, category, filename, lineno, file=None, line=None):
            print(f"eqopt {args.command}: warning: {message}", file=sys.stderr if file is None else file)
        warnings.showwarning = one_line
    run_command = common.run_command
    # bad input (ValueError) and unusable files (OSError): one clear line, exit code 2 (see .common)
    return run_command(args.command, args.func, args)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
