"""A log file in bounded chunks: line-aligned blocks of bytes, parsed into readings.

Each block (:data:`CHUNK_BYTES` of the file, cut after its last newline) is parsed in one go
by polars' CSV reader with the role columns typed; a block in which every line is a good
reading (the usual case) costs that parse alone. Any surprise (a parse error, a
missing value, a blank or comment line, a whitespace-separated log) sends the block through a
line-structure check in numpy that finds and reports the lines at fault, and the good lines
are parsed as text and converted, so a bad value costs only its line.
"""

from __future__ import annotations

import io
import itertools
import os
import threading
from collections import deque
from collections.abc import Iterator, Mapping
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import replace
from pathlib import Path
from typing import IO, Any, Final, NamedTuple

import numpy as np
import polars as pl
from numpy.typing import NDArray

from robosurvey.errors import LogFormatError
from robosurvey.io.logs import rules
from robosurvey.io.logs.layout import (
    Layout,
    LogIssue,
    cut_line,
    find_header,
    layout_from_header,
)
from robosurvey.io.logs.rules import Readings, stamp_note
from robosurvey.io.text import is_skipped, skipped_lines

__all__ = ["CHUNK_BYTES", "Parsed", "open_log", "parse_ahead", "parse_block"]

CHUNK_BYTES: Final = 1 << 22
"""Bytes of the file read at a time (4 MiB, measured faster than 8 or 16 on 2 cores: each
block's arrays stay in cache): the reader's memory does not grow with the
file beyond a few times this."""

PARSERS: Final = min(4, os.cpu_count() or 1)
"""Threads parsing blocks ahead of the rules: one a core, at most four (each holds a block)."""

NEWLINE, COMMA = 10, 44
BLANKS: Final = tuple(rules.BLANKS.encode())  # space, tab, carriage return


def open_log(
    path: str | Path, columns: Mapping[str, str], *, chunk_bytes: int = CHUNK_BYTES
) -> tuple[Layout, Iterator[bytes]]:
    """The log's layout, and its body as blocks of bytes, each a whole number of lines
    ending with a newline (:func:`parse_block` says how many), but for the file's last line
    when it has no line end.

    Raises
    ------
    LogFormatError
        The file cannot be opened, has no header, or its header lacks the columns asked for.
    """
    try:
        handle = Path(path).open("rb")  # noqa: SIM115 - closed by _blocks when it ends
    except OSError as err:
        reason = err.strerror or str(err)
        raise LogFormatError(f"cannot read log {str(path)!r}: {reason}") from err
    blocks = _blocks(handle, chunk_bytes, path)
    line = 1  # of the first line of the block at hand
    for block in blocks:
        found = find_header(block)
        if found is None:  # only blank and comment lines so far
            line += _newlines(block)
            continue
        index, offset, raw = found
        layout = layout_from_header(raw, line + index, columns, path)
        rest = block[offset:]
        return layout, itertools.chain([rest] if rest else [], blocks)
    raise LogFormatError(f"{path}: empty log, expected a header line naming the columns")


class Parsed(NamedTuple):
    """One block parsed: its readings, the issues of its other lines, its size in bytes and
    whether it is the file's last."""

    readings: Readings
    found: list[LogIssue]
    size: int
    last: bool


def parse_ahead(
    blocks: Iterator[bytes],
    first_line: int,
    layout: Layout,
    *,
    counter: str | None = None,
    workers: int = PARSERS,
) -> Iterator[Parsed]:
    """The blocks parsed in order (the first starting on line ``first_line``), the next few
    parsed by ``workers`` threads while the caller works on this one; ``counter``: see
    :func:`parse_block`.

    polars and numpy parse and count a block without holding the interpreter, so on two
    cores the parsing of two blocks and what the caller does with the readings (the rules)
    overlap (a 10M-line log: 1.0-1.2 s of CPU in all, 0.65 s of it parsing). A block is
    parsed with its lines numbered from 1 and renumbered here, in order, once the lines of
    the blocks before it are known. At most ``workers + 1`` blocks are held at a time, so
    memory stays bounded.
    """
    local = threading.local()  # each worker's newline mask, reused from block to block

    def parse(block: bytes) -> tuple[Readings, list[LogIssue], int]:
        scratch = getattr(local, "scratch", None)
        if scratch is None or len(scratch) < len(block):
            scratch = local.scratch = np.empty(len(block) + (len(block) >> 4), dtype=bool)
        return parse_block(block, 1, layout, scratch, counter=counter)

    line = first_line
    with ThreadPoolExecutor(max_workers=workers, thread_name_prefix="log-parser") as pool:
        pending: deque[tuple[Future[tuple[Readings, list[LogIssue], int]], int, bool]] = deque()

        def done() -> Parsed:
            nonlocal line
            future, size, last = pending.popleft()
            readings, found, count = future.result()
            if line != 1:
                lines = readings.lines  # a fresh array: renumbered in place
                lines += line - 1
                found = [replace(issue, line=issue.line + line - 1) for issue in found]
            line += count
            return Parsed(readings, found, size, last)

        try:
            for block, last in _with_last(blocks):
                pending.append((pool.submit(parse, block), len(block), last))
                del block
                if len(pending) > workers:
                    yield done()
            while pending:
                yield done()
        finally:
            for future, _, _ in pending:
                future.cancel()


