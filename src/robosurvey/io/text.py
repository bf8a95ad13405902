"""Text files given by the user, read once, with every way of failing named.

Every reader of a user's text file (robot TOML, path CSV, return errors, OptiOdom runs) reads
it through :func:`read_user_text`, which turns the ways a file can fail to be text into one
project error naming the file: it cannot be opened (missing, a folder, a symbolic-link loop,
no permission), it is larger than the memory can hold, it holds NUL bytes (a binary file), or
it is not UTF-8 (the message gives the line and the byte).
"""

from __future__ import annotations

import csv
import os
from pathlib import Path

from robosurvey.errors import InputError, LogFormatError
from robosurvey.resources import check_memory

__all__ = ["counted", "csv_rows", "read_user_bytes", "read_user_text", "shown"]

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


def csv_rows(text: str) -> list[tuple[int, list[str]]]:
    """The CSV rows of ``text`` with their 1-based line numbers, blank lines and ``#`` comment
    lines skipped (as every robosurvey text reader skips them)."""
    return [
        (line, fields)
        for line, fields in enumerate(csv.reader(text.splitlines()), start=1)
        if any(f.strip() for f in fields) and not fields[0].lstrip().startswith("#")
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
