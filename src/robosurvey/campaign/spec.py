"""The campaign file: a study, named axes, fixed values, constraints; and the cases it makes.

A campaign file is TOML (``docs/campaigns.md`` explains each part)::

    [campaign]
    study = "survey"             # survey, mission, umbmark or calibrate
    name = "planner-sweep"       # default: the file's name without .toml
    limit = 30000                # more cases than this need --yes (default 10000)
    where = ["rows <= cols"]     # optional: comparisons between parameters

    [fixed]                      # one value for every case (else the study's default)
    trials = 0

    [axes]                       # every combination of these is one case
    rows = { from = 5, to = 64 }
    cols = { from = 5, to = 64 }
    object = ["0.25x0.25", "0.5x0.25"]
    planner = ["lawnmower", "floodfill", "probabilistic"]

A case is one combination. Its *key* hashes the study, every parameter's canonical value
(axes, fixed values and defaults alike) and the project version, so the same case run again
by the same version is recognised and skipped, and its random *seed* is taken from the key: a
case draws the same numbers wherever and whenever it runs.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import operator
import re
import tomllib
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Final

from robosurvey import __version__
from robosurvey.campaign.studies import Study, get_study
from robosurvey.errors import InputError

__all__ = [
    "DEFAULT_LIMIT",
    "MAX_CASES",
    "Campaign",
    "Case",
    "Constraint",
    "case_key",
    "load_campaign",
    "parse_campaign",
    "seed_of",
]

DEFAULT_LIMIT: Final = 10_000
"""Cases a campaign may have without ``--yes`` unless its file states another ``limit``."""

MAX_CASES: Final = 1_000_000
"""Combinations one run enumerates at most: the machine that starts a campaign holds every
case's parameters (about 1 KiB each) while it runs. Larger studies are split into campaigns."""

_CAMPAIGN_KEYS: Final = ("study", "name", "limit", "where")
_TABLES: Final = ("campaign", "fixed", "axes")
_OPERATORS: Final[dict[str, Callable[[Any, Any], bool]]] = {
    "<=": operator.le,
    ">=": operator.ge,
    "==": operator.eq,
    "!=": operator.ne,
    "<": operator.lt,
    ">": operator.gt,
}
_CONSTRAINT: Final = re.compile(r"^\s*([A-Za-z_]\w*)\s*(<=|>=|==|!=|<|>)\s*(\S+)\s*$")


def case_key(study: str, params: Mapping[str, Any], version: str = __version__) -> str:
    """The key of a case: 32 hex digits of the SHA-256 of its study, canonical parameters
    and project version, written as JSON with sorted keys.

    >>> case_key("survey", {"rows": 5}, "1.0") == case_key("survey", {"rows": 5}, "1.0")
    True
    >>> case_key("survey", {"rows": 5}, "1.0") == case_key("survey", {"rows": 5}, "1.1")
    False
    """
    text = json.dumps(
        {"study": study, "params": params, "version": version},
        sort_keys=True,
        separators=(",", ":"),
        allow_nan=False,
    )
    return hashlib.sha256(text.encode()).hexdigest()[:32]


def seed_of(key: str) -> int:
    """The random seed of a case: the key's first 63 bits, a non-negative int64 (so
    ``robosurvey mission --seed SEED`` reproduces a mission case).

    >>> seed_of("ffffffffffffffff" + "0" * 16) == 2**63 - 1
    True
    """
    return int(key[:16], 16) >> 1


@dataclass(frozen=True, slots=True, kw_only=True)
class Constraint:
    """``left op right``: a comparison of a parameter with another or with a number."""

    left: str
    op: str
    right: str | float
    text: str

    def holds(self, params: Mapping[str, Any]) -> bool:
        """True when the case's values satisfy it (a missing value never does)."""
        a = params[self.left]
        b = params[self.right] if isinstance(self.right, str) else self.right
        if a is None or b is None:
            return False
        return _OPERATORS[self.op](a, b)


