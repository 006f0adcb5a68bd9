"""Writing files without losing what was there: a temporary file beside the target, then a rename.

What a write does to the target (docs/reliability-logs.md, "Files xcook writes"):

* a **new file** is created with the mode ``0666`` minus the umask, like any program's output;
* an **existing regular file** keeps its mode (and its owner where allowed); the new content is
  written to a temporary file beside it, flushed to disk, and renamed over it, so the path holds the
  old content or the new one, never half of either;
* a **symbolic link** is followed: the file it points to is written (the link stays a link);
* a file with **other hard links** is rewritten in place so that every name sees the new content:
  the new content is first written beside it (so a full disk is found before the file is touched),
  then copied into it; if that copy fails, the message names the temporary file that keeps the new
  content;
* a **non-regular file** (``/dev/null``, ``/dev/full``, a FIFO, a terminal) is written in place, as
  the shell's ``>`` would; a write error (``/dev/full``: no space left) is reported.

File names made from data (a participant id, a layout or trial name) go through :func:`safe_name`
and :func:`inside`, so that no data can name a file outside the output folder; :class:`UniqueNames`
keeps two of them from sharing a file.

Temporary files are named ``.<name>.<pid>.<random>.xcook-tmp``. They are removed when the write
fails, when the process gets SIGTERM or SIGHUP (the handler that the command line installs,
:func:`remove_on_signals`, removes them, then the signal takes its usual course), and at exit; a
temporary file left by a process that no longer exists (SIGKILL, power loss) is removed by the next
write beside it.
"""

from __future__ import annotations

import atexit
import contextlib
import os
import re
import secrets
import signal
import stat
import sys
import threading
from collections.abc import Callable
from pathlib import Path
from types import FrameType
from typing import IO, Any

from xcook.diagnostics import Kind, XcookError

SUFFIX = ".xcook-tmp"
_LIVE: set[str] = set()  # temporary files this process is writing
_HANDLED: set[int] = set()  # signals whose handler removes them


def _cannot(path: str | Path, err: OSError, verb: str = "write") -> XcookError:
    return XcookError(f"{path}: cannot {verb}: {err.strerror or err}", Kind.IO)


def _remove_live() -> None:
    for tmp in list(_LIVE):
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        _LIVE.discard(tmp)


def _on_signal(signum: int, frame: FrameType | None) -> None:
    _remove_live()
    signal.signal(signum, signal.SIG_DFL)
    os.kill(os.getpid(), signum)


def remove_on_signals() -> None:
    """Remove this process's temporary files on SIGTERM/SIGHUP (when nobody else handles them).
    The command line calls it once (:func:`xcook.cli.main`); a library never installs handlers in
    its host's process (a web server, a notebook, a test runner has its own)."""
    if threading.current_thread() is not threading.main_thread():
        return
    for sig in (signal.SIGTERM, getattr(signal, "SIGHUP", None)):
        if sig is None or sig in _HANDLED:
            continue
        with contextlib.suppress(ValueError, OSError):
            if signal.getsignal(sig) == signal.SIG_DFL:
                signal.signal(sig, _on_signal)
                _HANDLED.add(sig)


atexit.register(_remove_live)


def _tmp_prefix(target: Path) -> str:
    return f".{target.name[:100]}."


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:
        return True
    return True


def remove_stale(target: Path) -> list[Path]:
    """Remove temporary files beside ``target`` left by processes that no longer run."""
    removed: list[Path] = []
    prefix = _tmp_prefix(target)
    try:
        names = os.listdir(target.parent)
    except OSError:
        return removed
    for name in names:
        if not (name.startswith(prefix) and name.endswith(SUFFIX)):
            continue
        parts = name[len(prefix):-len(SUFFIX)].split(".")
        if len(parts) != 2 or not parts[0].isdigit():
            continue
        pid = int(parts[0])
        if pid == os.getpid() or _alive(pid):
            continue
        with contextlib.suppress(OSError):
            os.unlink(target.parent / name)
            removed.append(target.parent / name)
    return removed


def resolve(path: str | Path) -> Path:
    """The file a write to ``path`` changes: symbolic links followed."""
    p = Path(path)
    return Path(os.path.realpath(p)) if p.is_symlink() else p


