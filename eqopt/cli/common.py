"""What every sub-command shares: exit codes, bad-input handling, output-path checks, stage messages.

Exit codes: 0 success, 1 a solve (or every point of a sweep) not SOLVED, 2 bad
input or an unusable file or folder (one line naming the option or file, no
traceback), 130 interrupted, 141 (128 + SIGPIPE, what a shell reports for a
writer killed by its closed pipe) when the reader of stdout went away
(``eqopt ... | head``: the command ends quietly).  :func:`run_command` applies
them to any sub-command function; :func:`output_file` / :func:`output_dir`
check an output path *before* anything is solved (by creating and removing a
file there, not only by permission bits); :func:`wall_time` is the seconds
since the command started (the process's start on Linux, so the interpreter's
and eqopt's imports count).
"""

from __future__ import annotations

import os
import select
import sys
import tempfile
import time
from pathlib import Path

__all__ = ["EXIT_OK", "EXIT_FAILED", "EXIT_BAD_INPUT", "EXIT_INTERRUPTED", "EXIT_BROKEN_PIPE", "run_command",
           "output_file", "output_dir", "figure_file", "check_solve_options", "stage", "ticker", "wall_time",
           "start_clock", "FIGURE_SUFFIXES", "load_ratio_choices", "param_help", "check_param"]

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130
EXIT_BROKEN_PIPE = 128 + 13
#: the figure formats eqopt writes (every figure is a PNG; another name would hold PNG bytes under it)
FIGURE_SUFFIXES = (".png",)

#: perf_counter() reading at which the command started (set by :func:`start_clock`; import time by default)
_T0 = time.perf_counter()


def _process_age() -> float | None:
    """Seconds since this process started (Linux /proc), or None where that cannot be read."""
    try:
        with open("/proc/self/stat") as fh:
            fields = fh.read().rsplit(")", 1)[1].split()
        with open("/proc/uptime") as fh:
            uptime = float(fh.read().split()[0])
        # field 22 of stat (starttime, clock ticks after boot); fields[0] is field 3
        age = uptime - float(fields[19]) / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError):
        return None
    return age if 0.0 <= age < 86400.0 * 365 else None


def start_clock(process: bool) -> None:
    """Start :func:`wall_time`'s clock: at the process's start (``process``: the command line ran
    ``python -m eqopt``) where that can be read, else now (``main(argv)`` called from Python)."""
    global _T0
    now = time.perf_counter()
    if not process:
        _T0 = now
        return
    age = _process_age()
    if age is not None:   # else: from this module's import (eqopt's own imports not counted)
        _T0 = now - max(age, now - _T0)


def wall_time() -> float:
    """Seconds since the command started (see :func:`start_clock`)."""
    return time.perf_counter() - _T0


def _stdout_gone() -> bool:
    """Whether stdout's reader has gone away (a closed pipe)."""
    try:
        sys.stdout.flush()
    except (BrokenPipeError, ValueError):
        return True
    except OSError:
        return False
    try:
        poll = select.poll()
        poll.register(sys.stdout.fileno(), select.POLLOUT)
        return any(ev & (select.POLLERR | select.POLLHUP) for _, ev in poll.poll(0))
    except (OSError, ValueError, AttributeError):
        return False


def _quiet_exit() -> int:
    """stdout's reader is gone: point stdout at /dev/null (so the interpreter's final flush cannot fail
    again and print a traceback) and return the conventional code of a writer stopped by SIGPIPE."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError):
        pass
    return EXIT_BROKEN_PIPE


def load_ratio_choices() -> list[str]:
    """The ``--param`` choices that are load ratios against gravity: every registered kind's parameter."""
    from ..loads.registry import parameters
    return list(parameters())


