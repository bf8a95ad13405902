"""The convention of ``benchmarks/``: every script returns rows; ``make bench`` prints one table.

A benchmark script is a file ``benchmarks/NAME.py`` (a name not starting with ``_``) with a
function ``rows() -> list[Row]``. Each :class:`Row` is one figure measured against a reference
measured in the same run, interleaved with it (figure, reference, figure, reference, ...), so
that the drift of a shared machine moves both alike. :func:`timed` does that for timings.
``benchmarks/_run.py`` (``make bench``) imports every script, calls ``rows()`` and prints one
table: best and median of the figure, of the reference and of their ratio (each run's figure
over the same run's reference), the target and whether the median meets it. A script run on
its own (``python benchmarks/NAME.py``) prints its own rows the same way.
"""

from __future__ import annotations

import json
import math
import os
import statistics
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

RUNS = 5
"""Runs of each figure and its reference (the issue's minimum)."""


@dataclass(frozen=True, slots=True, kw_only=True)
class Target:
    """A target on the median of the figure or of the ratio: ``at_most`` and/or ``at_least``."""

    on: Literal["figure", "ratio"]
    at_most: float | None = None
    at_least: float | None = None

    def met(self, value: float) -> bool:
        """Whether ``value`` (the median) meets the target."""
        low = self.at_least is None or value >= self.at_least
        high = self.at_most is None or value <= self.at_most
        return low and high

    def __str__(self) -> str:
        parts = []
        if self.at_least is not None:
            parts.append(f">= {_number(self.at_least)}")
        if self.at_most is not None:
            parts.append(f"<= {_number(self.at_most)}")
        return f"{self.on} {' and '.join(parts)}"


@dataclass(frozen=True, slots=True, kw_only=True)
class Row:
    """One line of the table.

    ``figures`` and ``references`` hold one value per run, paired by position; ``unit`` is the
    unit of both (``s``, ``MiB``, ``lines/s``...). ``higher_is_better`` picks which end is
    "best" (throughputs; for times and memory the lowest is best).
    """

    name: str
    unit: str
    figures: tuple[float, ...]
    reference: str
    references: tuple[float, ...]
    higher_is_better: bool = False
    targets: tuple[Target, ...] = field(default=())
    note: str = ""

    def __post_init__(self) -> None:
        if len(self.figures) != len(self.references) or not self.figures:
            raise ValueError(f"{self.name}: figures and references must pair up, one per run")

    @classmethod
    def once(
        cls, name: str, unit: str, figure: float, reference: str, against: float, **more: Any
    ) -> Row:
        """A figure computed once (an E[T], a bound: not timed) against one reference value."""
        return cls(
            name=name,
            unit=unit,
            figures=(figure,),
            reference=reference,
            references=(against,),
            **more,
        )

    @property
    def ratios(self) -> tuple[float, ...]:
        """Each run's figure over the same run's reference."""
        pairs = zip(self.figures, self.references, strict=True)
        return tuple(f / r if r else math.inf for f, r in pairs)

    def best(self, values: Sequence[float]) -> float:
        """The best of ``values``: the highest for throughputs, else the lowest."""
        return max(values) if self.higher_is_better else min(values)

    def verdict(self) -> str:
        """``met`` when the medians meet every target, ``MISSED`` otherwise, ``-`` without."""
        if not self.targets:
            return "-"
        medians = {
            "figure": statistics.median(self.figures),
            "ratio": statistics.median(self.ratios),
        }
        return "met" if all(t.met(medians[t.on]) for t in self.targets) else "MISSED"

    def cells(self) -> list[str]:
        """The row as table cells."""

        def pair(values: Sequence[float]) -> str:
            return f"{_number(self.best(values))} / {_number(statistics.median(values))}"

        return [
            self.name,
            f"{pair(self.figures)} {self.unit}",
            self.reference,
            f"{pair(self.references)} {self.unit}",
            pair(self.ratios),
            ", ".join(str(t) for t in self.targets) or "-",
            self.verdict(),
        ]


