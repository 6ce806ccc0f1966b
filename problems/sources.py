"""The files a problem load reads, recorded as they are opened.

``loader.load_problem_text`` records every file opened while it builds a problem (a MoveIt
scene or request, an obstacle mesh) into ``LoadedProblem.source_files``; the comparison's
resume fingerprint (``executor.run_fingerprint``) hashes them with the problem file, so
editing any of them recomputes exactly the runs that read it. A context variable, not a
global list: loads in threads or nested loads keep their own records.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from pathlib import Path

_READS: ContextVar[list[Path] | None] = ContextVar("motionkit_problem_reads", default=None)


@contextmanager
def recording_reads() -> Iterator[list[Path]]:
    """Collect the paths passed to ``note_read`` inside the block (in order, duplicates kept)."""
    reads: list[Path] = []
    token = _READS.set(reads)
    try:
        yield reads
    finally:
        _READS.reset(token)


def note_read(path: str | Path) -> None:
    """Record that the current problem load read ``path`` (no-op outside ``recording_reads``)."""
    reads = _READS.get()
    if reads is not None:
        reads.append(Path(path))
