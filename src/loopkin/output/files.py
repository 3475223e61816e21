"""Atomic, no-clobber file output shared by every writer.

:func:`atomic_write` guarantees that the target is either untouched or complete:

- the content goes to a temporary file beside the target, named ``.NAME.PID.RANDOM.loopkin-tmp``, which is moved in
  place only once fully written and flushed; any failure (a full disk, a file-size limit, a read-only folder, an
  interrupt) removes it and raises :class:`~loopkin.errors.OutputError` (path and OS reason) or lets the interrupt
  through. A temporary file left by a process that was killed outright (SIGKILL, power loss) is removed by the next
  write into the same folder, once its process is gone (and the file is :data:`STALE_AFTER` seconds old);
- an existing target is refused with :class:`~loopkin.errors.OutputExists` unless ``overwrite``; anything that is
  not a regular file (a device, a FIFO, a socket, a folder) is never replaced, even with ``overwrite``;
- a new file gets the mode the process's umask gives (0666 & ~umask); a replaced file keeps its mode.

:data:`STDOUT` (``"-"``) as the path writes to standard output instead (:func:`write_output`).
"""

from __future__ import annotations

import contextlib
import errno
import os
import re
import secrets
import shutil
import stat
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

from loopkin.errors import InvalidInput, OutputError, OutputExists

#: The path that means standard output.
STDOUT = "-"
#: Suffix of loopkin's temporary files (so that stale ones can be told from anything else).
TMP_SUFFIX = ".loopkin-tmp"
#: A temporary file is stale once its process is gone and it is at least this old [s].
STALE_AFTER = 5.0
_TMP_PATTERN = re.compile(r"^\..*\.(\d+)\.[0-9a-f]{8}" + re.escape(TMP_SUFFIX) + "$")
#: Longest part of the target's name kept in the temporary name (file names are limited to 255 bytes).
_NAME_KEEP = 180


def _reason(error: OSError) -> str:
    return error.strerror or (errno.errorcode.get(error.errno or 0) if error.errno else None) or str(error)


def _kind(mode: int) -> str:
    kinds = (
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
        (stat.S_ISFIFO, "a FIFO"),
        (stat.S_ISSOCK, "a socket"),
        (stat.S_ISDIR, "a directory"),
    )
    return next((name for test, name in kinds if test(mode)), "not a regular file")


def remove_stale_temporaries(folder: Path) -> list[Path]:
    """Remove loopkin temporary files and folders (:func:`temporary_folder`) in ``folder`` whose writing process no
    longer exists and that are at least :data:`STALE_AFTER` s old; returns what was removed. Those of live
    processes (or of other users' processes, which cannot be told apart) are kept, and so is anything else."""
    removed: list[Path] = []
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return removed
    now = time.time()
    for entry in entries:
        match = _TMP_PATTERN.match(entry.name)
        if match is None:
            continue
        pid = int(match.group(1))
        try:
            os.kill(pid, 0)
            continue  # alive (or recycled by another process: keep it, harmless)
        except ProcessLookupError:
            pass
        except (PermissionError, OverflowError):
            continue
        try:
            if now - entry.stat(follow_symlinks=False).st_mtime < STALE_AFTER:
                continue
            if entry.is_dir(follow_symlinks=False):
                shutil.rmtree(entry.path)
            elif entry.is_file(follow_symlinks=False):
                os.unlink(entry.path)
            else:
                continue
            removed.append(Path(entry.path))
        except OSError:
            continue
    return removed


def temporary_folder(path: Path, parameter: str) -> Path:
    """A new, empty folder beside ``path`` named ``.NAME.PID.RANDOM.loopkin-tmp`` (mode 0700), for output that is
    a folder (written inside, then renamed); stale ones of killed processes are removed first
    (:func:`remove_stale_temporaries`). :class:`OutputError` when the OS refuses (a read-only folder…)."""
    folder = path.parent if str(path.parent) else Path(".")
    remove_stale_temporaries(folder)
    work = _tmp_name(path)
    try:
        os.mkdir(work, 0o700)
    except OSError as error:
        raise OutputError(parameter, str(path), _reason(error)) from None
    return work


