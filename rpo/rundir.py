"""One run = one output directory, published atomically, never at the cost of someone else's files.

Everything is written into a hidden temporary sibling of the target folder, which is renamed into place only
when the run succeeded; a failed or interrupted run leaves nothing behind (not even the parent folders it
created).  Every published run folder holds a marker file :data:`MARKER`; a folder may only be replaced when it
holds that marker (a previous rpo run) or is empty — anything else (a project folder, a file, the working
directory or one of its parents) is refused unless ``force`` is set.  The previous run is kept until the new one
is complete, and the swap itself is shielded from SIGINT/SIGTERM.

:func:`check_out` does all the checks without writing anything, so that the CLI can refuse an unusable ``--out``
before any computation; :func:`run_directory` repeats them when it is entered.
"""

from __future__ import annotations

import errno
import fcntl
import json
import os
import platform
import shutil
import signal
import tempfile
import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from rpo.errors import GoalsNotMet, Interrupted, OutputError, RpoWarning

#: name of the marker file written into every published run folder
MARKER = ".rpo-run"

#: set by the CLI's ``--force``: replace a non-empty folder (or a file) that is not an rpo run folder
FORCE: ContextVar[bool] = ContextVar("rpo_rundir_force", default=False)

#: the files and folders the running command reads (:func:`note_input`); None: not collected (library use)
INPUTS: ContextVar[list[Path] | None] = ContextVar("rpo_rundir_inputs", default=None)

#: errors of a full or read-only file system while the results are written: named with the output folder
_WRITE_ERRNOS = {errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EROFS}

#: the output folders this process holds the lock of: absolute path -> open lock file descriptor
_LOCKS: dict[Path, int] = {}
#: the option (or field) that named each locked output folder, for the messages of :func:`note_input`
_LOCK_OPTION: dict[Path, tuple[str, str]] = {}

_SHIELDED = {signal.SIGINT, signal.SIGTERM, signal.SIGHUP}

#: signals received while a command runs (recorded by the CLI's handlers): a run that received one is never
#: published, even when a library swallowed the exception raised for it (CasADi turns a KeyboardInterrupt inside
#: an Ipopt callback into an Ipopt failure status)
_RECEIVED: list[int] = []


def record_signal(signum: int) -> None:
    """Note that SIGINT/SIGTERM/SIGHUP arrived: no run directory is published from now on (:func:`clear_signals`)."""
    _RECEIVED.append(int(signum))


def received_signal() -> int | None:
    """The first signal recorded by :func:`record_signal`, or None."""
    return _RECEIVED[0] if _RECEIVED else None


def clear_signals() -> None:
    """Forget the recorded signals (at the start of a command)."""
    _RECEIVED.clear()


def _refuse_if_interrupted() -> None:
    sig = received_signal()
    if sig is not None:
        raise KeyboardInterrupt if sig == signal.SIGINT else Interrupted(sig)


def is_run_folder(path: Path) -> bool:
    """True when ``path`` is a folder published by a previous rpo run.

    It holds :data:`MARKER`, or (runs of rpo before the marker existed) a ``summary.json`` that names the rpo
    version it was written by.
    """
    if not path.is_dir():
        return False
    if (path / MARKER).is_file():
        return True
    try:
        return "rpo" in json.loads((path / "summary.json").read_text()).get("versions", {})
    except (OSError, ValueError, AttributeError):
        return False


def note_input(path: Path | str) -> None:
    """Note that the running command reads ``path`` (a file or folder): no output folder may hold it.

    A no-op unless a command collects its inputs (:data:`INPUTS`, set by the CLI).  An input read after its
    command claimed the output folder (:func:`claim_out`) is checked at once, so that a file named inside a
    problem (a rail of an earlier run) is refused before anything is computed.

    Raises
    ------
    OutputError
        ``path`` lies inside an output folder this process holds.
    """
    inputs = INPUTS.get()
    if inputs is None or not str(path):
        return
    real = Path(os.path.realpath(Path(path).expanduser()))
    inputs.append(real)
    for out, (option, given) in _LOCK_OPTION.items():
        if _holds(out.resolve(), real):
            raise _input_error(option, given, real)


def missing_reason(path: Path) -> str:
    """Why ``path`` cannot be opened though it was named: a symbolic link loop, a dangling link, or nothing there."""
    if path.is_symlink() or any(p.is_symlink() for p in path.parents):
        try:
            path.resolve(strict=True)
        except RuntimeError:  # Python < 3.13 reports a loop so
            return "a symbolic link loop"
        except OSError as e:
            return "a symbolic link loop" if e.errno == errno.ELOOP else "a symbolic link to nothing"
    return "no such file"


def _holds(folder: Path, real: Path) -> bool:
    return real == folder or folder in real.parents


