"""What a log's lines hold: its header, the role of each column, and the issues found in it."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Final, Literal

from robosurvey.errors import LogFormatError
from robosurvey.io.text import BLANKS, is_file_number, is_skipped, shown

__all__ = [
    "ROLES",
    "IssueKind",
    "Layout",
    "LogIssue",
    "cut_line",
    "find_header",
    "layout_from_header",
    "parse_columns",
]

ROLES: Final = ("t", "stamp_ns", "left", "right", "left_total", "right_total")
"""The column roles: a time (``t`` seconds or ``stamp_ns`` integer nanoseconds), and counts
per interval (``left``, ``right``) or cumulative counter readings (``left_total``,
``right_total``)."""

IssueKind = Literal["columns", "number", "range", "time", "cut", "jump", "step", "gap", "carried"]
ISSUE_NAMES: Final[dict[str, str]] = {
    "columns": "wrong column count",
    "number": "not a number",
    "range": "counter or clock value out of range",
    "time": "time going backwards or repeated",
    "cut": "last line without a line end (not used)",
    "jump": "impossible jump (not integrated)",
    "step": "counter step of 2^15 or more (integrated)",
    "gap": "gap",
    "carried": "repeated time's pulses left at the end (not integrated)",
}
"""Each kind of issue as the summaries name it, in the order they list them."""
SKIPPED: Final = frozenset({"columns", "number", "range", "time", "cut"})
"""Issues whose line is skipped (its reading is not used)."""


@dataclass(frozen=True, slots=True, kw_only=True)
class LogIssue:
    """One problem in a log: its 1-based line, its kind and a sentence about it."""

    line: int
    kind: str
    message: str

    def __str__(self) -> str:
        return f"line {self.line}: {self.message}"


@dataclass(frozen=True, slots=True, kw_only=True)
class Layout:
    """How a log's lines are laid out.

    ``names`` are the header's column names in order, ``roles`` maps each role used to its
    column name, ``whitespace`` says the fields are separated by blanks (else by commas) and
    ``header_line`` is the header's 1-based line number.
    """

    names: tuple[str, ...]
    roles: Mapping[str, str]
    whitespace: bool
    header_line: int

    @property
    def cumulative(self) -> bool:
        """Whether the lines hold counter readings (else counts per interval)."""
        return "left_total" in self.roles

    @property
    def time_role(self) -> str | None:
        """``t``, ``stamp_ns`` or None (a log without timestamps)."""
        return next((r for r in ("stamp_ns", "t") if r in self.roles), None)

    @property
    def count_roles(self) -> tuple[str, str]:
        """The roles of the left and right counts."""
        return ("left_total", "right_total") if self.cumulative else ("left", "right")


def cut_line(line: int) -> LogIssue:
    """The issue of a log's last line when it has no line end: it is skipped, whatever it
    holds, because a number cut short (``20`` of ``2040``) cannot be told from a whole one,
    and a serial capture stopped while the robot printed ends so. A line that is blank or a
    ``#`` comment is skipped silently, with or without its line end."""
    return LogIssue(
        line=line,
        kind="cut",
        message="no line end: the log may have been cut while it was written; the line is "
        "not used (if it is whole, end it with a newline)",
    )


def parse_columns(text: str) -> dict[str, str]:
    """Read ``--columns t=time,left=enc_l,right=enc_r`` into ``{role: column name}``.

    >>> parse_columns("t=time, left_total=L")
    {'t': 'time', 'left_total': 'L'}
    """
    mapping: dict[str, str] = {}
    for item in text.split(","):
        if not item.strip():
            continue
        role, sep, name = item.partition("=")
        role, name = role.strip(), name.strip()
        if not sep or not name:
            raise LogFormatError(f"--columns entries look like role=name, got {item.strip()!r}")
        if role not in ROLES:
            raise LogFormatError(f"unknown column role {role!r}; roles are {', '.join(ROLES)}")
        if role in mapping:
            raise LogFormatError(f"--columns gives {role} twice ({mapping[role]}, {name})")
        other = next((r for r, n in mapping.items() if n == name), None)
        if other is not None:
            raise LogFormatError(f"--columns gives column {name!r} two roles ({other}, {role})")
        mapping[role] = name
    for pair in (
        ("t", "stamp_ns"),
        ("left", "left_total"),
        ("right", "left_total"),
        ("left", "right_total"),
        ("right", "right_total"),
    ):
        if all(r in mapping for r in pair):
            raise LogFormatError(
                f"--columns gives both {pair[0]} and {pair[1]}: a log has one time column "
                "(t or stamp_ns) and counts per interval (left, right) or counters "
                "(left_total, right_total)"
            )
    return mapping


