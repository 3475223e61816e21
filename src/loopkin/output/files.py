"""Atomic, no-clobber file output shared by every writer."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any

from loopkin.errors import InvalidInput, OutputExists


def atomic_write(
    path: Path, write: Callable[[IO[Any]], object], *, parameter: str, overwrite: bool = False, binary: bool = False
) -> Path:
    """Write a file through ``write(handle)`` so that ``path`` is either untouched or complete.

    The content goes to a temporary file in the same folder, which replaces ``path`` only once it is fully
    written and flushed. An existing ``path`` is refused with :class:`OutputExists` unless ``overwrite``.
    """
    path = Path(path)
    if path.is_dir():
        raise InvalidInput(parameter, f"{path} is a directory", "a file path")
    if path.exists() and not overwrite:
        raise OutputExists(parameter, str(path), "pass --force to overwrite it or choose another path")
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise InvalidInput(parameter, f"folder {folder} does not exist", "a path in an existing folder")
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=folder)
    try:
        with os.fdopen(fd, "wb") if binary else os.fdopen(fd, "w", newline="", encoding="utf-8") as handle:
            write(handle)
            handle.flush()
            os.fsync(handle.fileno())
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def atomic_write_text(path: Path, text: str, *, parameter: str, overwrite: bool = False) -> Path:
    """:func:`atomic_write` of a string."""
    return atomic_write(path, lambda handle: handle.write(text), parameter=parameter, overwrite=overwrite)