def _input_error(option: str, given: str, inside: Path) -> OutputError:
    return OutputError(
        f"{option} {given!r} holds {inside}, an input of this command; a run replaces its whole output folder, "
        f"so the input would be lost: choose another {option} (--force does not change this)"
    )


def _input_inside(real: Path) -> Path | None:
    """The first noted input that is ``real`` or lies inside it, or None."""
    for p in INPUTS.get() or ():
        if _holds(real, p):
            return p
    return None


def _nearest_existing(path: Path) -> Path:
    p = path
    while not p.exists() and p != p.parent:
        p = p.parent
    return p


def check_out(out: Path | str, option: str = "--out", force: bool | None = None) -> Path:
    """Check that a run may be published at ``out``; nothing is written.

    Parameters
    ----------
    out : Path or str
        Target folder of the run.
    option : str
        Name used for ``out`` in messages (the CLI option or YAML field).
    force : bool, optional
        Replace a non-empty folder or a file that is not an rpo run; default: the :data:`FORCE` context value.

    Returns
    -------
    Path
        ``out`` as an absolute path.

    Raises
    ------
    OutputError
        ``out`` is the working directory or one of its parents, the file system root, a file or a non-empty
        folder that no rpo run wrote (without ``force``), or its parent folder cannot be written.
    """
    force = FORCE.get() if force is None else force
    given = str(out)
    if not given.strip():
        raise OutputError(f"{option} '': an empty folder name; give a folder, e.g. {option} results/run1")
    out = Path(os.path.abspath(Path(out).expanduser()))
    cwd = Path.cwd().resolve()
    real = out.resolve()
    if real == real.parent or real == cwd or real in cwd.parents:
        raise OutputError(
            f"{option} {given!r} is the working directory or one of its parents; a run replaces its whole output "
            f"folder, so give a new sub-folder, e.g. {option} results/run1"
        )
    if out.is_symlink():
        raise OutputError(f"{option} {given!r} is a symbolic link; give the real folder")
    inside = _input_inside(real)
    if inside is not None:
        raise _input_error(option, given, inside)
    if out.exists() and not force:
        if not out.is_dir():
            raise OutputError(
                f"{option} {given!r} is an existing file, not a folder; choose another {option} "
                f"(or add --force to replace the file)"
            )
        if not is_run_folder(out) and any(out.iterdir()):
            raise OutputError(
                f"{option} {given!r} is a non-empty folder that no rpo run wrote (no {MARKER} marker); it would be "
                f"replaced as a whole: choose another {option} (or add --force to replace it)"
            )
    base = _nearest_existing(out.parent)
    if not base.is_dir():
        raise OutputError(f"{option} {given!r}: {base} is a file, so the folder cannot be created")
    try:  # a real write test: os.access is not reliable (root, read-only mounts, ACLs)
        probe = tempfile.mkdtemp(prefix=".rpo-write-test-", dir=base)
        os.rmdir(probe)
    except OSError as e:
        raise OutputError(f"{option} {given!r}: cannot write in {base} ({e.strerror})") from None
    return out


def claim_out(out: Path | str, option: str = "--out", force: bool | None = None) -> Path:
    """:func:`check_out`, then lock ``out`` for this process until :func:`release` (a no-op if already held).

    The lock is an advisory ``flock`` on ``.<name>.rpo-lock`` beside ``out`` (its parent folders are created
    for it, and removed again by :func:`release` when they stay empty); the kernel drops it when the process
    dies, even by SIGKILL. Holding it, the temporary folders that earlier runs into ``out`` left when they were
    killed are removed (:func:`_clear_debris`).

    Raises
    ------
    OutputError
        As :func:`check_out`, or another rpo process is writing ``out`` (its PID named).
    """
    given = str(out)
    out = check_out(out, option, force)
    if out in _LOCKS:
        return out
    created = _missing_parents(out)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        lock = out.parent / f".{out.name}.rpo-lock"
        while True:
            fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o666)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = os.pread(fd, 64, 0).decode(errors="replace").strip() or "unknown"
                os.close(fd)
                raise OutputError(
                    f"{option} {str(out)!r} is being written by another rpo run (PID {holder}); wait for it to "
                    f"end or choose another {option}"
                ) from None
            try:
                same = os.stat(lock).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
            if same:  # not a lock file its last holder removed while this process opened it
                break
            os.close(fd)
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
    except OSError as e:
        _remove_empty(created)
        raise OutputError(f"{option} {str(out)!r}: cannot create the folder ({e.strerror})") from None
    _LOCKS[out] = fd
    _LOCK_OPTION[out] = (option, given)
    _CREATED[out] = created
    _clear_debris(out)
    return out


#: the parent folders :func:`claim_out` created for each output folder (deepest first)
_CREATED: dict[Path, list[Path]] = {}