def _with_last(blocks: Iterator[bytes]) -> Iterator[tuple[bytes, bool]]:
    """Each block and whether it is the last (the next one read ahead)."""
    previous = next(blocks, None)
    for block in blocks:
        assert previous is not None
        yield previous, False
        previous = block
    if previous is not None:
        yield previous, True


def _blocks(handle: IO[bytes], chunk_bytes: int, path: str | Path) -> Iterator[bytes]:
    """Line-aligned blocks of about ``chunk_bytes``; the last one ends without a newline if
    the file does (:func:`parse_block` reports that line). Closes ``handle`` when done.

    From a file that can seek, each block is read in one piece that ends at the first
    newline at or after ``chunk_bytes`` (found in a short read ahead first), so no block is
    copied after it is read; from a pipe, a block is the lines that end in ``chunk_bytes``
    read, joined to what the block before left over."""
    with handle:
        try:
            aligned = handle.seekable()
            yield from (_aligned(handle, chunk_bytes) if aligned else _joined(handle, chunk_bytes))
        except OSError as err:
            reason = err.strerror or str(err)
            raise LogFormatError(f"cannot read log {str(path)!r}: {reason}") from err


LOOK_AHEAD: Final = 4096
"""Bytes read past a block's nominal end at a time, to find the newline that ends it."""


def _aligned(handle: IO[bytes], chunk_bytes: int) -> Iterator[bytes]:
    start = handle.tell()
    while True:
        end = start + max(chunk_bytes, 1) - 1  # the block ends at the first newline from here
        while True:
            handle.seek(end)
            ahead = handle.read(LOOK_AHEAD)
            found = ahead.find(b"\n")
            if found >= 0 or len(ahead) < LOOK_AHEAD:  # a newline, or the end of the file
                end += found + 1 if found >= 0 else len(ahead)
                break
            end += len(ahead)
        handle.seek(start)
        data = handle.read(end - start)
        if not data:
            return
        yield data
        if not data.endswith(b"\n"):  # the file's last line, without its line end
            return
        start += len(data)


def _joined(handle: IO[bytes], chunk_bytes: int) -> Iterator[bytes]:
    rest = b""
    while True:
        data = handle.read(chunk_bytes)
        if not data:
            if rest:  # the file's last line, without its line end
                yield rest
            return
        cut = data.rfind(b"\n") + 1
        if cut == 0:  # no line ends in this block: read on
            rest += data
            continue
        if not rest and cut == len(data):
            yield data
        else:  # the lines begun before this block and ending in it, copied once
            yield b"".join((rest, memoryview(data)[:cut]))
        rest = data[cut:]


def _newlines(block: bytes, scratch: NDArray[np.bool_] | None = None) -> int:
    """Newlines in ``block``; ``scratch`` (at least as long) spares a fresh mask each time."""
    buf = np.frombuffer(block, dtype=np.uint8)
    mask = scratch[: len(buf)] if scratch is not None and len(scratch) >= len(buf) else None
    return int(np.count_nonzero(np.equal(buf, NEWLINE, out=mask)))