def find_header(block: bytes) -> tuple[int, int, bytes] | None:
    """The first line of ``block`` that is neither blank nor a ``#`` comment
    (:func:`~robosurvey.io.text.is_skipped`): its 0-based index among the block's lines, the
    offset just after it, and its bytes without the blanks around them; None if none."""
    offset, index = 0, 0
    while offset < len(block):
        end = block.find(b"\n", offset)
        if end < 0:
            end = len(block)
        raw = block[offset:end]
        if not is_skipped(raw):
            return index, end + 1, raw.strip(BLANKS.encode())
        offset, index = end + 1, index + 1
    return None


def layout_from_header(
    raw: bytes, line: int, columns: Mapping[str, str], source: str | Path
) -> Layout:
    """The layout a header line announces: commas or blanks, and each role's column.

    Raises
    ------
    LogFormatError
        The header is not text (a binary file), or lacks the columns asked for.
    """
    if b"\0" in raw:
        raise LogFormatError(
            f"{source}: line {line}: holds a NUL byte; is it a binary file?", line=line
        )
    try:
        text = raw.decode("utf-8-sig" if line == 1 else "utf-8")
    except UnicodeDecodeError as err:
        raise LogFormatError(
            f"{source}: line {line}: byte 0x{raw[err.start]:02x} is not UTF-8 text; "
            "is it a binary file?",
            line=line,
        ) from None
    if "\r" in text:  # the header is stripped: a carriage return inside it ends lines
        raise LogFormatError(
            f"{source}: line {line}: lines end in a carriage return alone (classic Mac text); "
            "the log reader takes lines ending in LF or CRLF",
            line=line,
        )
    whitespace = "," not in text
    names = text.split() if whitespace else [h.strip() for h in text.split(",")]
    if whitespace and len(names) == 1 and ";" in text:  # a spreadsheet's or sketch's CSV
        raise LogFormatError(
            f"{source}: line {line}: the columns are separated by ';' "
            f"({shown(text)}); the log reader takes commas or blanks (spaces, tabs): "
            "replace each ';' with ','",
            line=line,
        )
    names = [n[1:-1] if len(n) > 1 and n[0] == n[-1] == '"' else n for n in names]  # RFC 4180
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise LogFormatError(
            f"{source}: line {line}: column names must differ; {', '.join(twice)} "
            "appear more than once",
            line=line,
        )
    roles = _roles(names, columns, source, line)
    return Layout(names=tuple(names), roles=roles, whitespace=whitespace, header_line=line)


def _roles(
    names: list[str], columns: Mapping[str, str], source: str | Path, line: int
) -> dict[str, str]:
    """Which column plays which role; the error lists what was expected and what was found."""
    found = shown(", ".join(names)) or "no column names"
    for role, name in columns.items():
        if name not in names:
            raise LogFormatError(
                f"{source}: line {line}: column {name!r} (for {role}) not found; "
                f"the log has {found}",
                line=line,
            )
    taken = set(columns.values())  # a column given a role by name plays no other role
    lookup = {
        role: columns.get(role, role) for role in ROLES if role in columns or role not in taken
    }
    roles = {role: name for role, name in lookup.items() if name in names}
    if {"left", "right"} <= roles.keys():
        roles.pop("left_total", None)
        roles.pop("right_total", None)
    elif {"left_total", "right_total"} <= roles.keys():
        roles.pop("left", None)
        roles.pop("right", None)
    elif names and all(is_file_number(n) for n in names):  # a sketch that prints no header
        raise LogFormatError(
            f"{source}: line {line}: the log starts with numbers ({found}), not a header; "
            "add a first line naming the columns, such as t,left_total,right_total (counters) "
            "or t,left,right (pulses per interval)",
            line=line,
        )
    else:
        raise LogFormatError(
            f"{source}: line {line}: expected columns left,right (per interval) or "
            f"left_total,right_total (counters), found {found} (the header is the first line "
            "that is neither blank nor a # comment)",
            line=line,
        )
    if {"t", "stamp_ns"} <= roles.keys():  # two clocks: use the one named, never guess
        named = [r for r in ("t", "stamp_ns") if r in columns]
        if not named:
            raise LogFormatError(
                f"{source}: line {line}: the log has two time columns, {roles['t']!r} (t, "
                f"seconds) and {roles['stamp_ns']!r} (stamp_ns, nanoseconds); name the one to "
                f"use: --columns stamp_ns={roles['stamp_ns']} or --columns t={roles['t']}",
                line=line,
            )
        roles.pop("stamp_ns" if named == ["t"] else "t")
    return roles