def release(out: Path | str | None = None) -> None:
    """Drop the lock of ``out`` (default: of every output folder this process holds) and remove its lock file."""
    targets = list(_LOCKS) if out is None else [Path(os.path.abspath(Path(out).expanduser()))]
    for o in targets:
        fd = _LOCKS.pop(o, None)
        _LOCK_OPTION.pop(o, None)
        if fd is None:
            continue
        try:
            (o.parent / f".{o.name}.rpo-lock").unlink()
        except OSError:
            pass
        fcntl.flock(fd, fcntl.LOCK_UN)  # also for forked workers that still hold a copy of the descriptor
        os.close(fd)
        _remove_empty(_CREATED.pop(o, []))


def _missing_parents(out: Path) -> list[Path]:
    created: list[Path] = []
    p = out.parent
    while not p.exists():
        created.append(p)
        p = p.parent
    return created


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's live process
        return True
    return True


def _clear_debris(out: Path) -> None:
    """Remove what killed runs into ``out`` left beside it; say so (an :class:`RpoWarning` each).

    Called with ``out``'s lock held, so no live rpo run is writing them: ``.<name>.tmp-<pid>-*`` of a dead PID
    is removed; ``.<name>.old-*`` (a run killed between the two renames of its swap) is put back as ``out``
    when ``out`` is missing, else removed; a temporary folder without a PID (older rpo) is only reported.
    """
    import warnings

    try:
        entries = list(out.parent.iterdir())
    except OSError:
        return
    for entry in entries:
        name = entry.name
        if name.startswith(f".{out.name}.tmp-"):
            pid_text, dash, _ = name[len(f".{out.name}.tmp-") :].partition("-")
            if not (dash and pid_text.isdigit()):
                warnings.warn(
                    f"{entry} is the temporary folder of an earlier run that did not finish; remove it",
                    RpoWarning,
                    stacklevel=2,
                )
            elif int(pid_text) == os.getpid():
                continue
            elif not _pid_alive(int(pid_text)):
                shutil.rmtree(entry, ignore_errors=True)
                warnings.warn(
                    f"removed {entry}, the temporary folder of an earlier run that was killed (PID {pid_text})",
                    RpoWarning,
                    stacklevel=2,
                )
            else:  # its PID is alive but holds no lock: reused by another program, or an rpo without locks
                warnings.warn(
                    f"{entry} is the temporary folder of an earlier run (PID {pid_text}, not an rpo run writing "
                    f"{out.name} now); remove it",
                    RpoWarning,
                    stacklevel=2,
                )
        elif name.startswith(f".{out.name}.old-") and entry.is_dir():
            if not out.exists():
                os.replace(entry, out)
                warnings.warn(
                    f"put back {out} from {entry.name}: an earlier run was killed while it replaced it",
                    RpoWarning,
                    stacklevel=2,
                )
            else:
                shutil.rmtree(entry, ignore_errors=True)


def _marker(info: dict[str, Any]) -> str:
    return json.dumps({"written_by": "rpo", "time_utc": datetime.now(UTC).isoformat(timespec="seconds"), **info})


@contextmanager
def _signals_blocked() -> Iterator[None]:
    """Defer SIGINT/SIGTERM/SIGHUP while a short critical section (folder creation, swap) runs."""
    old = signal.pthread_sigmask(signal.SIG_BLOCK, _SHIELDED)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


@contextmanager
def run_directory(out: Path | str, option: str = "--out", **info: Any) -> Iterator[Path]:
    """Yield a temporary folder; on success it replaces ``out`` atomically, on failure it is removed.

    Parameters
    ----------
    out : Path or str
        Target folder, checked with :func:`check_out` (with the :data:`FORCE` context value).
    option : str
        Name of the option or field that gave ``out`` (for messages).
    **info
        Written into the run marker (e.g. ``command="design"``).

    Notes
    -----
    A :class:`rpo.errors.GoalsNotMet` raised inside the block still publishes the results (the run completed;
    only a goal was not met) and is then re-raised. Any other exception — including KeyboardInterrupt and the
    CLI's SIGTERM exception — removes the temporary folder and the parent folders this call created, and
    leaves ``out`` as it was.
    """
    held = Path(os.path.abspath(Path(out).expanduser())) in _LOCKS  # claimed by the command before computing
    out = claim_out(out, option)
    created = _missing_parents(out)
    try:
        with _signals_blocked():
            try:
                out.parent.mkdir(parents=True, exist_ok=True)
                tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.tmp-{os.getpid()}-", dir=out.parent))
            except OSError as e:
                _remove_empty(created)
                raise OutputError(f"{option} {str(out)!r}: cannot create the folder ({e.strerror})") from None
        try:
            try:
                yield tmp
            except GoalsNotMet:
                _refuse_if_interrupted()
                _publish(tmp, out, created, info, option)
                raise
            except OSError as e:
                if e.errno in _WRITE_ERRNOS:
                    raise OutputError(
                        f"{option} {str(out)!r}: cannot write the results in {out.parent} ({e.strerror}); "
                        "nothing written"
                    ) from None
                raise
            _refuse_if_interrupted()
        except GoalsNotMet:
            raise
        except BaseException:
            with _signals_blocked():
                shutil.rmtree(tmp, ignore_errors=True)
                _remove_empty(created)
            raise
        _publish(tmp, out, created, info, option)
    finally:
        if not held:
            release(out)


