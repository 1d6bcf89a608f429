"""Where lkbench writes: every output path is made, checked and written here.

The rules (README, "Outputs"; the bounds: ``docs/limits.md``):

- a name that becomes a folder name (a scenario's or sweep's ``name``) is a
  :data:`Name`: letters, digits, ``_``, ``-`` and ``.``, starting with a letter or digit,
  at most ``MAX_NAME_LENGTH`` characters; a controller or plant name is mapped to one by
  :func:`folder_name`;
- every output path is made by :func:`output_path`: inside its output folder (``--out``),
  from single path components, with no symbolic link below the output folder;
- a file is written under a fresh, unpredictable name beside its final one and moved into
  place when complete (:func:`atomic_file`); ``os.replace`` replaces a link at the final
  name instead of following it, and a failure removes the temporary file;
- a folder that lkbench replaces as a whole (a run folder, a J-turn or manoeuvre folder)
  holds the marker file ``MARKER``; an existing folder without it is replaced only if it
  is empty, and never deleted;
- files and folders get the modes of ``open``/``mkdir`` (0o666/0o777 less the umask);
- one sweep at a time per output folder (:class:`OutputLock`).

A write that fails for the system's reasons (a full disk, a size limit, an I/O error)
raises :class:`~lkbench.errors.WriteFailed` (exit 1) naming the file.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import hashlib
import os
import re
import secrets
import shutil
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import IO, Annotated

from pydantic import AfterValidator

from lkbench.errors import LkbenchError, WriteFailed

MAX_NAME_LENGTH = 64
"""Longest scenario or sweep name [characters] (docs/limits.md)."""
MARKER = ".lkbench"
"""The file that marks a folder as lkbench's own, to be replaced when written again."""
LOCK_FILE = ".lkbench.lock"
_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]*")
_UNSAFE = re.compile(r"[^A-Za-z0-9_.-]")
_MAX_COMPONENT_BYTES = 255
"""A path component's limit on Linux and macOS file systems."""


def check_name(name: str) -> str:
    """Return ``name`` if it can name an output folder; else raise ValueError saying why."""
    if not _NAME.fullmatch(name):
        raise ValueError("must be letters, digits, '_', '-' or '.', starting with a letter "
                         "or digit (it names an output folder)")
    if len(name) > MAX_NAME_LENGTH:
        raise ValueError(f"must be at most {MAX_NAME_LENGTH} characters (it names an output "
                         f"folder; {len(name)} given)")
    return name


Name = Annotated[str, AfterValidator(check_name)]
"""A validated name of an output folder (pydantic type of ``name`` keys)."""


def folder_name(name: str) -> str:
    """The folder name of a controller or plant (a plugin is named ``module:attribute``).

    Characters other than letters, digits, ``_``, ``-`` and ``.`` become ``_``; a name that
    is still not a :data:`Name` (too long, or made of dots) is shortened and given a hash
    of the original, so that it stays one folder inside the output folder.
    """
    text = _UNSAFE.sub("_", name)
    if len(text) <= MAX_NAME_LENGTH and _NAME.fullmatch(text):
        return text
    digest = hashlib.sha256(name.encode("utf-8", "surrogatepass")).hexdigest()[:12]
    stem = text.lstrip("._-")[: MAX_NAME_LENGTH - len(digest) - 1] or "x"
    return f"{stem}_{digest}"


def check_output_folder(root: Path, option: str = "--out") -> None:
    """A one-line error now, before any work, if ``root`` cannot take lkbench's outputs.

    ``root`` need not exist (it is created when the first output is written); nothing is
    created here.
    """
    if root.is_symlink() and not root.exists():
        raise LkbenchError(f"{option}: {root}: is a broken symbolic link")
    if root.exists():
        if not root.is_dir():
            raise LkbenchError(f"{option}: {root}: is a file, not a folder")
        if not _writable(root):
            raise LkbenchError(f"{option}: {root}: folder is not writable")
        return
    ancestor = root.absolute().parent
    while not ancestor.exists():
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise LkbenchError(f"{option}: {root}: cannot create it, {ancestor} is a file")
    if not _writable(ancestor):
        raise LkbenchError(f"{option}: {root}: cannot create it, {ancestor} is not writable")


