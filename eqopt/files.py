"""Safe file writing shared by every output of eqopt: atomic writes, ordinary file modes, folder locks.

* :func:`atomic_write_bytes` / :func:`atomic_write_text` - temporary file in the
  same folder, fsync, ``os.replace``: readers see the old file or the new one.
* :func:`append_bytes` - append whole records to a file, flushed and (by default) fsynced.
* :class:`BackgroundWriter` - write jobs run in order on one background thread (a sweep's fsync waits
  overlap its next solve).
* :class:`FolderLock` - one writer per output folder (``DIR/.eqopt.lock``).
* :func:`output_folder` - create an output folder, refusing a path that is a file.
* :func:`read_regular_file` - read a user's input file, refusing folders, FIFOs and devices (which would
  fail late or block forever) and files beyond a size limit.
"""

from __future__ import annotations

import errno
import json
import os
import socket
import stat
import queue
import tempfile
import threading
import time
import warnings
from pathlib import Path

__all__ = ["atomic_write_bytes", "atomic_write_text", "append_bytes", "BackgroundWriter", "FolderLock", "LockError", "output_folder", "read_regular_file",
           "LOCK"]

#: lock file of a folder being written (created with O_EXCL, holds the writer's pid and host)
LOCK = ".eqopt.lock"


# ---------------------------------------------------------------------------
# atomic writes
# ---------------------------------------------------------------------------
def _file_mode() -> int:
    """The mode a plain ``open(path, "w")`` would give (0666 minus the umask, usually 0644)."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def atomic_write_bytes(path, data: bytes) -> None:
    """Write ``data`` to ``path`` via a temporary file in the same folder and a rename.

    Readers see the old file or the new one, never a part.  The file gets the
    ordinary mode (0644 with the usual umask), not mkstemp's 0600.
    """
    path = Path(path)
    if path.is_dir():   # os.replace would fail after the write, naming the temporary file
        raise IsADirectoryError(errno.EISDIR, "is a folder; give a file name", str(path))
    try:
        fd, tmp = tempfile.mkstemp(prefix="." + path.name + ".", suffix=".tmp", dir=path.parent)
    except OSError as exc:   # name the file asked for and its folder, not the temporary name
        raise type(exc)(exc.errno, f"{exc.strerror or exc} (cannot create a file in the folder {path.parent})",
                        str(path)) from None
    try:
        os.fchmod(fd, _file_mode())
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def atomic_write_text(path, text: str) -> None:
    """:func:`atomic_write_bytes` of UTF-8 text."""
    atomic_write_bytes(path, text.encode("utf-8"))


def append_bytes(path, data: bytes, sync: bool = True) -> None:
    """Append ``data`` to ``path`` (created if missing), flushed, and fsynced unless ``sync=False``.

    A process killed during the call leaves a prefix of ``data`` at the end of the file: append whole
    records (a line, a fixed-size record) that a reader can tell from a cut-off one.
    """
    with open(path, "ab") as fh:
        fh.write(data)
        fh.flush()
        if sync:
            os.fsync(fh.fileno())


class BackgroundWriter:
    """Runs write jobs one after another, in the order submitted, on one background (daemon) thread.

    ``submit(fn, *args)`` queues a job (blocking while ``depth`` jobs wait: the caller cannot run far
    ahead of the disk); :meth:`flush` waits until every queued job has run; :meth:`close` also ends the
    thread.  The first job that raises stops the rest (a later job may depend on it, e.g. a table row
    on its shape file) and its exception is raised again by every later ``submit``, ``flush`` and
    ``close``.  A process killed outright loses the jobs still queued (at most ``depth``).
    """

    def __init__(self, name: str, depth: int = 2):
        self._jobs: queue.Queue = queue.Queue(maxsize=depth)
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while True:
            job = self._jobs.get()
            try:
                if job is None:
                    return
                if self._error is None:
                    fn, args = job
                    try:
                        fn(*args)
                    except BaseException as exc:  # noqa: BLE001 - handed to the caller's thread
                        self._error = exc
            finally:
                self._jobs.task_done()

    def _raise(self) -> None:
        if self._error is not None:
            raise self._error

    def submit(self, fn, *args) -> None:
        self._raise()
        if not self._thread.is_alive():
            raise RuntimeError("BackgroundWriter.submit after close")
        self._jobs.put((fn, args))

    def flush(self) -> None:
        self._jobs.join()
        self._raise()

    def close(self) -> None:
        if self._thread.is_alive():
            self._jobs.put(None)
            self._thread.join()
        self._raise()


# ---------------------------------------------------------------------------
# lock
# ---------------------------------------------------------------------------
class LockError(ValueError):
    """A folder is being written by another eqopt process."""


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # exists, owned by someone else
        return True
    return True


class FolderLock:
    """``DIR/.eqopt.lock``, created with O_EXCL and holding the writer's pid: one writer per folder.

    A second writer gets a :class:`LockError` naming the lock file and the
    owner.  A lock left by a process that no longer runs on this host (killed
    with SIGKILL, power loss) is stale: removed with a warning that says whose it was, and taken over.
    """

    def __init__(self, directory):
        self.directory = Path(directory)
        self.path = self.directory / LOCK
        self.held = False

    def _owner(self) -> dict | None:
        try:
            data = json.loads(self.path.read_text(encoding="utf-8"))
            return data if isinstance(data, dict) and isinstance(data.get("pid"), int) else None
        except (OSError, ValueError):
            return None  # being written right now, or garbage: treat as held

    def acquire(self) -> "FolderLock":
        for _ in range(2):
            try:
                fd = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, _file_mode())
            except FileExistsError:
                owner = self._owner()
                if owner is not None and owner.get("host") == socket.gethostname() and \
                        not _pid_alive(owner["pid"]):
                    try:  # stale: its writer is gone
                        os.unlink(self.path)
                    except FileNotFoundError:
                        pass
                    else:
                        since = f", since {owner['created']}" if owner.get("created") else ""
                        warnings.warn(f"{self.directory}: removed the stale lock {self.path} of pid {owner['pid']} "
                                      f"on {owner.get('host')}{since}: that process no longer runs (it was "
                                      "killed or the machine restarted); continuing", stacklevel=3)
                    continue
                who = f"pid {owner['pid']} on {owner.get('host')}, since {owner.get('created')}" if owner \
                    else "owner unknown"
                raise LockError(f"{self.directory}: another eqopt process is writing this folder ({who}); "
                                f"wait for it to finish or use another folder.  If no such process runs, "
                                f"delete the lock file {self.path}") from None
            with os.fdopen(fd, "w", encoding="utf-8") as fh:
                json.dump({"pid": os.getpid(), "host": socket.gethostname(),
                           "created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}, fh)
            self.held = True
            return self
        raise LockError(f"{self.directory}: could not take the lock {self.path} (another writer keeps taking it)")

    def release(self) -> None:
        if self.held:
            self.held = False
            try:
                os.unlink(self.path)
            except FileNotFoundError:
                pass

    def __enter__(self):
        return self.acquire()

    def __exit__(self, *exc):
        self.release()


def output_folder(directory) -> Path:
    """``directory`` created if needed; a path that exists but is not a folder is refused clearly."""
    directory = Path(directory)
    if directory.exists() and not directory.is_dir():
        raise ValueError(f"{directory}: exists and is not a folder; the output needs a folder path")
    directory.mkdir(parents=True, exist_ok=True)
    return directory




def read_regular_file(path, max_bytes: int) -> bytes:
    """The bytes of ``path`` if it is a regular file of at most ``max_bytes``; otherwise an OSError.

    The type is checked with ``stat`` *before* opening (opening a FIFO for
    reading blocks until a writer appears) and again on the open descriptor
    (opened non-blocking, in case the path was swapped in between).
    """
    def refuse(st, path):
        if stat.S_ISDIR(st.st_mode):
            raise IsADirectoryError(21, "is a folder, not a file", str(path))
        if not stat.S_ISREG(st.st_mode):
            raise OSError(22, "is not a regular file (a FIFO, socket or device)", str(path))
        if st.st_size > max_bytes:
            raise OSError(27, f"is larger than {max_bytes} bytes", str(path))

    refuse(os.stat(path), path)
    fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    try:
        refuse(os.fstat(fd), path)
        with os.fdopen(fd, "rb", closefd=False) as fh:
            data = fh.read(max_bytes + 1)
    finally:
        os.close(fd)
    if len(data) > max_bytes:
        raise OSError(27, f"is larger than {max_bytes} bytes", str(path))
    return data
