"""Process helpers of the tests that kill Dask workers mid-run (sweeps, ensembles)."""

from pathlib import Path


def children(pid: int) -> list[int]:
    """Process ids whose parent is ``pid`` (from /proc)."""
    out = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                ppid = int((d / "stat").read_text().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
            if ppid == pid:
                out.append(int(d.name))
    return out


def dask_workers(pid: int) -> list[int]:
    """The multiprocessing (Dask worker) children of ``pid``."""
    return [c for c in children(pid) if b"multiprocessing" in Path(f"/proc/{c}/cmdline").read_bytes()]