def check_output_file(path: Path, option: str = "--out") -> None:
    """A one-line error now if a file cannot be written at ``path``."""
    if path.is_dir():
        raise LkbenchError(f"{option}: {path}: is a folder; give a file name")
    check_output_folder(path.parent, option)


def _writable(folder: Path) -> bool:
    """Whether files can be created in ``folder`` (``access(2)``: the permission bits,
    also for root on a read-only mount)."""
    return os.access(folder, os.W_OK | os.X_OK)


def output_path(root: Path, *parts: str) -> Path:
    """``root/part/...``: each part one file or folder name, and no symbolic link below
    ``root`` (the user's own ``root`` may itself be a link)."""
    path = root
    for part in parts:
        if (not part or part in (".", "..") or "/" in part or "\0" in part
                or len(os.fsencode(part)) > _MAX_COMPONENT_BYTES):
            raise LkbenchError(f"{root}: {part!r} cannot be a file or folder name")
        path = path / part
        if path.is_symlink():
            raise _link_error(path)
    return path


def _link_error(path: Path) -> LkbenchError:
    return LkbenchError(f"{path}: is a symbolic link; lkbench does not write through links "
                        "inside its output folder (remove it)")


def make_folder(folder: Path) -> None:
    """Create ``folder`` and its parents (mode 0o777 less the umask)."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise LkbenchError(f"{folder}: a file is in the way of an output folder") from None
    except OSError as exc:
        raise WriteFailed(f"{folder}: cannot create the folder ({exc.strerror})") from None


@contextlib.contextmanager
def atomic_file(path: Path) -> Iterator[Path]:
    """Yield a new empty file beside ``path`` to write; when the block ends without an
    exception it replaces ``path``, else it is removed.

    The temporary name keeps ``path``'s suffix (writers pick the format from it) and is
    created exclusively (``O_EXCL``: a link there is not followed).
    """
    make_folder(path.parent)
    staging = _create_exclusive(path)
    try:
        yield staging
        os.replace(staging, path)
    except BaseException as exc:
        with contextlib.suppress(FileNotFoundError):
            staging.unlink()
        if isinstance(exc, OSError):
            raise WriteFailed(f"{path}: cannot write ({exc.strerror or exc})") from None
        raise


def _create_exclusive(path: Path) -> Path:
    """A new empty file beside ``path`` under an unpredictable temporary name."""
    return _claim_fresh(
        path, lambda: path.with_name(f".{path.stem}.{secrets.token_hex(4)}.tmp{path.suffix}"),
        lambda staging: os.close(os.open(staging, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)))


def _claim_fresh(target: Path, candidate: Callable[[], Path],
                 create: Callable[[Path], object]) -> Path:
    """The first ``candidate()`` name that ``create`` makes anew (it must fail with
    FileExistsError on a name taken); a refused write of ``target`` is ``WriteFailed``."""
    for _ in range(100):
        name = candidate()
        try:
            create(name)
            return name
        except FileExistsError:
            continue
        except OSError as exc:
            raise WriteFailed(f"{target}: cannot write ({exc.strerror})") from None
    raise WriteFailed(f"{target}: cannot find a free temporary name")  # pragma: no cover


def write_text(path: Path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    with atomic_file(path) as staging:
        staging.write_text(text, encoding="utf-8")


def copy_file(source: Path, path: Path) -> None:
    """Copy the file ``source`` to ``path`` atomically."""
    with atomic_file(path) as staging:
        shutil.copyfile(source, staging)


def is_replaceable(folder: Path) -> bool:
    """Whether ``folder`` is a folder (not a link) that is empty or that lkbench marked as
    its own: replacing it loses nothing of the user's."""
    if not folder.is_dir() or folder.is_symlink():
        return False
    marker = folder / MARKER
    return (marker.is_file() and not marker.is_symlink()) or not any(folder.iterdir())


