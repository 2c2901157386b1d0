"""Crash-safe writes: a file is written under a temporary name in its folder, flushed
to disk and renamed over the target, so a reader (or a run resumed after a kill)
sees the old file or the new one, never half of one."""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path


def fsync_dir(folder: Path) -> None:
    # The rename is durable only once the folder's entry is on disk.
    with contextlib.suppress(OSError):
        fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


@contextlib.contextmanager
def atomic_path(path: Path | str) -> Iterator[Path]:
    """A temporary sibling of ``path`` with the same suffix (SB3 and matplotlib add or
    read the suffix), renamed over ``path`` once the block succeeds; removed if it fails."""
    path = Path(path)
    tmp = path.with_name(f".{path.stem}.{os.getpid()}.partial{path.suffix}")
    try:
        yield tmp
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, path)
        fsync_dir(path.parent)
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()


def write_text(path: Path | str, text: str) -> None:
    """``Path.write_text``, crash-safe."""
    with atomic_path(path) as tmp:
        tmp.write_text(text)


def write_bytes(path: Path | str, data: bytes) -> None:
    """``Path.write_bytes``, crash-safe."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)


def emit_report(path: Path | str | None, markdown: str, data: object) -> None:
    """Prints ``markdown`` and, where ``path`` is given, writes it with ``data``
    (:func:`write_report`): the ending of every analysis command."""
    import sys

    sys.stdout.write(markdown if markdown.endswith("\n") else markdown + "\n")
    if path is not None:
        write_report(path, markdown, data)


def write_report(path: Path | str, markdown: str, data: object) -> None:
    """A report: ``markdown`` at ``path`` and ``data`` as JSON beside it (``.json``),
    the folder made if needed, each file crash-safe."""
    import json

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_text(path.with_suffix(".json"), json.dumps(data, indent=1))
    write_text(path, markdown)
