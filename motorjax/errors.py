"""The base of every error that is the user's input, not the program.

:class:`InputError` is raised where a file, record, field, config key or argument is
wrong; its message names it and says what was expected. The command-line entry points
(:func:`motorjax.cli.run`) print such an error as one line, ``error: …``, and exit 2.
Every other exception is a fault of motorjax itself (a broken invariant, a numerical
failure) and keeps its traceback, so it is not mistaken for a bad input. It derives
from ``ValueError``, so code that catches ``ValueError`` still catches it.

This module imports nothing, so every module may use it.
"""


class InputError(ValueError):
    """A user's input is wrong: the message names the file, record, field, key or
    argument, and what was expected."""
