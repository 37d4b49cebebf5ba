"""All-or-nothing outputs: a command's files appear together at its end, or not at all.

Every file rbh writes goes to a temporary sibling first (``.<name>.XXXX.tmp``,
see :func:`rbh.results.atomic_write`).  Outside a transaction it is renamed
at once.  Inside :func:`transaction` -- the command line opens one around
every command -- the renames wait for the end of the command: if the
command fails (bad input found late, a full disk, Ctrl-C, SIGTERM), every
temporary is removed and no output appears, not even those written before
the failure (``rbh fit --plot ok.png --modal-plot bad.png`` leaves no
``ok.png``).  Output directories made for the command are removed again if
they end up empty, and a directory can be locked against a second rbh run
writing into it at the same time (:func:`lock_dir`).
"""

from __future__ import annotations

import contextlib
import errno
import os
import shutil
import signal
import tempfile
from pathlib import Path

from .errors import InputError

__all__ = [
    "MAX_MEMORY_BYTES",
    "check_memory",
    "check_writable",
    "commit",
    "declare",
    "lock_dir",
    "make_dir",
    "make_parents",
    "transaction",
    "write_error",
]

#: Working memory a single command may plan to allocate for its arrays (bytes).  Chosen well inside
#: a small machine's memory (the 2-core CI machine has 24 GiB shared by several jobs).
MAX_MEMORY_BYTES = 2 * 1024**3

_STACK: list["_Transaction"] = []

#: output locations as the user named them: absolute path -> (option, value as given), see :func:`declare`
_DECLARED: dict[str, tuple[str, str]] = {}


class _Transaction:
    def __init__(self):
        self.staged: list[tuple[Path, Path]] = []  # (temporary, final)
        self.dirs: list[Path] = []  # directories made for this command, innermost last
        self.locks: list[int] = []  # file descriptors holding flock()s


@contextlib.contextmanager
def transaction():
    """Stage every output file of the enclosed work; rename them all at the end, or remove them all."""
    t = _Transaction()
    _STACK.append(t)
    declared = dict(_DECLARED)  # the outputs named by this command are forgotten after it
    done = False
    try:
        yield t
        from .interrupt import check

        check()  # a signal that something swallowed still cancels the outputs
        with _signals_deferred():  # all renames or none: a signal now waits until they are done
            for tmp, final in t.staged:
                try:
                    _replace(tmp, final)
                except OSError as exc:  # named by the user's option and path, never by the temporary
                    raise write_error(final, exc) from None
            done = True
    finally:
        _STACK.remove(t)
        _DECLARED.clear()
        _DECLARED.update(declared)
        if not done:
            for tmp, _ in t.staged:
                if tmp.is_dir():
                    shutil.rmtree(tmp, ignore_errors=True)
                with contextlib.suppress(OSError):
                    tmp.unlink()
            for d in reversed(t.dirs):  # made for the outputs: removed if nothing else is in them
                with contextlib.suppress(OSError):
                    d.rmdir()
        for fd in t.locks:
            with contextlib.suppress(OSError):
                os.close(fd)


def commit(tmp: str | os.PathLike, final: str | os.PathLike) -> None:
    """Rename a finished temporary file onto its final name, now or at the end of the transaction.

    ``tmp`` may be a directory: it then replaces ``final`` (an earlier output directory) as a whole.
    """
    if _STACK:
        _STACK[-1].staged.append((Path(tmp), Path(final)))
    else:
        with _signals_deferred():
            _replace(Path(tmp), Path(final))


@contextlib.contextmanager
def _signals_deferred():
    """Block SIGINT, SIGTERM and SIGHUP for the enclosed renames (delivered when they are done)."""
    sigs = {getattr(signal, n) for n in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, n)}
    if not hasattr(signal, "pthread_sigmask"):  # not on Windows: the renames stay unprotected
        yield
        return
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, sigs)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


def _replace(tmp: Path, final: Path) -> None:
    """``os.replace``, also for a directory over an existing one (which ``rename`` refuses when not empty)."""
    if not (tmp.is_dir() and final.is_dir()):
        os.replace(tmp, final)
        return
    # the old directory is moved aside, the new one renamed in, the old one removed: with signals blocked
    # by the caller no state in between (neither, or a hidden old copy) outlives the command
    old = Path(tempfile.mkdtemp(prefix=f".{final.name}.old.", dir=final.parent))
    os.replace(final, old / "d")
    os.replace(tmp, final)
    shutil.rmtree(old)


def make_dir(path: str | os.PathLike, option: str) -> Path:
    """Create an output directory (and parents); inside a transaction it is removed again on failure if empty."""
    path = Path(path)
    missing = [p for p in [path, *path.parents] if not p.exists()]
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(option, str(path), f"a directory that can be created ({exc.strerror})") from None
    if _STACK:
        _STACK[-1].dirs.extend(reversed(missing))
    return path