def _remove_empty(created: list[Path]) -> None:
    for d in created:  # deepest first
        try:
            d.rmdir()
        except OSError:
            break


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _publish(tmp: Path, out: Path, created: list[Path], info: dict[str, Any], option: str = "--out") -> None:
    """Swap ``tmp`` into place: the old run is only removed once the new one is in place.

    The folder gets the permissions of the user's umask (a temporary folder is created ``rwx------``).
    """
    with _signals_blocked():
        try:
            (tmp / MARKER).write_text(_marker(info) + "\n")
            os.chmod(tmp, 0o777 & ~_umask())
            if out.exists() or out.is_symlink():
                old = out.with_name(f".{out.name}.old-{uuid.uuid4().hex[:8]}")
                os.replace(out, old)
                try:
                    os.replace(tmp, out)
                except OSError:
                    os.replace(old, out)
                    raise
                if old.is_dir():
                    shutil.rmtree(old, ignore_errors=True)
                else:
                    old.unlink()
            else:
                os.replace(tmp, out)
        except BaseException as e:
            shutil.rmtree(tmp, ignore_errors=True)
            _remove_empty(created)
            if isinstance(e, OSError) and e.errno in _WRITE_ERRNOS:
                raise OutputError(
                    f"{option} {str(out)!r}: cannot write the results in {out.parent} ({e.strerror}); nothing written"
                ) from None
            raise


def versions() -> dict[str, str]:
    """Versions of rpo and of the numerical libraries, for the run manifest."""
    import casadi
    import numpy
    import scipy

    import rpo

    return {
        "rpo": rpo.__version__,
        "python": platform.python_version(),
        "numpy": numpy.__version__,
        "scipy": scipy.__version__,
        "casadi": casadi.__version__,
    }


def write_json(path: Path, data: dict[str, Any]) -> None:
    """Write ``data`` as indented JSON (NaN written as null)."""

    def clean(v: Any) -> Any:
        if isinstance(v, float) and v != v:
            return None
        if isinstance(v, dict):
            return {k: clean(x) for k, x in v.items()}
        if isinstance(v, list | tuple):
            return [clean(x) for x in v]
        if hasattr(v, "item"):
            return clean(v.item())
        return v

    path.write_text(json.dumps(clean(data), indent=2) + "\n")


def write_csv(frame: Any, path: Path, digits: int = 6, chunk: int = 20_000, header: bool = True) -> None:
    """Write a pandas table as ``frame.to_csv(path, index=False, float_format=f"%.{digits}g", header=header)``
    writes it: floats to ``digits`` significant digits, missing values empty, booleans as True/False.

    Each row is one C-level ``%`` format, about four times faster than pandas' per-value formatter on the
    long-format tables (``dynamics.csv``: 25 million values).  A table whose text cells would need quoting
    (a comma, a quote, a line break) or could read as missing (``nan...``) is left to pandas.
    """
    cols = [str(c) for c in frame.columns]
    kinds = [frame[c].dtype.kind for c in frame.columns]
    text = [c for c, k in zip(frame.columns, kinds, strict=True) if k not in "fiu"]
    special = any(frame[c].astype(str).str.contains(r'[,"\n\r]|^nan', regex=True).any() for c in text) or any(
        any(ch in c for ch in ',"\n\r') for c in cols
    )
    if special:
        frame.to_csv(path, index=False, float_format=f"%.{digits}g", header=header)
        return
    row = ",".join(f"%.{digits}g" if k == "f" else "%d" if k in "iu" else "%s" for k in kinds)
    floats = "f" in kinds
    with open(path, "w", encoding="utf-8", newline="") as out:
        if header:
            out.write(",".join(cols) + "\n")
        for start in range(0, len(frame), chunk):
            part = frame.iloc[start : start + chunk]
            rows = zip(*(part[c].tolist() for c in frame.columns), strict=True)
            block = "\n".join(row % r for r in rows) + "\n"
            if floats:  # missing values: empty cells, as pandas writes them
                block = ("\n" + block).replace(",nan", ",").replace("\nnan,", "\n,")[1:]
            out.write(block)