@dataclass(frozen=True, slots=True, kw_only=True)
class Case:
    """One combination: its key, its seed and every parameter's canonical value."""

    key: str
    seed: int
    params: Mapping[str, Any]


@dataclass(frozen=True, slots=True, kw_only=True)
class Campaign:
    """A checked campaign file.

    Attributes
    ----------
    name
        Names the campaign; a results folder holds one campaign name and study.
    study
        What each case runs.
    axes
        ``(name, canonical values)`` in file order; their product, filtered by ``where``, is
        the campaign's cases.
    fixed
        Canonical value of every parameter that is not an axis (given or default).
    where
        Constraints every case satisfies.
    limit
        Cases allowed without ``--yes``.
    source
        The campaign file's text, stored beside the results.
    folder
        Where files the campaign names are found (the campaign file's folder).
    """

    name: str
    study: Study
    axes: tuple[tuple[str, tuple[Any, ...]], ...]
    fixed: Mapping[str, Any]
    where: tuple[Constraint, ...]
    limit: int
    source: str
    folder: Path = Path(".")

    def replaced(
        self,
        *,
        axes: Mapping[str, Sequence[Any]] | None = None,
        fixed: Mapping[str, Any] | None = None,
    ) -> Campaign:
        """This campaign with some axes given other values and some fixed values changed,
        each checked as in a file (the report's quick mode shrinks its sweeps this way).
        :attr:`source` stays the file's text.

        Raises
        ------
        InputError
            A name that is not an axis (for ``axes``) or not a fixed parameter (for
            ``fixed``), or a value its parameter does not allow.
        """
        names = [name for name, _ in self.axes]
        new_axes = dict(self.axes)
        for name, values in (axes or {}).items():
            if name not in names:
                raise InputError(f"{name} is not an axis of this campaign ({', '.join(names)})")
            new_axes[name] = _axis_values(self.study, name, list(values), self.folder)
        new_fixed = dict(self.fixed)
        for name, value in (fixed or {}).items():
            if name not in new_fixed:
                raise InputError(f"{name} is not a fixed parameter of this campaign")
            new_fixed[name] = self.study.parameter(name).canonical(value, self.folder)
        return replace(self, axes=tuple((n, new_axes[n]) for n in names), fixed=new_fixed)

    @property
    def combinations(self) -> int:
        """The product of the axes' lengths (before ``where``)."""
        return math.prod(len(values) for _, values in self.axes)

    def parameter_sets(self) -> Iterator[dict[str, Any]]:
        """Every case's canonical parameters, in the order of :meth:`cases`."""
        if self.combinations > MAX_CASES:
            raise InputError(
                f"the axes make {self.combinations:,} combinations; one run enumerates at "
                f"most {MAX_CASES:,} (about 1 KiB each on the machine that starts it): split "
                "the campaign into several"
            )
        names = [name for name, _ in self.axes]
        order = [p.name for p in self.study.parameters]
        for values in itertools.product(*(v for _, v in self.axes)):
            params = {**self.fixed, **dict(zip(names, values, strict=True))}
            if all(c.holds(params) for c in self.where):
                yield {name: params[name] for name in order}

    def count(self) -> int:
        """Number of cases."""
        return sum(1 for _ in self.parameter_sets())

    def check_size(self, *, yes: bool) -> int:
        """The number of cases; refuses more than :attr:`limit` unless ``yes``."""
        n = self.count()
        if n == 0:
            raise InputError(
                "the campaign has no cases: its where constraints exclude every combination"
            )
        if n > self.limit and not yes:
            raise InputError(
                f"the campaign has {n:,} cases, more than its limit of {self.limit:,}: pass "
                "--yes to run them all (or raise limit in [campaign])"
            )
        return n

    def cases(self, version: str = __version__) -> list[Case]:
        """Every case, in the order of the axes (the last axis varies fastest)."""
        out = []
        for params in self.parameter_sets():
            key = case_key(self.study.name, params, version)
            out.append(Case(key=key, seed=seed_of(key), params=params))
        return out

    def column_values(self, case: Case) -> dict[str, Any]:
        """The values of a case's parameter columns (labels for robots and data sets)."""
        return {p.name: p.column_value(case.params[p.name]) for p in self.study.parameters}


