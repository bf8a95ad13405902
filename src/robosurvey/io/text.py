"""Text files given by the user, read once, with every way of failing named.

Every reader of a user's text file (robot TOML, path CSV, return errors, OptiOdom runs) reads
it through :func:`read_user_text`, which turns the ways a file can fail to be text into one
project error naming the file: it cannot be opened (missing, a folder, a symbolic-link loop,
no permission), it is larger than the memory can hold, it holds NUL bytes (a binary file), or
it is not UTF-8 (the message gives the line and the byte).

It also holds the one rule for the lines every text reader skips (:func:`is_skipped`, and
:func:`skipped_lines` for a block of bytes at once): a line of blanks only, and a comment, a
line whose first character other than a blank is ``#``. Blanks are space, tab and carriage
return (:data:`BLANKS`), as around a log's numbers; ``#`` anywhere else on a line is data
(``1,2 # note`` is a line with a bad value, not a reading with a comment). The log reader
(file and live stream), the path, return-error, OptiOdom and field readers all use it, so a
line gets the same verdict from each (``docs/field-data.md``).
"""

from __future__ import annotations

import csv
import os
from pathlib import Path
from typing import Final

import numpy as np
from numpy.typing import NDArray

from robosurvey.errors import InputError, LogFormatError
from robosurvey.resources import check_memory

__all__ = [
    "BLANKS",
    "COMMENT",
    "counted",
    "csv_rows",
    "is_skipped",
    "read_user_bytes",
    "read_user_text",
    "shown",
    "skipped_lines",
    "text_lines",
]

BLANKS: Final = " \t\r"
"""The characters every text reader takes as blank: space, tab, carriage return."""
COMMENT: Final = "#"
"""A line whose first character other than a blank is this is a comment."""
_BLANK_BYTES: Final = BLANKS.encode()
_COMMENT_BYTE: Final = ord(COMMENT)

_TEXT_BYTES_FACTOR = 5
"""Peak memory of reading a text file and splitting it into lines, per byte of the file
(the bytes, the str, the list of lines); generous on purpose."""


def read_user_bytes(
    path: str | Path, *, what: str, error: type[InputError] = LogFormatError
) -> bytes:
    """The bytes of the user's file ``path``; ``what`` names it in messages (``"robot file"``).

    Raises
    ------
    InputError
        (of class ``error``) the file cannot be opened or read, with the system's reason.
    ResourceError
        The file is larger than the available memory can hold.
    """
    try:
        size = os.stat(path).st_size
        check_memory(size * _TEXT_BYTES_FACTOR, f"reading {what} {str(path)!r}")
        return Path(path).read_bytes()
    except OSError as err:
        reason = err.strerror or str(err)
        raise error(f"cannot read {what} {str(path)!r}: {reason}") from err


def read_user_text(
    path: str | Path, *, what: str, error: type[InputError] = LogFormatError
) -> str:
    """The UTF-8 text of the user's file ``path`` (see :func:`read_user_bytes`).

    A UTF-8 byte-order mark is dropped. Binary content (a NUL byte) and bytes that are not
    UTF-8 are errors that give the line and the byte.

    >>> import tempfile
    >>> with tempfile.NamedTemporaryFile(suffix=".csv") as handle:
    ...     _ = handle.write(b"row,col\\n\\xff0,0\\n"); handle.flush()
    ...     read_user_text(handle.name, what="path file")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    robosurvey.errors.LogFormatError: path file '...': line 2: byte 0xff is not UTF-8 text; ...
    """
    data = read_user_bytes(path, what=what, error=error)
    nul = data.find(b"\0")
    if nul >= 0:
        line = data.count(b"\n", 0, nul) + 1
        raise error(f"{what} {str(path)!r}: line {line}: holds a NUL byte; is it a binary file?")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        line = data.count(b"\n", 0, err.start) + 1
        raise error(
            f"{what} {str(path)!r}: line {line}: byte 0x{data[err.start]:02x} is not UTF-8 "
            "text; save the file as UTF-8"
        ) from None