def applied_loads(scene, param: str, start: float, stop: float) -> str:
    """One line saying which loads a command applies: the scene's fixed terms and the swept one.

    ``eqopt sweep --param p`` on the tent (g - 0.8 h) applies g - 0.8 h - p: say so before any solve, so that a
    sweep or a bead run on an unintended scene is visible at once (issue 19, section 5)."""
    if param == "L":
        return (f"loads     : {scene.load.describe()} (fixed); L/x0 swept from {start:g} to {stop:g} "
                f"at x0 = {scene.x0:g}")
    from ..loads.registry import parameter_kind
    kind = parameter_kind(param)
    letter = kind.letter if kind is not None else param
    fixed = [t for t in scene.load.terms if getattr(t, "kind", None) != letter]
    from ..loads.base import Load
    rest = Load(terms=tuple(fixed)).describe() if fixed else "no other load"
    swept = [t for t in scene.load.terms if getattr(t, "kind", None) == letter]
    replaced = f" (replacing the scene's {Load(terms=tuple(swept)).describe()})" if swept else ""
    return (f"loads     : {rest} (fixed) - {param} swept against gravity, {param}/g from {start:g} to {stop:g}"
            f"{replaced}")


def param_help(length: bool = True) -> str:
    """The ``--param`` help text, from the registry of load kinds."""
    from ..loads.registry import parameter_sense
    against = [p for p in load_ratio_choices() if parameter_sense(p) < 0]
    withg = [p for p in load_ratio_choices() if parameter_sense(p) > 0]
    text = ", ".join(against) + " (load ratio against gravity)"
    if withg:
        text += ", " + ", ".join(withg) + " (load ratio with gravity: snow)"
    return text + (" or L (L/x0); default h" if length else "")


def check_param(value: str, length: bool = True) -> None:
    """ValueError naming ``--param`` unless ``value`` is a registered load ratio (or L when ``length``)."""
    choices = load_ratio_choices() + (["L"] if length else [])
    if value not in choices:
        kind = "" if length else " (a load ratio against gravity)"
        raise ValueError(f"--param: must be one of {', '.join(choices)}{kind}; got {value!r}")


def _os_message(exc: OSError) -> str:
    where = f"{exc.filename}: " if exc.filename else ""
    return f"{where}{exc.strerror or exc}"