def _existing(path: Path, parameter: str, overwrite: bool) -> os.stat_result | None:
    """The target's status when it exists (a regular file the caller may replace), else None."""
    try:
        status = os.stat(path)
    except FileNotFoundError:
        if os.path.lexists(path):  # a dangling symlink: replacing it would write somewhere unexpected
            raise InvalidInput(parameter, f"{path} is a broken symbolic link", "a regular file path") from None
        return None
    except OSError as error:
        raise OutputError(parameter, str(path), _reason(error)) from None
    if stat.S_ISDIR(status.st_mode):
        raise InvalidInput(parameter, f"{path} is a directory", "a file path")
    if not stat.S_ISREG(status.st_mode):
        raise InvalidInput(
            parameter,
            f"{path} is {_kind(status.st_mode)}, which loopkin does not replace",
            f"a regular file path (or {STDOUT} for standard output)",
        )
    if not overwrite:
        raise OutputExists(parameter, str(path))
    return status


@dataclass
class Staged:
    """One output written in full to its temporary file ``tmp`` beside ``path``, not yet moved in place."""

    path: Path
    tmp: Path
    parameter: str
    overwrite: bool
    backup: Path | None = None
    placed: bool = False

    def commit(self, *, keep_backup: bool = False) -> None:
        """Move the file in place (no-clobber unless ``overwrite``). ``keep_backup``: a file it replaces stays
        linked at :attr:`backup` until :meth:`forget`, so that :meth:`undo` can put it back."""
        path = self.path
        try:
            if self.overwrite:
                existing = _existing(path, self.parameter, self.overwrite)  # still a regular file (or gone)
                if keep_backup and existing is not None:
                    self.backup = _tmp_name(path)
                    try:
                        os.link(path, self.backup)
                    except OSError:  # a file system without hard links: a copy
                        shutil.copy2(path, self.backup)
                os.replace(self.tmp, path)
            else:
                _move_no_clobber(self.tmp, path, self.parameter)
            self.placed = True
        except OSError as error:
            raise OutputError(self.parameter, str(path), _reason(error)) from None
        finally:
            self.discard()
            if not self.placed:
                self.forget()  # the file it would have replaced is still in place

    def undo(self) -> None:
        """Take back a committed file: the replaced one back in place, or a new one removed."""
        if not self.placed:
            return
        with contextlib.suppress(OSError):
            if self.backup is not None:
                os.replace(self.backup, self.path)
                self.backup = None
            else:
                self.path.unlink()
        self.placed = False

    def forget(self) -> None:
        """Drop the backup of a replaced file (the transaction is complete)."""
        if self.backup is not None:
            with contextlib.suppress(OSError):
                self.backup.unlink()
            self.backup = None

    def discard(self) -> None:
        """Remove the temporary file (if still there)."""
        with contextlib.suppress(OSError):
            self.tmp.unlink(missing_ok=True)


def _tmp_name(path: Path) -> Path:
    folder = path.parent if str(path.parent) else Path(".")
    return folder / f".{path.name[:_NAME_KEEP]}.{os.getpid()}.{secrets.token_hex(4)}{TMP_SUFFIX}"


def stage(
    path: Path, write: Callable[[IO[Any]], object], *, parameter: str, overwrite: bool = False, binary: bool = False
) -> Staged:
    """Write ``path``'s content in full to a temporary file beside it (the checks of :func:`atomic_write`); the
    caller commits (:meth:`Staged.commit`) or discards it. A failure leaves nothing behind."""
    path = Path(path)
    existing = _existing(path, parameter, overwrite)
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise InvalidInput(parameter, f"folder {folder} does not exist", "a path in an existing folder")
    remove_stale_temporaries(folder)
    tmp = _tmp_name(path)
    created = False
    try:
        # 0o666: the kernel applies the umask, as for any file the user creates; a replaced file keeps its mode.
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_CLOEXEC, 0o666)
        created = True
        if existing is not None:
            os.fchmod(fd, stat.S_IMODE(existing.st_mode))
        with os.fdopen(fd, "wb") if binary else os.fdopen(fd, "w", newline="", encoding="utf-8") as handle:
            write(handle)
            handle.flush()
            os.fsync(handle.fileno())
    except OSError as error:
        if created:
            with contextlib.suppress(OSError):
                tmp.unlink(missing_ok=True)
        raise OutputError(parameter, str(path), _reason(error)) from None
    except BaseException:
        if created:
            with contextlib.suppress(OSError):
                tmp.unlink(missing_ok=True)
        raise
    return Staged(path, tmp, parameter, overwrite)


