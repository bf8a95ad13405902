"""Encoder logs in: CSV or whitespace-separated text, per-interval or cumulative counts.

A log has a header line naming its columns; blank lines and ``#`` comment lines are skipped,
by the rule every text reader holds (:func:`robosurvey.io.text.is_skipped`). The columns are:

- a timestamp, ``t`` (seconds) or ``stamp_ns`` (integer nanoseconds), optional;
- either per-interval counts ``left,right`` (pulses counted since the previous line) or
  cumulative counter readings ``left_total,right_total`` as a microcontroller prints them.

Other names are mapped with ``columns={"t": "time", "left": "enc_l", ...}``. One set of rules
(:mod:`~robosurvey.io.logs.rules`: numbers, counter range, time order, wrap, jump limit, gaps)
holds for the file reader (:mod:`~robosurvey.io.logs.reader`, chunk by chunk in bounded
memory, :mod:`~robosurvey.io.logs.chunks`) and for a live robot's lines
(:mod:`~robosurvey.io.logs.stream`). Problems are reported with their line numbers, not
guessed away; the readers give counts and issues and leave the integration to the caller.
"""

from robosurvey.io.logs.layout import ROLES, Layout, LogIssue, parse_columns
from robosurvey.io.logs.reader import (
    EncoderLog,
    LogReader,
    iter_encoder_log,
    read_counts_csv,
    read_encoder_log,
)
from robosurvey.io.logs.rules import (
    COUNTERS,
    MEDIAN_WINDOW,
    TIME_UNITS,
    CountChunk,
    CounterKind,
    LogRules,
    rules_for_robot,
)
from robosurvey.io.logs.stream import CounterStream

__all__ = [
    "COUNTERS",
    "MEDIAN_WINDOW",
    "ROLES",
    "TIME_UNITS",
    "CountChunk",
    "CounterKind",
    "CounterStream",
    "EncoderLog",
    "Layout",
    "LogIssue",
    "LogReader",
    "LogRules",
    "iter_encoder_log",
    "parse_columns",
    "read_counts_csv",
    "read_encoder_log",
    "rules_for_robot",
]