def is_skipped(line: str | bytes) -> bool:
    """Whether a text reader skips ``line`` (without its newline): it holds only blanks
    (:data:`BLANKS`), or its first character other than a blank is ``#`` (a comment).

    >>> [is_skipped(s) for s in ["", " \\t", "# note", "  # note", "1,2 # note", ",,", "\\f"]]
    [True, True, True, True, False, False, False]
    >>> is_skipped(b" \\r"), is_skipped(b"\\t#"), is_skipped(b"x#")
    (True, True, False)
    """
    if isinstance(line, bytes):
        body = line.lstrip(_BLANK_BYTES)
        return not body or body[0] == _COMMENT_BYTE
    rest = line.lstrip(BLANKS)
    return not rest or rest[0] == COMMENT


def skipped_lines(
    buf: NDArray[np.uint8], starts: NDArray[np.int64], ends: NDArray[np.int64]
) -> NDArray[np.bool_]:
    """:func:`is_skipped` of many lines at once: the lines ``buf[starts[i]:ends[i]]`` of a
    block of bytes (``ends`` exclusive, no newline inside a line), as a boolean array."""
    content = np.flatnonzero(~np.isin(buf, np.frombuffer(_BLANK_BYTES, dtype=np.uint8)))
    first = np.searchsorted(content, starts)  # each line's first byte that is not a blank
    where = content[np.minimum(first, max(len(content) - 1, 0))] if len(content) else starts
    found = (first < len(content)) & (where < ends)
    out: NDArray[np.bool_] = ~found | (buf[np.where(found, where, 0)] == _COMMENT_BYTE)
    return out


def text_lines(text: str) -> list[str]:
    """The lines of ``text`` as every reader counts them: split at each ``\\n`` (the log
    reader's line break; a form feed or a Unicode line separator is a character of its line,
    not a break), the carriage return of a CRLF ending dropped.

    >>> text_lines("a\\r\\nb\\x0cc\\n\\nd")
    ['a', 'b\\x0cc', '', 'd']
    """
    lines = text.split("\n")
    if lines and lines[-1] == "":
        lines.pop()
    return [line.removesuffix("\r") for line in lines]


def csv_rows(text: str) -> list[tuple[int, list[str]]]:
    """The CSV rows of ``text`` with their 1-based line numbers (:func:`text_lines`), the
    lines every reader skips (:func:`is_skipped`: blank, or a ``#`` comment) left out. A
    carriage return inside a line is a blank, as in the log reader."""
    return [
        (number, next(csv.reader([line.replace("\r", " ")])))
        for number, line in enumerate(text_lines(text), start=1)
        if not is_skipped(line)
    ]


def file_float(text: str) -> float:
    """``float(text)``, but refusing what :class:`float` reads that a file would not mean: an
    underscore (``'1_0'`` is 10 to ``float``) and digits of other scripts. ``ValueError`` as
    :class:`float` raises it; ``inf`` and ``nan`` are left to the caller's own checks."""
    if "_" in text or not text.isascii():
        raise ValueError(f"not a plain number: {text!r}")
    return float(text)


def is_file_number(text: str) -> bool:
    """Whether :func:`file_float` reads ``text`` (a data line taken for a header reads so).

    >>> is_file_number("1e3"), is_file_number("left_total"), is_file_number("1_0")
    (True, False, False)
    """
    try:
        file_float(text)
    except ValueError:
        return False
    return True


def file_int(text: str) -> int:
    """``int(text)``, refusing what :func:`file_float` refuses (``'1_0'`` is 10 to ``int``,
    and other scripts' digits); blanks around it allowed. ``ValueError`` as :class:`int`
    raises it.

    >>> file_int(" 12 ")
    12
    """
    text = text.strip()
    if "_" in text or not text.isascii():
        raise ValueError(f"not a plain integer: {text!r}")
    return int(text)


def shown(text: str, limit: int = 80) -> str:
    """``text`` cut to ``limit`` characters for a one-line message (``...`` marks the cut)."""
    return text if len(text) <= limit else text[: limit - 3] + "..."


def counted(n: int, noun: str, plural: str | None = None) -> str:
    """``n`` and ``noun``, in the plural unless ``n`` is 1: ``1 data set``, ``2 data sets``.

    ``plural`` where adding ``s`` is wrong.

    >>> counted(1, "data set"), counted(2, "data set"), counted(0, "run")
    ('1 data set', '2 data sets', '0 runs')
    >>> counted(2, "process", "processes")
    '2 processes'
    """
    return f"{n} {noun if n == 1 else (plural or noun + 's')}"
