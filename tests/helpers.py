"""Helpers shared by the tests (on sys.path through pytest's ``pythonpath``)."""

import contextlib
import io

from motorjax.cli import run


def run_cli(main, *args):
    """Run a command line's ``main`` in-process as ``python -m`` would (one-line errors,
    exit codes from :func:`motorjax.cli.run`): (exit code, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = run(main, [str(a) for a in args])
    return code, out.getvalue(), err.getvalue()
