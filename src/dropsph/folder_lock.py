"""One writer per run folder: ``OUT.lock`` beside ``OUT``, held with an exclusive ``flock`` for as
long as a run (or a resume) of ``OUT`` lasts, with the holder's process id inside.

A second run of the same folder is refused with a message naming that process.  The kernel
releases the lock when its holder dies, so a lock left by a killed run is taken over.  The lock
file is removed on release; a process that locked a file removed meanwhile tries again, so two
writers never both believe they hold it.
"""

from __future__ import annotations

import fcntl
import os
from pathlib import Path

from .config import CaseError


class FolderBusy(CaseError):
    """Another process is writing the run folder."""


class FolderLock:
    """``with FolderLock(out):`` holds ``OUT.lock`` (see the module docstring)."""

    def __init__(self, out: Path):
        self.out = Path(out)
        self.path = self.out.with_name(self.out.name + ".lock")
        self.fd = None

    def holder(self) -> str | None:
        """The process id written in a lock that some process holds now, else None; changes nothing."""
        try:
            fd = os.open(self.path, os.O_RDONLY)
        except OSError:
            return None
        try:
            fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except BlockingIOError:
            return os.pread(fd, 64, 0).decode(errors="replace").strip() or "unknown"
        finally:
            os.close(fd)
        return None

    def busy(self, holder: str | None = None) -> FolderBusy:
        """The one-line error naming the process that holds the lock (``holder``, else read now)."""
        return FolderBusy(f"{self.out} is being written by process {holder or self.holder() or 'unknown'} "
                          f"(lock {self.path}); wait for it or stop it")

    def __enter__(self) -> "FolderLock":
        while True:
            try:
                fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            except OSError as err:
                raise CaseError(f"cannot create the lock {self.path}: {err.strerror}") from None
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                os.close(fd)
                raise self.busy() from None
            try:
                same = os.fstat(fd).st_ino == os.stat(self.path).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)  # locked a file its holder had just removed: take the new one
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        self.fd = fd
        return self

    def __exit__(self, *exc) -> None:
        try:
            self.path.unlink(missing_ok=True)
        finally:
            os.close(self.fd)
            self.fd = None
