"""Shared command-line plumbing: one-line errors for user mistakes, atomic writes."""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Callable

from motorjax.errors import InputError


class UsageError(InputError):
    """A bad command-line value; the message says which and what was expected."""


def use_all_cpu_cores() -> None:
    """One XLA CPU device per core (``XLA_FLAGS``), so that sharded batches use every
    core. JAX reads the flag when it first creates its CPU backend, so only entry
    points call this, first thing; a library import never changes the environment."""
    flags = os.environ.get("XLA_FLAGS", "")
    if "xla_force_host_platform_device_count" not in flags:
        os.environ["XLA_FLAGS"] = (flags +
                                   f" --xla_force_host_platform_device_count={os.cpu_count() or 1}")


def run(main: Callable[[list[str] | None], int], argv: list[str] | None = None) -> int:
    """Run ``main`` and turn user mistakes (:class:`motorjax.errors.InputError`: a bad
    config, argument, file or record) and file-system faults (a missing file, an output
    folder that is read-only or full) into ``error: …`` on stderr, exit code 2. Any
    other exception is motorjax's own fault and keeps its traceback."""
    try:
        return main(argv)
    except (InputError, OSError) as exc:
        if isinstance(exc, OSError) and exc.filename is not None and exc.strerror:
            msg = f"{exc.filename}: {exc.strerror}"   # a missing input; a read-only/full folder
        else:
            msg = str(exc)
        print(f"error: {msg}", file=sys.stderr)
        return 2


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write a file atomically: a temporary file in the same folder, then rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)         # mkstemp makes 0600; outputs are for sharing
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def atomic_write_npz(path: Path, arrays: dict) -> None:
    """``np.savez`` of ``arrays`` to ``path``, written atomically (:func:`atomic_write_bytes`)."""
    import io

    import numpy as np

    buf = io.BytesIO()
    np.savez(buf, **arrays)
    atomic_write_bytes(path, buf.getvalue())


def write_state(path: Path, kind: str, version: int, payload: dict) -> None:
    """Write a job's resumable state as JSON, atomically, tagged with its ``kind`` and
    ``version`` (:func:`read_state`)."""
    atomic_write_bytes(path, json.dumps({"kind": kind, "version": version, **payload}).encode())


def read_state(path: Path, kind: str, version: int) -> dict:
    """The payload of a state file :func:`write_state` wrote. A file of another kind or
    version (another job's, or one an older motorjax wrote, whose fields differ) is an
    :class:`~motorjax.errors.InputError` naming the file: it is kept, not migrated or
    overwritten, and the job starts again only when the user removes it."""
    try:
        d = json.loads(Path(path).read_text())
    except json.JSONDecodeError as exc:
        raise InputError(f"{path}: not a motorjax state file ({exc})") from None
    found = (d.get("kind"), d.get("version")) if isinstance(d, dict) else (None, None)
    if found != (kind, version):
        raise InputError(f"{path}: a state file of kind {found[0]!r}, version {found[1]!r}, "
                         f"where this motorjax resumes {kind!r} version {version}; remove it "
                         "to start the job again, or resume with the motorjax that wrote it")
    return {k: v for k, v in d.items() if k not in ("kind", "version")}


def elapsed_logger() -> Callable[[str], None]:
    """``log(msg)`` printing ``[  12.3 s] msg`` with the time since this call, flushed:
    the progress line of every long job. One write per line, so that parts running side
    by side in threads (:mod:`motorjax.threads`) do not interleave their lines."""
    t0 = time.perf_counter()
    return lambda msg: print(f"[{time.perf_counter() - t0:6.1f} s] {msg}\n", end="",
                             flush=True)


def fresh_output_folder(path, outputs) -> Path:
    """Create the folder ``path`` and remove the ``outputs`` a previous run left there, so
    that no stale result looks current while a job runs (or after it fails)."""
    out = Path(path)
    out.mkdir(parents=True, exist_ok=True)
    for name in outputs:
        (out / name).unlink(missing_ok=True)
    return out


@contextlib.contextmanager
def output_folder(path, outputs):
    """:func:`fresh_output_folder`, then the job's block: if it fails (a write refused,
    a full disk, an interrupt), the ``outputs`` it wrote are removed again, so that no
    folder looks complete when it is not. Other files (a checkpoint) stay for a resume."""
    out = fresh_output_folder(path, outputs)
    try:
        yield out
    except BaseException:
        for name in outputs:
            (out / name).unlink(missing_ok=True)
        raise


def job_parser(prog: str, doc: str, config_help: str, default_out: str):
    """The argument parser a job on a measurement set starts from: CONFIG, ``--data``,
    ``--out`` and ``--resume``."""
    parser = argparse.ArgumentParser(prog=prog, description=doc,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("config", help=config_help)
    parser.add_argument("--data", help="measurement set folder (default: fit.data_dir)")
    parser.add_argument("--out", default=default_out, help=f"output folder (default "
                                                           f"{default_out})")
    parser.add_argument("--resume", action="store_true",
                        help="continue from the state saved in OUT")
    return parser


def data_dir_of(args, cfg) -> str:
    """``--data``, else the config's ``fit.data_dir``; a clear error if neither is set."""
    data_dir = args.data or (cfg.fit.data_dir if cfg.fit is not None else "")
    if not data_dir:
        raise UsageError(f"{args.config}: no measurement set: give --data DIR or fit.data_dir")
    return data_dir