def parse_block(
    block: bytes,
    first_line: int,
    layout: Layout,
    scratch: NDArray[np.bool_] | None = None,
    *,
    counter: str | None = None,
) -> tuple[Readings, list[LogIssue], int]:
    """The readings of a block's good lines, the issues of the others (wrong column counts;
    blank and ``#`` lines are skipped silently), and the number of lines in the block.
    ``scratch``: a boolean buffer as long as the block, reused from block to block.

    ``counter`` (``u16``, ``i16``, ``u32``, ``i32``; None: 64-bit integers): the width of a
    cumulative log's counters. Their readings are then parsed in that type, so that a block of
    good lines hands the rules counts a quarter (or half) the size of 64-bit ones and whose
    range needs no check; a reading outside the range fails the typed parse and sends the
    block through the line-by-line path, where the rules report it as before.

    A block that does not end with a newline is the file's last (blocks are cut after a
    newline): its last line is not read but reported (:func:`~robosurvey.io.logs.layout.
    cut_line`), unless it is blank or a ``#`` comment."""
    if not block or block[-1] == NEWLINE:
        return _parse_lines(block, first_line, layout, scratch, counter=counter)
    end = block.rfind(b"\n") + 1
    tail = block[end:]
    if end:
        readings, issues, count = _parse_lines(
            block[:end], first_line, layout, scratch, counter=counter
        )
    else:  # the cut line is the block's only line
        readings, issues, count = _no_readings(layout), [], 0
    if not is_skipped(tail):
        issues.append(cut_line(first_line + count))
    return readings, issues, count + 1


def _no_readings(layout: Layout) -> Readings:
    empty = pl.DataFrame(schema=dict.fromkeys(layout.roles.values(), pl.String))
    return _converted(empty, np.zeros(0, dtype=np.int64), layout)


def _parse_lines(
    block: bytes,
    first_line: int,
    layout: Layout,
    scratch: NDArray[np.bool_] | None = None,
    *,
    counter: str | None = None,
) -> tuple[Readings, list[LogIssue], int]:
    """:func:`parse_block` of a block whose every line ends with a newline."""
    body = _commas(block) if layout.whitespace else block
    if body.find(b"#") < 0:
        frame = _typed(body, layout, counter if layout.cumulative else None)
        # polars refuses a line with too many or too few fields (or a lone carriage return,
        # a NUL, a quote) and reads a blank line, one of blanks or of commas as nulls: with
        # no error and no null, every line is a reading and polars' rows are the lines, so
        # the newlines need no count (tests/test_log_line_counts.py holds polars to it)
        if frame is not None and not any(frame.null_count().row(0)):
            count = frame.height
            lines = np.arange(first_line, first_line + count, dtype=np.int64)
            return _readings(frame, lines, layout, None), [], count
    count = _newlines(body, scratch)
    good, lines, issues = _structure(body, first_line, len(layout.names))
    if not good.size:
        return _no_readings(layout), issues, count
    text = _text_frame(_join_lines(body, good), layout)
    if text.height != lines.size:  # pragma: no cover - the line structure guarantees it
        raise LogFormatError("internal error: parsed rows do not match the lines")
    return _converted(text, lines, layout), issues, count


def _typed(block: bytes, layout: Layout, counter: str | None) -> pl.DataFrame | None:
    """The block parsed with the role columns typed (counter readings in the ``counter``'s
    own type); None when any value does not parse."""
    types = {name: _dtype(role, counter) for role, name in layout.roles.items()}
    schema = {name: types.get(name, pl.String) for name in layout.names}
    try:
        return pl.read_csv(block, has_header=False, schema=schema, quote_char=None)
    except (pl.exceptions.PolarsError, ValueError, OverflowError):
        return None


def _indices(layout: Layout) -> list[int]:
    """Positions of the role columns (polars selects unnamed columns by position)."""
    return sorted(layout.names.index(name) for name in layout.roles.values())


COUNTER_TYPES: Final = {"u16": pl.UInt16, "i16": pl.Int16, "u32": pl.UInt32, "i32": pl.Int32}
"""The polars type of each counter width's readings (polars refuses a value outside it)."""


def _dtype(role: str, counter: str | None) -> Any:
    if role == "t":
        return pl.Float64
    if counter is not None and role in ("left_total", "right_total"):
        return COUNTER_TYPES[counter]
    return pl.Int64


def _text_frame(body: bytes, layout: Layout) -> pl.DataFrame:
    return pl.read_csv(
        body,
        has_header=False,
        new_columns=list(layout.names),
        columns=_indices(layout),
        infer_schema=False,
        quote_char=None,
    )