def load_campaign(path: str | Path) -> Campaign:
    """Read and check a campaign file (see :func:`parse_campaign`)."""
    from robosurvey.io.text import read_user_text

    path = Path(path)
    text = read_user_text(path, what="campaign file", error=InputError)
    try:
        return parse_campaign(text, folder=path.resolve().parent, default_name=path.stem)
    except InputError as err:  # name the file: the message may be about any of its lines
        raise type(err)(f"{path}: {err}") from err


def parse_campaign(text: str, *, folder: Path, default_name: str = "campaign") -> Campaign:
    """Check a campaign file's text; files it names are relative to ``folder``.

    Raises
    ------
    InputError
        Invalid TOML, an unknown table, key, study or parameter, an empty axis, a repeated
        value, a parameter given twice, a bad constraint, or a value the parameter does not
        allow; the message names it and what is allowed.
    """
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise InputError(f"the campaign file is not valid TOML: {err}") from err
    unknown = sorted(set(doc) - set(_TABLES))
    if unknown:
        raise InputError(
            f"unknown table(s) {', '.join(unknown)} in the campaign file; allowed: "
            + ", ".join(_TABLES)
        )
    head = _table(doc, "campaign")
    bad = sorted(set(head) - set(_CAMPAIGN_KEYS))
    if bad:
        raise InputError(
            f"unknown key(s) {', '.join(bad)} in [campaign]; allowed: {', '.join(_CAMPAIGN_KEYS)}"
        )
    if "study" not in head:
        raise InputError('[campaign] needs study = "survey", "mission", "umbmark" or "calibrate"')
    study = (
        get_study(head["study"])
        if isinstance(head["study"], str)
        else get_study(repr(head["study"]))
    )
    name = head.get("name", default_name)
    if not isinstance(name, str) or not name.strip():
        raise InputError(f"[campaign] name must be a non-empty string, got {name!r}")
    limit = head.get("limit", DEFAULT_LIMIT)
    if isinstance(limit, bool) or not isinstance(limit, int) or limit < 1:
        raise InputError(f"[campaign] limit must be a positive whole number, got {limit!r}")

    given_fixed, given_axes = _table(doc, "fixed"), _table(doc, "axes")
    if not given_axes:
        raise InputError("the campaign file has no [axes]: name at least one parameter to vary")
    for name_ in [*given_fixed, *given_axes]:
        study.parameter(name_)
    twice = sorted(set(given_fixed) & set(given_axes))
    if twice:
        raise InputError(f"{', '.join(twice)} given both in [fixed] and in [axes]")
    axes = tuple(
        (axis, _axis_values(study, axis, raw, folder)) for axis, raw in given_axes.items()
    )
    fixed = {
        p.name: p.canonical(given_fixed.get(p.name, p.default), folder)
        for p in study.parameters
        if p.name not in given_axes
    }
    where = _constraints(study, head.get("where", []))
    return Campaign(
        name=name.strip(),
        study=study,
        axes=axes,
        fixed=fixed,
        where=where,
        limit=limit,
        source=text,
        folder=folder,
    )


def _table(doc: Mapping[str, Any], name: str) -> dict[str, Any]:
    table = doc.get(name, {})
    if not isinstance(table, dict):
        raise InputError(f"{name} must be a table ([{name}]), got {table!r}")
    return table