def atomic_write(
    path: Path, write: Callable[[IO[Any]], object], *, parameter: str, overwrite: bool = False, binary: bool = False
) -> Path:
    """Write a file through ``write(handle)`` so that ``path`` is either untouched or complete (see the module).

    Raises :class:`OutputExists` for an existing file without ``overwrite``, :class:`InvalidInput` for a target that
    is not a regular file or a folder that does not exist, :class:`OutputError` when the OS refuses the write.
    """
    staged = stage(path, write, parameter=parameter, overwrite=overwrite, binary=binary)
    staged.commit()
    return staged.path


class OutputSet:
    """The outputs of one command as one transaction: every file is written in full first (:meth:`add`), then all
    are moved in place (:meth:`commit`); a failure anywhere leaves none of them, and every file they would have
    replaced as it was.

    Example::

        with OutputSet() as outputs:
            outputs.add(Path("c.csv"), write_csv, parameter="csv")
            outputs.add(Path("c.png"), write_png, parameter="figure", binary=True)
        # both written, or neither (and the error names the output that failed)
    """

    def __init__(self) -> None:
        self._staged: list[Staged] = []

    def add(
        self,
        path: Path,
        write: Callable[[IO[Any]], object],
        *,
        parameter: str,
        overwrite: bool = False,
        binary: bool = False,
    ) -> None:
        """Stage one output (:func:`stage`); nothing is in place before :meth:`commit`."""
        self._staged.append(stage(path, write, parameter=parameter, overwrite=overwrite, binary=binary))

    def commit(self) -> list[Path]:
        """Move every staged output in place; on a failure take back those already moved and re-raise."""
        done: list[Staged] = []
        try:
            for staged in self._staged:
                staged.commit(keep_backup=True)
                done.append(staged)
        except BaseException:
            for staged in reversed(done):
                staged.undo()
            self.discard()
            raise
        for staged in done:
            staged.forget()
        self._staged = []
        return [s.path for s in done]

    def discard(self) -> None:
        """Remove every staged temporary file."""
        for staged in self._staged:
            staged.discard()
        self._staged = []

    def __enter__(self) -> OutputSet:
        return self

    def __exit__(self, kind: type[BaseException] | None, error: BaseException | None, trace: Any) -> None:
        if kind is None:
            self.commit()
        else:
            self.discard()


def _move_no_clobber(tmp: Path, path: Path, parameter: str) -> None:
    """Move ``tmp`` to ``path`` unless ``path`` exists, even if it appeared after the first check: a hard link fails
    on an existing name (falls back to a checked ``os.replace`` where the file system has no hard links)."""
    try:
        os.link(tmp, path)
    except FileExistsError:
        raise OutputExists(parameter, str(path)) from None
    except OSError as error:
        if error.errno not in (errno.EPERM, errno.ENOTSUP, errno.EOPNOTSUPP, errno.EMLINK):
            raise
        if os.path.lexists(path):
            raise OutputExists(parameter, str(path)) from None
        os.replace(tmp, path)


def write_output(
    path: Path | str,
    write: Callable[[IO[Any]], object],
    *,
    parameter: str,
    overwrite: bool = False,
    binary: bool = False,
) -> str:
    """:func:`atomic_write`, or ``write`` on standard output when ``path`` is :data:`STDOUT`. Returns where it
    went. A failing standard output raises :class:`OutputError` naming ``stdout``."""
    if str(path) != STDOUT:
        return str(atomic_write(Path(path), write, parameter=parameter, overwrite=overwrite, binary=binary))
    try:
        handle: IO[Any] = sys.stdout.buffer if binary else sys.stdout
        write(handle)
        handle.flush()
    except BrokenPipeError:
        raise
    except OSError as error:
        raise OutputError(parameter, "standard output", _reason(error)) from None
    return "standard output"


def atomic_write_text(path: Path, text: str, *, parameter: str, overwrite: bool = False) -> Path:
    """:func:`atomic_write` of a string."""
    return atomic_write(path, lambda handle: handle.write(text), parameter=parameter, overwrite=overwrite)