def _readings(
    frame: pl.DataFrame,
    lines: NDArray[np.int64],
    layout: Layout,
    unreadable: NDArray[np.bool_] | None,
) -> Readings:
    roles = layout.roles
    left_role, right_role = layout.count_roles
    time_role = layout.time_role
    return Readings(
        lines=lines,
        time=frame[roles[time_role]].to_numpy() if time_role is not None else None,
        left=frame[roles[left_role]].to_numpy(),
        right=frame[roles[right_role]].to_numpy(),
        unreadable=unreadable,
        stamps_ns=time_role == "stamp_ns",
    )


def _converted(text: pl.DataFrame, lines: NDArray[np.int64], layout: Layout) -> Readings:
    """Text columns to numbers: floats for ``t`` and counts (NaN where a value is not a
    number; the rules check integers), integers for ``stamp_ns``."""
    exprs = []
    for role, name in layout.roles.items():
        column = pl.col(name).str.strip_chars(rules.BLANKS)
        if role == "stamp_ns":
            exprs.append(column.cast(pl.Int64, strict=False))
        else:
            exprs.append(column.cast(pl.Float64, strict=False).fill_null(float("nan")))
    frame = text.select(exprs)
    unreadable, notes = None, None
    if "stamp_ns" in layout.roles:
        stamps = frame[layout.roles["stamp_ns"]]
        if stamps.null_count():
            unreadable = stamps.is_null().to_numpy()
            frame = frame.with_columns(stamps.fill_null(0))
            raw = text[layout.roles["stamp_ns"]]
            found = ((k, stamp_note(raw[k] or "")) for k in np.flatnonzero(unreadable).tolist())
            notes = {k: note for k, note in found if note is not None}
    return replace(_readings(frame, lines, layout, unreadable), notes=notes or None)


def _structure(
    block: bytes, first_line: int, fields: int
) -> tuple[NDArray[np.int64], NDArray[np.int64], list[LogIssue]]:
    """Which lines of a comma-separated block have ``fields`` fields: their indices, their
    line numbers, and an issue for every other line that is neither blank nor a comment."""
    buf = np.frombuffer(block, dtype=np.uint8)
    newline = buf == NEWLINE
    events = np.flatnonzero((buf == COMMA) | newline)
    is_newline = newline[events]
    ends = events[is_newline]
    per_line = np.diff(np.concatenate([[-1], np.flatnonzero(is_newline)]))  # commas + 1
    starts = np.concatenate([[0], ends[:-1] + 1])
    skipped = skipped_lines(buf, starts, ends)  # blank or a comment: the one rule of io.text
    good = (per_line == fields) & ~skipped
    lines = first_line + np.arange(len(ends), dtype=np.int64)
    issues = []
    for i in np.flatnonzero(~good & ~skipped):  # rare: wrong column count
        issues.append(
            LogIssue(
                line=int(lines[i]),
                kind="columns",
                message=f"expected {fields} columns, got {int(per_line[i])}",
            )
        )
    rows = np.flatnonzero(good)
    return rows, lines[rows], issues


def _join_lines(block: bytes, rows: NDArray[np.int64]) -> bytes:
    """The lines ``rows`` of ``block``, joined (runs of consecutive lines in one slice)."""
    ends = np.flatnonzero(np.frombuffer(block, dtype=np.uint8) == NEWLINE)
    starts = np.concatenate([[0], ends[:-1] + 1])
    if rows.size == len(ends):
        return block
    breaks = np.flatnonzero(np.diff(rows) != 1)
    run_starts = np.concatenate([[rows[0]], rows[breaks + 1]])
    run_ends = np.concatenate([rows[breaks], [rows[-1]]])
    out = io.BytesIO()
    for a, b in zip(run_starts.tolist(), run_ends.tolist(), strict=True):
        out.write(block[starts[a] : ends[b] + 1])
    return out.getvalue()


def _commas(block: bytes) -> bytes:
    """A whitespace-separated block as comma-separated: each run of blanks between two
    fields becomes one comma, blanks at the start and end of a line go."""
    buf = np.frombuffer(block, dtype=np.uint8)
    blank = np.isin(buf, BLANKS)
    content = ~blank & (buf != NEWLINE)
    run_start = np.flatnonzero(blank & ~np.concatenate([[False], blank[:-1]]))
    run_end = np.flatnonzero(blank & ~np.concatenate([blank[1:], [False]]))
    inner = (run_start > 0) & (run_end < len(buf) - 1)
    inner[inner] = content[run_start[inner] - 1] & content[run_end[inner] + 1]
    keep = ~blank
    keep[run_start[inner]] = True
    out = buf.copy()
    out[run_start[inner]] = COMMA
    return out[keep].tobytes()