def lock_dir(path: str | os.PathLike, option: str) -> None:
    """Refuse a directory another rbh command is writing into now (released when this command ends).

    An advisory ``flock`` on the directory itself: it needs no lock file (none is left behind) and is
    released by the kernel if the holder dies.
    """
    import fcntl

    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError as exc:
        raise InputError(option, str(path), f"a directory that can be opened ({exc.strerror})") from None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as exc:
        os.close(fd)
        if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
            raise InputError(
                option,
                str(path),
                "a directory no other rbh run is writing into (one is, now: wait for it or choose another)",
            ) from None
        raise
    if _STACK:
        _STACK[-1].locks.append(fd)
    # outside a transaction the lock lasts as long as the process


def declare(path: str | os.PathLike, option: str, value: str | None = None) -> None:
    """Note that ``path`` (a file, or a directory files are written into) is what the user named ``option``.

    A write that fails later (a full disk, a permission lost) is then reported as ``option: got
    'value', expected a writable location (...)`` (:func:`write_error`), not by a temporary's name.
    Inside a :func:`transaction` the note lasts until its end.
    """
    _DECLARED[os.path.abspath(path)] = (option, str(path) if value is None else str(value))


def write_error(path: str | os.PathLike, exc: BaseException | None = None, reason: str | None = None) -> InputError:
    """The one-line error of a failed write to ``path``, naming the option and the location the user gave.

    ``path`` is the final name of the output (or a file inside an output directory), never a temporary;
    ``reason``, or the OS error's text, says what went wrong.
    """
    if reason is None:
        reason = (getattr(exc, "strerror", None) or str(exc)) if exc is not None else "it cannot be written"
    target = os.path.abspath(path)
    option, value, inside = "output", str(path), False
    for candidate in [target, *map(str, Path(target).parents)]:
        if candidate in _DECLARED:
            option, value = _DECLARED[candidate]
            inside = candidate != target
            break
    where = f"writing {path}: " if inside else ""
    return InputError(option, value, f"a writable location ({where}{reason})")


def check_writable(path: str | os.PathLike, option: str, value: str | None = None, kind: str = "file") -> Path:
    """Refuse, before any work, an output location that cannot be written; declare it (:func:`declare`).

    ``kind``: ``"file"`` -- a file, written to a temporary sibling and renamed onto ``path`` (so its
    directory, or the nearest existing one of its missing parents, must take new files; ``path`` must
    not be a directory); ``"dir"`` -- a directory files are written into (created if missing; not an
    existing file); ``"replaced-dir"`` -- a directory replaced as a whole by a sibling (a Zarr store,
    ``rbh paper``'s output).  Whether a directory takes new files is tried, by creating and removing a
    file in it: permission bits alone do not tell (root, read-only mounts, ``/proc``).

    Raises
    ------
    InputError
        ``option: got 'value', expected a writable location (reason)``.
    """
    given = str(path) if value is None else str(value)
    p = Path(path)

    def refuse(reason: str):
        raise InputError(option, given, f"a writable location ({reason})")

    if kind == "file" and p.is_dir():
        refuse(f"{p} is a directory")
    if kind != "file" and p.exists() and not p.is_dir():
        refuse(f"{p} is a file, not a directory")
    start = p if kind == "dir" else (p.parent if str(p.parent) else Path("."))
    existing = next((a for a in [start, *start.parents] if a.exists()), Path("."))
    if not existing.is_dir():
        refuse(f"{existing} is not a directory")
    probe = existing / f".rbh-write-test-{os.getpid()}-{os.urandom(4).hex()}"
    try:
        fd = os.open(probe, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    except OSError as exc:
        refuse(f"cannot create a file in {existing}: {exc.strerror or exc}")
    os.close(fd)
    os.unlink(probe)
    declare(p, option, given)
    return p


def make_parents(path: str | os.PathLike) -> None:
    """Create the missing parent directories of the output file ``path``.

    Inside a :func:`transaction` they are removed again if the command fails and they stay empty.
    A failure is the one-line :func:`write_error` of ``path``.
    """
    parent = Path(path).parent
    missing = [p for p in [parent, *parent.parents] if not p.exists()]
    if not missing:
        return
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise write_error(path, exc) from None
    if _STACK:
        _STACK[-1].dirs.extend(reversed(missing))


def check_memory(nbytes: float, field: str, value: object, what: str) -> None:
    """Refuse work whose arrays would need more than :data:`MAX_MEMORY_BYTES` (estimated before allocating)."""
    if not nbytes <= MAX_MEMORY_BYTES:
        raise InputError(
            field,
            value,
            f"{what} needing at most {MAX_MEMORY_BYTES / 1024**3:g} GiB of memory "
            f"(this would need about {nbytes / 1024**3:.3g} GiB)",
        )