def run_command(name: str, func, args) -> int:
    """Run a sub-command: bad input (ValueError) and unusable files (OSError) become exit code 2; a closed
    stdout pipe ends the command quietly (exit code 141)."""
    try:
        code = int(func(args) or EXIT_OK)
        sys.stdout.flush()   # a pipe closed by the reader fails here, not in the interpreter's shutdown
        return code
    except BrokenPipeError as exc:
        if _stdout_gone():
            return _quiet_exit()
        print(f"eqopt {name}: error: {_os_message(exc)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except ValueError as exc:
        print(f"eqopt {name}: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as exc:
        print(f"eqopt {name}: error: {_os_message(exc)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        kept = " (finished points are kept in --out; continue with --resume)" \
            if name in ("sweep", "grid", "trace") and getattr(args, "out", None) else ""
        print(f"eqopt {name}: interrupted{kept}", file=sys.stderr)
        return EXIT_INTERRUPTED


def _existing_ancestor(path: Path) -> Path:
    anc = path
    while not anc.exists() and anc != anc.parent:
        anc = anc.parent
    return anc


def _writable_under(flag: str, path: Path) -> None:
    anc = _existing_ancestor(path.parent)
    if not anc.is_dir():
        raise ValueError(f"{flag}: cannot write {path}: {anc} is a file, not a folder")
    if not os.access(anc, os.W_OK | os.X_OK):
        raise ValueError(f"{flag}: cannot write {path}: the folder {anc} is not writable")
    # permission bits do not tell everything (root, read-only or virtual file systems, quotas): try it
    try:
        fd, probe = tempfile.mkstemp(prefix=".eqopt-write-test.", dir=anc)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise ValueError(f"{flag}: cannot write {path}: the folder {anc} is not writable "
                         f"({exc.strerror or exc})") from None


def output_file(flag: str, path) -> Path | None:
    """Check that a file can be written at ``path`` (not a folder, not under a file, writable)."""
    if path is None:
        return None
    p = Path(path)
    if p.is_dir() or str(path).endswith(("/", os.sep)):
        what = "is a folder" if p.is_dir() else "names a folder (it ends in a slash)"
        raise ValueError(f"{flag}: {path} {what}; give a file name, e.g. {p / 'result.json'}")
    if p.exists() and not os.access(p, os.W_OK):
        raise ValueError(f"{flag}: cannot write {p}: the file is not writable")
    _writable_under(flag, p)
    return p


def figure_file(flag: str, path) -> Path | None:
    """:func:`output_file` for a figure: the name must end in a supported suffix (:data:`FIGURE_SUFFIXES`)."""
    p = output_file(flag, path)   # a folder, a file in the way, no permission: said first
    if p is not None and p.suffix.lower() not in FIGURE_SUFFIXES:
        raise ValueError(f"{flag}: {p}: unsupported figure format {p.suffix or '(no suffix)'!r}; "
                         f"eqopt writes {', '.join(s.lstrip('.').upper() for s in FIGURE_SUFFIXES)} figures, "
                         f"give a name ending in {' or '.join(FIGURE_SUFFIXES)}")
    return p


def output_dir(flag: str, path) -> Path | None:
    """Check that ``path`` is or can become a writable folder (an existing file is refused)."""
    if path is None:
        return None
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise ValueError(f"{flag}: {p} exists and is a file; the output needs a folder")
    _writable_under(flag, p / "x")
    return p


def check_solve_options(*items) -> None:
    """``(flag, field, value)`` triples: each value (None: not given) validated as that field of
    :class:`~eqopt.options.SolveOptions` before anything is solved; the error names the option."""
    from ..options import SolveOptions
    for flag, field, value in items:
        if value is None:
            continue
        try:
            SolveOptions(**{field: value})
        except ValueError as exc:
            raise ValueError(f"{flag}: {exc}") from None


#: seconds before :class:`ticker` shows anything (a quick solve prints nothing), and between its updates
TICKER_DELAY, TICKER_EVERY = 1.5, 0.5


class ticker:
    """``with ticker("solving tent", enabled):`` - for a step with no count to show (one solve): after
    :data:`TICKER_DELAY` seconds a line on stderr says what runs and for how long, updated in place, and is
    wiped at the end.  Only on a terminal (``enabled`` and stderr a tty), so logs and pipes stay clean."""

    def __init__(self, message: str, enabled: bool = True):
        import threading
        self.message = message
        self.enabled = enabled and sys.stderr.isatty()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True) if self.enabled else None
        self.shown = False

    def _run(self):
        t0 = time.perf_counter()
        if self._stop.wait(TICKER_DELAY):
            return
        while True:
            sys.stderr.write(f"\r{self.message} ... {time.perf_counter() - t0:.0f} s")
            sys.stderr.flush()
            self.shown = True
            if self._stop.wait(TICKER_EVERY):
                return

    def __enter__(self):
        if self._thread is not None:
            self._thread.start()
        return self

    def __exit__(self, *exc):
        if self._thread is not None:
            self._stop.set()
            self._thread.join()
            if self.shown:
                sys.stderr.write("\r\033[K")
                sys.stderr.flush()


class stage:
    """``with stage("drawing figures", enabled):`` prints "drawing figures ..." and then the seconds taken
    to stderr, so long steps without a progress bar are never silent."""

    def __init__(self, message: str, enabled: bool = True):
        self.message, self.enabled = message, enabled

    def __enter__(self):
        self.t0 = time.perf_counter()
        if self.enabled:
            print(f"{self.message} ...", end="", file=sys.stderr, flush=True)
        return self

    def __exit__(self, *exc):
        if self.enabled:
            print(f" {time.perf_counter() - self.t0:.1f} s", file=sys.stderr, flush=True)