def check_replaceable(target: Path) -> None:
    """A one-line error if ``target`` exists and is not a folder lkbench may replace, or
    if a file stands where one of its parent folders would be."""
    ancestor = target.parent
    while not ancestor.exists() and ancestor != ancestor.parent:
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise LkbenchError(f"{ancestor}: is a file where lkbench needs a folder; move it away "
                           "or choose another --out")
    if (target.exists() or target.is_symlink()) and not is_replaceable(target):
        raise LkbenchError(f"{target}: exists and was not written by lkbench (no {MARKER} "
                           "file in it); not replaced: move it away or choose another --out")


def write_directory_atomically(target: Path, fill: Callable[[Path], None]) -> None:
    """Let ``fill`` write into a fresh folder beside ``target``, then move it to ``target``.

    The new folder holds the marker ``MARKER``. A failure inside ``fill`` leaves
    ``target`` untouched and no temporary folder; an existing ``target`` is replaced only
    if it is empty or lkbench marked it as its own (:func:`check_replaceable`), and only
    once the new one is complete.
    """
    check_replaceable(target)
    make_folder(target.parent)
    staging = _fresh_folder(target, "new")
    try:
        (staging / MARKER).write_text("written by lkbench, which replaces this folder when "
                                      "it writes it again\n", encoding="utf-8")
        fill(staging)
        if target.exists():
            retired = _fresh_folder(target, "old")
            os.replace(target, retired / target.name)
            os.replace(staging, target)
            shutil.rmtree(retired)
        else:
            os.replace(staging, target)
    except BaseException as exc:
        shutil.rmtree(staging, ignore_errors=True)
        if isinstance(exc, OSError):
            raise WriteFailed(f"{target}: cannot write ({exc.strerror or exc})") from None
        raise


def _fresh_folder(target: Path, kind: str) -> Path:
    """A new folder beside ``target``; mode 0o777 less the umask (mkdtemp would give 0o700)."""
    return _claim_fresh(
        target, lambda: target.with_name(f".{target.name}.{kind}.{secrets.token_hex(4)}"),
        Path.mkdir)


def open_no_follow(path: Path, mode: str) -> IO[bytes]:
    """Open lkbench's own file ``path`` ("rb" or "ab+"), refusing a symbolic link there.

    A missing file is created by "ab+" (mode 0o666 less the umask); "ab+" is unbuffered,
    so that every write reaches the file (or fails) at once.
    """
    flags = {"rb": os.O_RDONLY, "ab+": os.O_RDWR | os.O_APPEND | os.O_CREAT}[mode]
    try:
        fd = os.open(path, flags | os.O_NOFOLLOW, 0o666)
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise _link_error(path) from None
        if isinstance(exc, FileNotFoundError):
            raise
        raise WriteFailed(f"{path}: cannot open ({exc.strerror})") from None
    return os.fdopen(fd, mode, buffering=0 if "+" in mode else -1)


class OutputLock:
    """An exclusive lock on an output folder, held while a sweep writes there.

    ``LOCK_FILE`` in the folder is locked with ``flock``; the system releases the lock
    when the process ends in any way (a SIGKILL too), so a lock is never stale. The file
    holds the process id of the holder, for the message of the one refused.
    """

    def __init__(self, folder: Path) -> None:
        self.path = output_path(folder, LOCK_FILE)
        self._file: IO[bytes] | None = None

    def __enter__(self) -> OutputLock:
        make_folder(self.path.parent)
        file = open_no_follow(self.path, "ab+")
        try:
            fcntl.flock(file.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            file.seek(0)
            holder = file.read(32).decode("ascii", "replace").strip() or "?"
            file.close()
            raise LkbenchError(f"{self.path.parent}: another lkbench sweep (process {holder}) "
                               "is writing this output folder; wait for it to finish or "
                               "choose another output folder") from None
        file.truncate(0)
        file.write(f"{os.getpid()}\n".encode())
        file.flush()
        self._file = file
        return self

    def __exit__(self, *exc: object) -> None:
        if self._file is not None:
            self._file.close()  # closing releases the lock
            self._file = None
