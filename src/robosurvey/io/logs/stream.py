"""Counter readings one line at a time, for a live robot: the log reader's rules as lines
arrive."""

from __future__ import annotations

import re
from typing import Final

import numpy as np

from robosurvey.errors import LogFormatError
from robosurvey.io.logs.layout import LogIssue, cut_line
from robosurvey.io.logs.rules import (
    BLANKS,
    LogRules,
    Readings,
    RuleState,
    apply_rules,
    read_number,
    read_whole,
    stamp_note,
)
from robosurvey.io.text import is_skipped

__all__ = ["FIELD_ROLES", "CounterStream"]

FIELD_ROLES: Final = ("t", "stamp_ns", "left_total", "right_total")
_BLANK_RUN: Final = re.compile(f"[{BLANKS}]+")


class CounterStream:
    """Counter lines of a live robot, checked by the rules of
    :mod:`robosurvey.io.logs.rules` (the file reader's, applied one line at a time).

    Parameters
    ----------
    rules
        The limits (counter width, jump limit, gaps); see
        :func:`~robosurvey.io.logs.rules.rules_for_robot`.
    fields
        The roles of the fields of each line, in order: ``left_total`` and ``right_total``,
        optionally ``t`` (device seconds) or ``stamp_ns``. Without a time field the host's
        clock is used.

    Attributes
    ----------
    issues
        Every problem so far, in the order found (a gap among the first readings is found
        once the median step is known).
    readings
        Readings accepted so far.
    """

    def __init__(
        self, rules: LogRules, *, fields: tuple[str, ...] = ("left_total", "right_total")
    ) -> None:
        unknown = [f for f in fields if f not in FIELD_ROLES]
        times = [f for f in fields if f in ("t", "stamp_ns")]
        if (
            unknown
            or len(times) > 1
            or sorted(f for f in fields if f not in times) != ["left_total", "right_total"]
        ):
            raise LogFormatError(
                "fields must name left_total and right_total once each (and optionally t "
                f"or stamp_ns), got {','.join(fields)}"
            )
        self.rules = rules
        self.fields = fields
        self._time = times[0] if times else None
        self._state = RuleState(cumulative=True)
        self.issues: list[LogIssue] = []

    @property
    def readings(self) -> int:
        """Readings accepted so far."""
        return self._state.readings

    def feed(self, text: str, line: int, now: float) -> tuple[float, int, int] | None:
        """Take one line (``now``: the host's clock [s], used without a time field).

        Returns ``(time [s], left pulses, right pulses)`` of the interval the reading ends
        (zero counts for the first reading and for an interval rejected as a jump), or None
        for a line that is not a reading (blank, comment, header) or is skipped (its issue
        is added to :attr:`issues`).
        """
        if is_skipped(text.rstrip("\n")):
            return None
        parts = _fields_of(text)
        if parts == list(self.fields):
            return None
        if len(parts) != len(self.fields):
            self.issues.append(
                LogIssue(
                    line=line,
                    kind="columns",
                    message=f"expected {len(self.fields)} columns, got {len(parts)}",
                )
            )
            return None
        values = dict(zip(self.fields, parts, strict=True))
        unreadable, note = False, None
        if self._time == "stamp_ns":
            stamp = read_whole(values["stamp_ns"])
            unreadable = stamp is None
            note = stamp_note(values["stamp_ns"]) if unreadable else None
            time = np.array([stamp or 0], dtype=np.int64)
        elif self._time == "t":
            time = np.array([read_number(values["t"])])
        else:
            time = np.array([now])
        readings = Readings(
            lines=np.array([line], dtype=np.int64),
            time=time,
            left=np.array([read_number(values["left_total"])]),
            right=np.array([read_number(values["right_total"])]),
            unreadable=np.array([unreadable]) if unreadable else None,
            stamps_ns=self._time == "stamp_ns",
            notes={0: note} if note is not None else None,
        )
        before = self._state.readings
        chunk = apply_rules(self.rules, self._state, readings)
        self.issues += chunk.issues
        if self._state.readings == before:
            return None
        if len(chunk) == 0:  # the first reading: no interval yet
            return (float(chunk.start) if chunk.start is not None else now, 0, 0)
        assert chunk.times is not None
        return (float(chunk.times[0]), int(chunk.left[0]), int(chunk.right[0]))

    def cut(self, text: str, line: int) -> LogIssue | None:
        """Take line ``line``, cut short: what arrived after the last line end when the
        stream stopped or the connection was lost. It is reported (and returned) and not
        used, as the file reader treats a log's last line without a line end
        (:func:`~robosurvey.io.logs.layout.cut_line`); None for a blank or comment line, and
        for the header (whole, it is no reading: the file reader takes a header without its
        line end as the header)."""
        if is_skipped(text) or _fields_of(text) == list(self.fields):
            return None
        issue = cut_line(line)
        self.issues.append(issue)
        return issue

    def finish(self) -> list[LogIssue]:
        """Settle what waits for more readings (gaps among the first readings, when the log
        ended before the median step was known); returns the issues this adds."""
        empty = np.zeros(0)
        chunk = apply_rules(
            self.rules,
            self._state,
            Readings(lines=np.zeros(0, dtype=np.int64), time=empty, left=empty, right=empty),
            final=True,
        )
        self.issues += chunk.issues
        return list(chunk.issues)


def _fields_of(text: str) -> list[str]:
    """The fields of a line, split at commas or else at runs of blanks, each stripped of the
    file reader's blanks (and no others)."""
    stripped = text.strip(BLANKS + "\n")
    items = stripped.split(",") if "," in stripped else _BLANK_RUN.split(stripped)
    return [p.strip(BLANKS) for p in items]
