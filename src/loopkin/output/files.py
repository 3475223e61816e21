"""Atomic, no-clobber file output shared by every writer."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any

from loopkin.errors import InvalidInput, OutputExists

_HINT = "pass --force to overwrite it or choose another path"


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
        raise OutputExists(parameter, str(path), _HINT)
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise InvalidInput(parameter, f"folder {folder} does not exist", "a path in an existing folder")
    fd, tmp_name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=folder)
    tmp = Path(tmp_name)
    try:
        with os.fdopen(fd, "wb") if binary else os.fdopen(fd, "w", newline="", encoding="utf-8") as handle:
            write(handle)
            handle.flush()
            os.fsync(handle.fileno())
        os.chmod(tmp, 0o644)
        if overwrite:
            os.replace(tmp, path)
        else:
            _move_no_clobber(tmp, path, parameter)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def _move_no_clobber(tmp: Path, path: Path, parameter: str) -> None:
    """Move ``tmp`` to ``path`` unless ``path`` exists, even if it appeared after the first check: a hard link fails
    on an existing name (falls back to a checked ``os.replace`` where the file system has no hard links)."""
    try:
        os.link(tmp, path)
    except FileExistsError:
        raise OutputExists(parameter, str(path), _HINT) from None
    except OSError:
        if path.exists():
            raise OutputExists(parameter, str(path), _HINT) from None
        os.replace(tmp, path)


def atomic_write_text(path: Path, text: str, *, parameter: str, overwrite: bool = False) -> Path:
    """:func:`atomic_write` of a string."""
    return atomic_write(path, lambda handle: handle.write(text), parameter=parameter, overwrite=overwrite)
