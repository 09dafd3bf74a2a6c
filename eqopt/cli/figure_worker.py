"""A second process that draws a sweep's figures, forked before the sweep solves anything.

``eqopt sweep --out DIR`` spends about a second on its figures that does not depend on the sweep:
importing matplotlib and the theory (scipy.optimize) and computing the theory the bifurcation diagram
shades (the Corollary range and the exact range of the load pair at the scene's L/x0).  Forked first
(it inherits the imported eqopt, nothing is imported twice), this worker does all of that on the
machine's second core while the sweep solves; once the sweep is complete, :meth:`FigureWorker.draw`
sends it the sweep result through a pipe (pickled, ~3 ms; a result that cannot be pickled, e.g. with a
user's load function, is read back from its folder by the worker) and it writes the same PNGs
:func:`eqopt.plot.sweep_figures` writes in-process (byte for byte): the bifurcation diagram itself and
the other two in a fork of itself at the same time (the caller only waits then: ~0.4 s instead of
~0.7 s on two cores).  On a one-core machine nothing is gained and nothing is lost.

Failure never loses the figures: where ``fork`` is not available or not safe (anything but Linux), or the
worker cannot start, dies or answers with an error, :meth:`FigureWorker.draw` returns None with
``error`` saying why, and the caller draws in its own process.  The worker ignores Ctrl-C (the caller
cancels it) so an interrupted sweep prints one message, not two tracebacks.
"""

from __future__ import annotations

import multiprocessing
import pickle
import signal
import sys
import traceback
from pathlib import Path

__all__ = ["FigureWorker", "WORKER_TIMEOUT"]

#: seconds the caller waits for the worker's figures before giving up on it (and drawing itself)
WORKER_TIMEOUT = 300.0


def _serve(conn, parameter: str, length_ratio: float) -> None:
    """The worker: prepare, wait for a folder (None: cancelled), draw, answer."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        from ..plot import prepare_sweep_figures
        prepare_sweep_figures(parameter, length_ratio)
        job = conn.recv()
        if job is None:
            return
        sweep, folder = job  # the sweep result itself, or its folder (read back) if it could not be pickled
        conn.send({"figures": _draw_in_two(sweep if sweep is not None else folder, folder)})
    except EOFError:  # the caller went away
        return
    except Exception as exc:  # noqa: BLE001 - reported to the caller, who then draws itself
        try:
            conn.send({"error": f"{type(exc).__name__}: {exc}"})
        except OSError:
            pass
    finally:
        conn.close()


def _draw_in_two(sweep, folder) -> list[str]:
    """All the sweep's figures, the first in this process and the others in a fork of it, at the same time
    (both have matplotlib and the theory loaded, and the caller only waits: two cores for ~0.35 s each
    instead of one for ~0.7 s).  A fork that fails is reported as an error (the caller draws itself)."""
    import os
    from ..plot import _as_sweep, sweep_figure_names, sweep_figures
    res = _as_sweep(sweep)
    names = sweep_figure_names(res)
    first, rest = names[:1], names[1:]
    pid = os.fork() if rest else -1
    if pid == 0:  # the fork: the other figures, then leave at once (no cleanup of the parent's state)
        code = 1
        try:
            sweep_figures(res, folder, rest)
            code = 0
        except BaseException:  # noqa: BLE001 - shown, then reported to the worker by the exit code
            traceback.print_exc()
        finally:
            os._exit(code)
    sweep_figures(res, folder, first)  # with no fork (rest empty) first is all of them
    if pid > 0:
        _, status = os.waitpid(pid, 0)
        if os.waitstatus_to_exitcode(status) != 0:
            raise RuntimeError(f"drawing {', '.join(rest)} in a fork failed (status {status})")
    return [str(Path(folder) / n) for n in names]


class FigureWorker:
    """Handle on a forked worker (see the module docstring)."""

    def __init__(self, parameter: str, length_ratio: float):
        self.error: str | None = None
        self._proc = self._conn = None
        if not sys.platform.startswith("linux") or "fork" not in multiprocessing.get_all_start_methods():
            self.error = "the figure worker needs fork on Linux (macOS' system libraries are not fork-safe)"
            return
        ctx = multiprocessing.get_context("fork")
        try:
            self._conn, child = ctx.Pipe()
            self._proc = ctx.Process(target=_serve, args=(child, parameter, float(length_ratio)),
                                     name="eqopt-figures", daemon=True)
            self._proc.start()
            child.close()
        except OSError as exc:
            self._proc, self.error = None, f"could not start the figure worker: {exc}"

    def draw(self, sweep, folder) -> list[str] | None:
        """The worker's figures of ``sweep`` (a SweepResult, sent through a pipe; stored in ``folder``, where
        they are written), or None (then ``error`` says why)."""
        if self._proc is None:
            return None
        try:
            try:
                job = pickle.dumps((sweep, str(folder)))
            except Exception:  # noqa: BLE001 - e.g. a user's load function: the worker reads the folder
                job = pickle.dumps((None, str(folder)))
            self._conn.send_bytes(job)
            if not self._conn.poll(WORKER_TIMEOUT):
                raise TimeoutError(f"no answer within {WORKER_TIMEOUT:g} s")
            answer = self._conn.recv()
        except (OSError, EOFError, TimeoutError) as exc:
            self.error = f"the figure worker did not answer ({type(exc).__name__}: {exc})"
            self.cancel()
            return None
        self._proc.join(10.0)
        if "figures" not in answer:
            self.error = f"the figure worker failed: {answer.get('error', 'no answer')}"
            return None
        return answer["figures"]

    def cancel(self) -> None:
        """End the worker without figures (killed if it does not stop at once)."""
        if self._proc is None:
            return
        if self._proc.is_alive():
            try:
                self._conn.send(None)
            except OSError:
                pass
            self._proc.join(10.0)
            if self._proc.is_alive():
                self._proc.kill()
                self._proc.join()
        self._conn.close()

    @property
    def exitcode(self) -> int | None:
        return None if self._proc is None else self._proc.exitcode
