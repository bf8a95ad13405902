"""The one place where the command line turns failures into a message and an exit status.

:func:`run_command` runs a parsed command: it checks the command's outputs
(:class:`robosurvey.cli.outputs.Outputs`), calls the handler, writes the outputs when the
handler returns 0, and turns every expected exception into one line on standard error,
``robosurvey: error: <message>``, with exit status 2:

- the project's own errors (:class:`~robosurvey.errors.RobosurveyError`: bad values, unreadable
  or malformed files, outputs that cannot be written, work too big for the machine);
- :class:`OSError` (a file that cannot be opened or written), as ``<file>: <reason>``;
- :class:`UnicodeError` (a text file that is not UTF-8), with the offending byte;
- :class:`MemoryError` (an allocation the resource guard did not foresee) and
  :class:`OverflowError` (a number too large for the machine's integers or floats).

A reader that leaves early (``robosurvey plan | head``) ends the command quietly with status
141, as a program killed by SIGPIPE. Ctrl-C (:class:`KeyboardInterrupt`) prints
``robosurvey: interrupted`` and exits with 130; since outputs are written only at the end,
nothing is half-written. Any other exception is a bug in robosurvey: it prints
``robosurvey: internal error: ...`` (one line, exit 1, and the traceback when the
environment variable ``ROBOSURVEY_DEBUG`` is set).

A new command needs nothing from this module: raise the project's errors (or let ``OSError``
through) and return 0; ``main`` does the rest.
"""

from __future__ import annotations

import argparse
import os
import sys
import traceback
from typing import Final

from robosurvey.cli.outputs import Outputs
from robosurvey.errors import RobosurveyError

__all__ = [
    "EXIT_BAD_INPUT",
    "EXIT_BROKEN_PIPE",
    "EXIT_BUG",
    "EXIT_INTERRUPTED",
    "describe",
    "run_command",
]

EXIT_BAD_INPUT: Final = 2
EXIT_INTERRUPTED: Final = 130
EXIT_BUG: Final = 1
EXIT_BROKEN_PIPE: Final = 141  # 128 + SIGPIPE, as a shell reports a program killed by it


def _silence_stdout() -> None:
    """Point standard output at /dev/null, so the interpreter's final flush cannot fail."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):  # not a real file (tests capture it)
        pass


def describe(err: BaseException) -> str | None:
    """The one-line message for an expected failure, or None if ``err`` is a bug."""
    if isinstance(err, RobosurveyError):
        text = str(err)
    elif isinstance(err, UnicodeDecodeError):
        bad = err.object[err.start : err.start + 1]
        shown = f"byte 0x{bad[0]:02x}" if bad else "a byte"
        text = (
            f"cannot read the input as {err.encoding} text: {shown} at position {err.start} "
            f"({err.reason}); is it a binary file?"
        )
    elif isinstance(err, UnicodeError):
        text = f"text encoding problem: {err}"
    elif isinstance(err, OSError):
        text = _os_error(err)
    elif isinstance(err, MemoryError):
        detail = str(err)
        text = "not enough memory" + (f": {detail}" if detail else "") + "; try a smaller size"
    elif isinstance(err, OverflowError):
        text = f"a number is too large: {err}"
    else:
        return None
    return " ".join(text.split()) or type(err).__name__


def _os_error(err: OSError) -> str:
    reason = err.strerror or str(err) or type(err).__name__
    if err.filename is not None:
        names = f"{err.filename}"
        if err.filename2 is not None:
            names += f" -> {err.filename2}"
        return f"{names}: {reason}"
    return reason


def run_command(args: argparse.Namespace) -> int:
    """Check the outputs, run ``args.handler(args)``, write the outputs; return the status."""
    outputs: Outputs | None = None
    try:
        outputs = Outputs.from_args(args)
        args.outputs = outputs
        status: int = args.handler(args)
        if status == 0:
            outputs.commit()
        return status
    except BrokenPipeError:  # the reader of our output left (``| head``): stop quietly
        _silence_stdout()
        return EXIT_BROKEN_PIPE
    except KeyboardInterrupt:
        sys.stdout.flush()
        print("robosurvey: interrupted; no output was written", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Exception as err:
        message = describe(err)
        if message is not None:
            if os.environ.get("ROBOSURVEY_DEBUG"):
                traceback.print_exc()
            print(f"robosurvey: error: {message}", file=sys.stderr)
            return EXIT_BAD_INPUT
        if os.environ.get("ROBOSURVEY_DEBUG"):
            raise
        text = " ".join(str(err).split())
        print(
            f"robosurvey: internal error: {type(err).__name__}: {text} (a bug in robosurvey; "
            "please report it with the command; ROBOSURVEY_DEBUG=1 shows the traceback)",
            file=sys.stderr,
        )
        return EXIT_BUG
    finally:
        if outputs is not None:
            outputs.discard()