class AtomicFile:
    """An output file being written: ``write`` then ``commit`` (or ``abort`` to leave the target
    as it was). ``text=True`` writes UTF-8 text with ``\\n`` line ends."""

    def __init__(self, path: str | Path, *, text: bool = False) -> None:
        self.path = Path(path)
        self.target = resolve(path)
        self.tmp: Path | None = None
        self._in_place = False
        self._hard_linked = False
        self._mode: int | None = None
        self._owner: tuple[int, int] | None = None
        try:
            st = os.stat(self.target)
        except FileNotFoundError:
            st = None
        except OSError as err:
            raise _cannot(path, err) from None
        if st is not None and stat.S_ISDIR(st.st_mode):
            raise XcookError(f"{path}: cannot write: it is a directory", Kind.IO)
        fd: int
        try:
            if st is not None and not stat.S_ISREG(st.st_mode):  # a device, a FIFO: in place
                self._in_place = True
                fd = os.open(self.target, os.O_WRONLY)
            else:
                if st is not None:
                    self._mode = stat.S_IMODE(st.st_mode)
                    self._owner = (st.st_uid, st.st_gid)
                    self._hard_linked = st.st_nlink > 1
                self.target.parent.mkdir(parents=True, exist_ok=True)
                remove_stale(self.target)
                fd = self._create_tmp()
        except OSError as err:
            raise _cannot(path, err) from None
        self._file: IO[Any] = os.fdopen(fd, "w", encoding="utf-8", newline="\n") if text else os.fdopen(fd, "wb")

    def _create_tmp(self) -> int:
        for _ in range(100):
            tmp = self.target.parent / f"{_tmp_prefix(self.target)}{os.getpid()}.{secrets.token_hex(4)}{SUFFIX}"
            _LIVE.add(str(tmp))  # before it exists: a signal right after its creation removes it too
            try:
                fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)  # the umask applies
            except OSError as err:
                _LIVE.discard(str(tmp))
                if isinstance(err, FileExistsError):
                    continue
                raise
            self.tmp = tmp
            return fd
        raise FileExistsError(f"no free temporary name beside {self.target}")

    def write(self, data: Any) -> None:
        try:
            self._file.write(data)
        except OSError as err:
            self.abort()
            raise _cannot(self.path, err) from None

    def commit(self) -> None:
        if self._file.closed:
            return
        try:
            self._file.flush()
            if not self._in_place:
                os.fsync(self._file.fileno())
                if self._mode is not None:
                    os.fchmod(self._file.fileno(), self._mode)
                if self._owner is not None and hasattr(os, "fchown"):
                    with contextlib.suppress(OSError):
                        os.fchown(self._file.fileno(), *self._owner)
            self._file.close()
        except OSError as err:
            self.abort()
            raise _cannot(self.path, err) from None
        if self.tmp is None:
            return
        if self._hard_linked:
            self._copy_in_place(self.tmp)
            return
        try:
            os.replace(self.tmp, self.target)
        except OSError as err:
            self.abort()
            raise _cannot(self.path, err) from None
        _LIVE.discard(str(self.tmp))

    def _copy_in_place(self, tmp: Path) -> None:
        try:
            with open(tmp, "rb") as src, open(self.target, "r+b") as dst:
                dst.truncate(0)
                while chunk := src.read(1 << 20):
                    dst.write(chunk)
                dst.flush()
                os.fsync(dst.fileno())
        except OSError as err:
            _LIVE.discard(str(tmp))  # keep it: it holds the new content
            raise XcookError(f"{self.path}: cannot write in place (it has other hard links): "
                             f"{err.strerror or err}; the new content is in {tmp}", Kind.IO) from None
        tmp.unlink(missing_ok=True)
        _LIVE.discard(str(tmp))

    def abort(self) -> None:
        with contextlib.suppress(OSError):
            self._file.close()
        if self.tmp is not None:
            self.tmp.unlink(missing_ok=True)
            _LIVE.discard(str(self.tmp))

    def __enter__(self) -> AtomicFile:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, *_: object) -> None:
        if exc_type is None:
            self.commit()
        else:
            self.abort()


def write_atomic(path: str | Path, data: str | bytes) -> None:
    """Write ``data`` to ``path`` (see the module docstring for what happens to what was there)."""
    with AtomicFile(path) as f:
        f.write(data.encode("utf-8") if isinstance(data, str) else data)


def emit(text: str, out: str | None) -> None:
    """Write ``text`` to the file ``out``, or to stdout when ``out`` is None or '-'."""
    if out is None or out == "-":
        sys.stdout.write(text if text.endswith("\n") else text + "\n")
    else:
        write_atomic(out, text if text.endswith("\n") else text + "\n")


# -- file names made from data --------------------------------------------------------------------

NAME_LENGTH = 80


def safe_name(text: str) -> str:
    """A file-name stem from data: letters, digits, ``_`` and ``-`` only (no ``/``, ``\\``, ``..``,
    spaces, line separators or a leading dot), at most :data:`NAME_LENGTH` characters, never empty."""
    return re.sub(r"[^A-Za-z0-9_-]+", "-", text).strip("-")[:NAME_LENGTH] or "unnamed"


def inside(folder: str | Path, name: str) -> Path:
    """``folder / name``, refused (:class:`XcookError`) unless it is a plain name whose file resolves
    inside ``folder`` (symbolic links followed): the last check before writing a file named by data."""
    root = Path(folder)
    path = root / name
    if Path(name).name != name or name in ("", ".", "..") or \
            not Path(os.path.realpath(path)).is_relative_to(os.path.realpath(root)):
        raise XcookError(f"{root}: refused to write {name[:100]!r}: it would not be a file inside this folder",
                         Kind.IO)
    return path


class UniqueNames:
    """File names that never collide (also on case-insensitive file systems): a stem already given
    out gets ``-2``, ``-3``, ... With a ``folder``, a name whose file is there already is taken too,
    unless ``same(path)`` says that file holds what is to be written (a second run into the same
    folder then reuses its names and never replaces another file)."""

    def __init__(self, folder: str | Path | None = None, suffix: str = "") -> None:
        self.used: set[str] = set()
        self.folder = None if folder is None else Path(folder)
        self.suffix = suffix

    def __call__(self, text: str, same: Callable[[Path], bool] | None = None) -> str:
        stem = base = safe_name(text)
        n = 1
        while stem.casefold() in self.used or not self._free(stem, same):
            n += 1
            stem = f"{base}-{n}"
        self.used.add(stem.casefold())
        return stem

    def _free(self, stem: str, same: Callable[[Path], bool] | None) -> bool:
        if self.folder is None:
            return True
        path = self.folder / f"{stem}{self.suffix}"
        return not os.path.lexists(path) or (same is not None and path.is_file() and same(path))
