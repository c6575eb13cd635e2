"""Shared command-line plumbing: one-line errors for user mistakes, atomic writes."""

from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path
from typing import Callable

from motorjax.schema import ConfigError


class UsageError(ValueError):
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
    """Run ``main`` and turn user mistakes into ``error: …`` on stderr, exit code 2."""
    try:
        return main(argv)
    except (ConfigError, UsageError, FileNotFoundError, KeyError, ValueError) as exc:
        msg = exc.args[0] if isinstance(exc, KeyError) and exc.args else str(exc)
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