def _axis_values(study: Study, axis: str, raw: Any, folder: Path) -> tuple[Any, ...]:
    parameter = study.parameter(axis)
    if isinstance(raw, dict):
        values = _range(axis, raw)
    elif isinstance(raw, list):
        values = raw
    else:
        raise InputError(
            f"axis {axis} must be a list or a range {{ from = A, to = B }}, got {raw!r} "
            "(one value for every case goes in [fixed])"
        )
    if not values:
        raise InputError(f"axis {axis} is empty: give it at least one value")
    canonical = tuple(parameter.canonical(v, folder) for v in values)
    seen: dict[str, Any] = {}
    for given, value in zip(values, canonical, strict=True):
        text = json.dumps(value, sort_keys=True)
        if text in seen:
            raise InputError(
                f"axis {axis} repeats a value: {seen[text]!r} and {given!r} are the same"
            )
        seen[text] = given
    return canonical


def _range(axis: str, spec: Mapping[str, Any]) -> list[Any]:
    """``{from, to[, step]}`` of whole numbers or ``{from, to, count}`` evenly spaced."""
    keys = set(spec)
    bounds = [spec.get(k) for k in ("from", "to", "step", "count") if k in spec]
    if any(isinstance(v, bool) or not isinstance(v, int | float) for v in bounds):
        raise InputError(f"axis {axis}: range bounds must be numbers, got {dict(spec)!r}")
    if keys == {"from", "to", "count"}:
        start, stop, count = float(spec["from"]), float(spec["to"]), spec["count"]
        if not isinstance(count, int) or not 1 <= count <= MAX_CASES:
            raise InputError(
                f"axis {axis}: count must be a whole number from 1 to {MAX_CASES:,} (a "
                f"campaign's most cases), got {count!r}"
            )
        if count == 1:
            return [start]
        # rounded to 12 significant digits: the numbers a person would type (0.9995, not
        # 0.9994999999999999), far inside any physical tolerance
        inner = (start + (stop - start) * k / (count - 1) for k in range(1, count - 1))
        return [start, *(float(f"{v:.12g}") for v in inner), stop]
    if keys in ({"from", "to"}, {"from", "to", "step"}):
        start_, stop_, step_ = spec["from"], spec["to"], spec.get("step", 1)
        if not all(isinstance(v, int) for v in (start_, stop_, step_)) or step_ < 1:
            raise InputError(
                f"axis {axis}: from/to/step must be whole numbers with step >= 1 (use count "
                f"for evenly spaced numbers), got {dict(spec)!r}"
            )
        values = range(start_, stop_ + 1, step_)
        if len(values) > MAX_CASES:  # listed whole, it ran out of memory ("not enough memory")
            raise InputError(
                f"axis {axis}: {{ from = {start_}, to = {stop_}, step = {step_} }} is "
                f"{len(values)} values; a campaign may have at most {MAX_CASES:,} cases (split "
                "it into campaigns)"
            )
        return list(values)
    raise InputError(
        f"axis {axis}: a range is {{ from = A, to = B }} (whole numbers, optional step) or "
        f"{{ from = A, to = B, count = N }}, got {dict(spec)!r}"
    )


def _constraints(study: Study, raw: Any) -> tuple[Constraint, ...]:
    if not isinstance(raw, list) or not all(isinstance(t, str) for t in raw):
        raise InputError(
            f'[campaign] where must be a list of strings like "rows <= cols", got {raw!r}'
        )
    out = []
    for text in raw:
        match = _CONSTRAINT.match(text)
        if match is None:
            raise InputError(
                f"constraint {text!r} must read NAME OP NAME-or-NUMBER with OP one of "
                + " ".join(_OPERATORS)
            )
        left, op, right_text = match.groups()
        right: str | float
        try:
            right = float(right_text)
        except ValueError:
            right = right_text
        else:
            if not math.isfinite(right):
                raise InputError(f"constraint {text!r}: {right_text} is not a finite number")
        for name in (left, right):
            if isinstance(name, str) and study.parameter(name).column == "str":
                raise InputError(f"constraint {text!r}: {name} is not a number")
        out.append(Constraint(left=left, op=op, right=right, text=text))
    return tuple(out)