def timed(
    name: str,
    figure: Callable[[], Any],
    reference_name: str,
    reference: Callable[[], Any],
    *,
    runs: int = RUNS,
    per: float | None = None,
    unit: str = "s",
    targets: tuple[Target, ...] = (),
    note: str = "",
    clock: Literal["wall", "cpu"] = "wall",
) -> Row:
    """Time ``figure`` and ``reference`` alternately, ``runs`` times each (after one warm-up
    call of each). With ``per`` (items handled per call) the row holds throughputs,
    ``per / seconds`` in ``unit``; otherwise seconds.

    ``clock="cpu"`` measures this process's CPU time instead of wall time: steadier on a
    loaded machine, and fair only when figure and reference both run on one thread (the row
    says so in its name)."""
    timer = time.perf_counter if clock == "wall" else time.process_time
    figure()
    reference()
    figures, references = [], []
    for _ in range(runs):
        figures.append(_seconds(figure, timer))
        references.append(_seconds(reference, timer))
    if per is not None:
        return Row(
            name=name,
            unit=unit,
            figures=tuple(per / s for s in figures),
            reference=reference_name,
            references=tuple(per / s for s in references),
            higher_is_better=True,
            targets=targets,
            note=note,
        )
    return Row(
        name=name,
        unit=unit,
        figures=tuple(figures),
        reference=reference_name,
        references=tuple(references),
        targets=targets,
        note=note,
    )


def cached_bytecode(folder: Path, **more: str) -> dict[str, str]:
    """This environment, with ``.pyc`` files written to and read from ``folder`` (and
    ``more``), as a user's installed package has them."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    return {**env, "PYTHONPYCACHEPREFIX": str(folder), **more}


def process(argv: list[str], env: dict[str, str] | None = None) -> Callable[[], None]:
    """A function running ``argv`` as a process (its output kept out of the table)."""

    def run() -> None:
        subprocess.run(argv, check=True, capture_output=True, env=env)

    return run


def _seconds(func: Callable[[], Any], timer: Callable[[], float] = time.perf_counter) -> float:
    start = timer()
    func()
    return timer() - start


def peak_rss_mib(code: str) -> float:
    """Peak resident memory [MiB] that running ``code`` adds to a fresh interpreter, over
    what its imports (the ``import`` lines at the top of ``code``) take.

    The code runs in a subprocess, so the figure includes memory no Python tracer sees (a
    columnar engine's buffers, say). Linux only: the peak is the kernel's ``VmHWM``, reset
    after the imports through ``/proc/self/clear_refs``."""
    lines = code.strip().splitlines()
    split = next((i for i, line in enumerate(lines) if not line.startswith(("import", "from"))), 0)
    script = "\n".join(
        [
            "import json, re",
            *lines[:split],
            "def status(key):",
            "    text = open('/proc/self/status').read()",
            "    return int(re.search(key + r':\\s+(\\d+) kB', text).group(1))",
            "open('/proc/self/clear_refs', 'w').write('5')",
            "before = status('VmRSS')",
            *lines[split:],
            "print(json.dumps((status('VmHWM') - before) / 1024))",
        ]
    )
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    done = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, check=True, env=env
    )
    return float(json.loads(done.stdout.strip().splitlines()[-1]))


HEADER = [
    "benchmark",
    "figure best / median",
    "reference",
    "reference best / median",
    "ratio best / median",
    "target (on the median)",
    "met",
]


def table(rows: Sequence[Row]) -> str:
    """A Markdown table of ``rows``, with their notes below it."""
    body = [HEADER, *(row.cells() for row in rows)]
    widths = [max(len(line[i]) for line in body) for i in range(len(HEADER))]

    def line(cells: Sequence[str]) -> str:
        return "| " + " | ".join(c.ljust(w) for c, w in zip(cells, widths, strict=True)) + " |"

    out = [line(HEADER), "|" + "|".join("-" * (w + 2) for w in widths) + "|"]
    out += [line(cells) for cells in body[1:]]
    notes = [f"- {row.name}: {row.note}" for row in rows if row.note]
    return "\n".join(out + (["", *notes] if notes else []))


def load() -> str:
    """The machine's load averages (1, 5, 15 min) and its core count, as text."""
    one, five, fifteen = os.getloadavg()
    return f"load average {one:.2f} {five:.2f} {fifteen:.2f} on {os.cpu_count()} cores"


def _number(value: float) -> str:
    if value == 0 or not math.isfinite(value):
        return f"{value:g}"
    magnitude = abs(value)
    if magnitude >= 1e6:
        return f"{value / 1e6:.3g}M"
    if magnitude >= 1000:
        return f"{value:.0f}"
    return f"{value:.3g}"


def main(rows: Callable[[], list[Row]]) -> None:
    """Print a script's own rows (what ``if __name__ == "__main__"`` calls)."""
    print(load())
    print(table(rows()))
