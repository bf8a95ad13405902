"""The differential-drive robot: its specification, the paper's robot, TOML files.

A :class:`RobotSpec` holds what the paper's section III.B asks for (encoder resolution, robot
width, wheel circumference, wheel speed) plus the estimation interval T and the encoder kind,
all in SI units. The quantities the paper derives from them (eq. 2-5) are properties; where
the paper's eq. 4 simplifies eq. 3 wrongly, both the paper's constant and the correct
kinematics are exposed, so the paper's numbers can be reproduced and corrected side by side.

TOML files state every quantity with its unit::

    name = "paper"
    resolution = "0.544cm"      # wheel travel per encoder pulse (or pulses_per_revolution = 28.87)
    width = "15cm"              # wheel separation W
    wheel_diameter = "5cm"
    speed = "60rpm"             # wheel speed S
    interval = "0.25s"          # estimation interval T
    encoder = "single"          # "single" (unsigned counts) or "quadrature" (signed counts)
    left_scale = 1.0            # calibrated wheel-diameter multipliers (optional)
    right_scale = 1.0
    max_wheel_speed = "300rpm"  # the fastest a wheel can turn (optional): the log reader's
                                # limit on the pulses of one interval
    scrub = 0.0                 # effective wheelbase b (1 + scrub u) (optional, see RobotSpec)
    wheel_noise = "2e-5m"       # each wheel's travel variance per metre travelled (optional)
    calibration_covariance = [[1.6e-5, 1.5e-5, 1.8e-5],   # covariance of the relative errors
                              [1.5e-5, 1.5e-5, 1.6e-5],   # of the left wheel, right wheel and
                              [1.8e-5, 1.6e-5, 4.8e-5]]   # wheelbase (optional)
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any, Final, Literal, get_args

from robosurvey.choices import TURN_KINDS, TurnKind
from robosurvey.covariances import check_covariance
from robosurvey.errors import SpecError, UnitError
from robosurvey.units import (
    CM,
    RPM,
    format_length,
    parse_angular_speed,
    parse_length,
    parse_time,
)

__all__ = [
    "PAPER_ROBOT",
    "PRESETS",
    "TURN_KINDS",
    "EncoderKind",
    "RobotSpec",
    "TurnKind",
    "load_robot",
    "resolve_robot",
    "robot_from_toml",
    "robot_to_toml",
]

EncoderKind = Literal["single", "quadrature"]
"""``single``: one channel, unsigned counts, direction known from the motor command;
``quadrature``: two channels, signed counts."""


ENCODER_KINDS: Final[tuple[str, ...]] = get_args(EncoderKind)


@dataclass(frozen=True, slots=True, kw_only=True)
class RobotSpec:
    """A differential-drive robot with wheel encoders, in SI units.

    Parameters
    ----------
    resolution
        Wheel travel per encoder pulse of a nominal wheel [m] (the paper's R, eq. 5-6).
    wheel_separation
        Distance between the wheel contact points [m] (the paper's robot width W).
    wheel_diameter
        Nominal wheel diameter [m] (the paper's D_w).
    wheel_speed
        Wheel angular speed when driving [rad/s] (the paper's S, given in rpm), or None when
        not stated: integrating a log with timestamps does not need it; what does (the
        simulator, eq. 2-5, the planners' times) raises :class:`SpecError` saying so.
    interval
        Estimation interval T [s]: the pose is computed every T seconds; or None when not
        stated (a log with timestamps brings its own), raising where it is needed.
    encoder
        ``"single"`` (unsigned counts) or ``"quadrature"`` (signed counts).
    left_scale, right_scale
        Multipliers of the nominal wheel diameter found by calibration (1.0 when nominal);
        the wheel travel per pulse scales with them. They play the role of ROS
        ``diff_drive_controller``'s ``left_wheel_radius_multiplier`` and
        ``right_wheel_radius_multiplier``.
    max_wheel_speed
        The fastest either wheel can turn [rad/s] (the motors' no-load speed, say), or None
        when not stated. It is a physical limit, not the driving speed: the log readers reject
        an interval with more pulses than the wheel can make in it
        (:mod:`robosurvey.io.logs`). ``wheel_speed`` is never used as that limit.
    scrub
        Wheel scrub: the effective wheelbase is ``b (1 + scrub u)``, ``u = |d_r - d_l| /
        (|d_l| + |d_r|)`` the interval's share of turning (0 driving straight, ``b / 2R`` on
        an arc of radius R, 1 turning on the spot). 0 (default) is the rigid kinematics of
        the paper's eq. 3; a calibration from whole trajectories may estimate it
        (:mod:`robosurvey.odometry.trajectory_fit`). Must exceed -1.
    wheel_noise
        Chong and Kleeman's (1997) wheel error model: each wheel's travel in an interval is off
        by a zero-mean error of variance ``wheel_noise |d|`` (``d`` that wheel's travel) [m];
        0 (default) when unknown. :mod:`robosurvey.odometry.uncertainty` propagates it to the
        pose covariance and estimates it from repeated runs.
    calibration_covariance
        The calibration's own error: the 3 x 3 covariance of the relative errors of the left
        wheel's travel per pulse, the right wheel's and the wheelbase (dimensionless, rows
        and columns in that order), or None when not stated. The uncertainty propagator adds
        its effect on the pose (:mod:`robosurvey.odometry.uncertainty`, the systematic term);
        ``calibrate fit`` estimates it from the scatter of leave-one-set-out calibrations.
    name
        A label for reports.
    source
        Where the spec was read (``"r.toml"``), for messages; not part of its value.

    Examples
    --------
    >>> spec = PAPER_ROBOT
    >>> round(spec.straight_speed, 4), round(spec.d_max * 100, 4)   # m/s, cm per interval
    (0.1571, 3.927)
    >>> round(math.degrees(spec.a_max), 6), round(math.degrees(spec.a_max_paper), 6)
    (15.0, 30.0)
    """

    resolution: float
    wheel_separation: float
    wheel_diameter: float
    wheel_speed: float | None
    interval: float | None
    encoder: EncoderKind = "single"
    left_scale: float = 1.0
    right_scale: float = 1.0
    max_wheel_speed: float | None = None
    scrub: float = 0.0
    wheel_noise: float = 0.0
    calibration_covariance: tuple[tuple[float, float, float], ...] | None = None
    name: str = field(default="robot")
    source: str | None = field(default=None, compare=False, repr=False)

    def __post_init__(self) -> None:
        for f in ("resolution", "wheel_separation", "wheel_diameter", "wheel_speed", "interval"):
            if getattr(self, f) is not None or f not in OPTIONAL_DRIVING:
                _check_positive(f, getattr(self, f))
        for f in ("left_scale", "right_scale"):
            _check_positive(f, getattr(self, f))
        for f, (low, high, shown) in PHYSICAL_RANGES.items():
            value = getattr(self, f)
            if value is not None and not low <= value <= high:
                raise SpecError(f"{f} {_show(f, value)} is outside the physical range {shown}")
        if self.resolution > self.circumference:
            raise SpecError(
                f"resolution {_show('resolution', self.resolution)} is more than the wheel "
                f"circumference {_show('resolution', self.circumference)}: an encoder gives at "
                "least one pulse per revolution"
            )
        top = self.max_wheel_speed
        if top is not None:
            _check_positive("max_wheel_speed", top)
            if self.wheel_speed is not None and math.isfinite(top) and top < self.wheel_speed:
                raise SpecError(
                    f"max_wheel_speed {top / RPM:.4g} rpm is below speed "
                    f"{self.wheel_speed / RPM:.4g} rpm: the fastest a wheel can turn must be "
                    "at least the speed it drives at"
                )
        if isinstance(self.scrub, bool) or not isinstance(self.scrub, int | float):
            raise SpecError(f"scrub must be a number, got {self.scrub!r}")
        if not (math.isfinite(self.scrub) and self.scrub > -1):
            raise SpecError(f"scrub must be a finite number above -1, got {self.scrub!r}")
        if isinstance(self.wheel_noise, bool) or not isinstance(self.wheel_noise, int | float):
            raise SpecError(f"wheel_noise must be a length, got {self.wheel_noise!r}")
        if not (math.isfinite(self.wheel_noise) and self.wheel_noise >= 0):
            raise SpecError(f"wheel_noise must be a finite length >= 0, got {self.wheel_noise!r}")
        if self.calibration_covariance is not None:
            _check_calibration_covariance(self.calibration_covariance)
        if self.encoder not in ENCODER_KINDS:
            raise SpecError(
                f"encoder must be one of {', '.join(ENCODER_KINDS)}, got {self.encoder!r}"
            )

    def needed(self, key: Literal["speed", "interval"], what: str) -> float:
        """The spec's ``wheel_speed`` (``key`` ``"speed"``, as the robot file names it) or
        ``interval``; ``what`` needs it (``"simulating"``), for the message.

        Raises
        ------
        SpecError
            The spec does not state it: the message names what needs it and the file to add
            it to.

        >>> from dataclasses import replace
        >>> replace(PAPER_ROBOT, wheel_speed=None).needed("speed", "simulating")
        Traceback (most recent call last):
        ...
        robosurvey.errors.SpecError: simulating needs the robot's speed ... to the robot 'paper'
        """
        value = self.wheel_speed if key == "speed" else self.interval
        if value is not None:
            return value
        where = self.source if self.source is not None else f"the robot {self.name!r}"
        meaning, example = _DRIVING_KEYS[key]
        raise SpecError(
            f"{what} needs the robot's {key} ({meaning}); add {key} = {example} (say) to {where}"
        )

    # --- eq. 2-5 -------------------------------------------------------------------------
    @property
    def circumference(self) -> float:
        """Nominal wheel circumference C_w = pi D_w [m]."""
        return math.pi * self.wheel_diameter

    @property
    def straight_speed(self) -> float:
        """Speed of the axle centre when both wheels drive [m/s]: S C_w / 60 with S in rpm."""
        return self.needed("speed", "simulating or timing a drive") * self.wheel_diameter / 2.0

    @property
    def d_max(self) -> float:
        """Largest distance a wheel travels in one interval, D_max = S C_w T / 60 (eq. 2) [m]."""
        return self.straight_speed * self.needed("interval", "D_max (eq. 2)")

    @property
    def a_max(self) -> float:
        """Largest heading change in one interval when turning on one wheel [rad] (eq. 3).

        One wheel travels D_max while the other is inhibited, so the robot turns D_max / W.
        Eq. 3 of the paper states this correctly; its simplification eq. 4 does not (see
        :attr:`a_max_paper`).
        """
        return self.d_max / self.wheel_separation

    @property
    def a_max_paper(self) -> float:
        """The paper's eq. 4, A_max = 6 S D_w T / W degrees with S in rpm, in radians.

        Since C_w = pi D_w, eq. 3 simplifies to 3 S D_w T / W, not 6: this constant is twice
        the true turn (30 degrees instead of 15 for the paper's robot). It is kept to reproduce
        the paper's eq. 12-15, which use it.
        """
        rpm = self.needed("speed", "A_max (eq. 4)") / RPM
        interval = self.needed("interval", "A_max (eq. 4)")
        return math.radians(
            6.0 * rpm * self.wheel_diameter / CM * interval / (self.wheel_separation / CM)
        )

    @property
    def p_max(self) -> float:
        """Largest pulse count of one encoder in one interval, P_max = D_max / R (eq. 5)."""
        return self.d_max / self.resolution

    @property
    def pulses_per_revolution(self) -> float:
        """Encoder pulses per wheel revolution, C_w / R."""
        return self.circumference / self.resolution

    @property
    def max_pulse_rate(self) -> float | None:
        """Most pulses per second one encoder can count, from :attr:`max_wheel_speed`
        (``max_wheel_speed / 2 pi`` revolutions per second times the pulses per revolution);
        None when the spec states no maximum wheel speed."""
        if self.max_wheel_speed is None:
            return None
        return self.max_wheel_speed / (2.0 * math.pi) * self.pulses_per_revolution

    @property
    def meters_per_pulse(self) -> tuple[float, float]:
        """Wheel travel per pulse of the (left, right) wheel [m], calibration included."""
        return (self.resolution * self.left_scale, self.resolution * self.right_scale)

    @property
    def wheel_diameters(self) -> tuple[float, float]:
        """Effective (left, right) wheel diameters [m], calibration included."""
        return (self.wheel_diameter * self.left_scale, self.wheel_diameter * self.right_scale)

    def ros_multipliers(self, nominal: RobotSpec) -> dict[str, float]:
        """This spec's calibration as ROS ``diff_drive_controller`` multipliers of ``nominal``."""
        return {
            "left_wheel_radius_multiplier": self.left_scale / nominal.left_scale,
            "right_wheel_radius_multiplier": self.right_scale / nominal.right_scale,
            "wheel_separation_multiplier": self.wheel_separation / nominal.wheel_separation,
        }

    def turn_time(self, kind: TurnKind = "pivot", angle: float = math.pi / 2) -> float:
        """Time of a turn by ``angle`` [rad] at wheel speed [s].

        ``pivot`` (one wheel inhibited) drives the outer wheel along an arc of radius W;
        ``spin`` drives both wheels along arcs of radius W / 2, so it takes half as long.
        """
        if kind not in TURN_KINDS:
            raise SpecError(f"turn kind must be one of {', '.join(TURN_KINDS)}, got {kind!r}")
        radius = self.wheel_separation if kind == "pivot" else self.wheel_separation / 2.0
        return abs(angle) * radius / self.straight_speed


OPTIONAL_DRIVING: Final = ("wheel_speed", "interval")
"""The fields a spec may leave unstated (None): only driving and sampling on the clock need
them (:meth:`RobotSpec.needed`)."""
_DRIVING_KEYS: Final = {
    "speed": ("how fast its wheels turn when driving", '"60rpm"'),
    "interval": ("the estimation interval T, the sample period of a log without times", '"0.25s"'),
}

PHYSICAL_RANGES: Final[dict[str, tuple[float, float, str]]] = {
    "resolution": (1e-9, 10.0, "1 nm to 10 m per pulse"),
    "wheel_separation": (1e-3, 100.0, "1 mm to 100 m (the robot width W)"),
    "wheel_diameter": (1e-3, 100.0, "1 mm to 100 m"),
    "wheel_speed": (1e-6, 10000 * RPM, "up to 10000 rpm"),
    "interval": (1e-6, 3600.0, "1 us to 1 h"),
    "left_scale": (0.5, 2.0, "0.5 to 2 (a calibrated wheel within a factor 2 of nominal)"),
    "right_scale": (0.5, 2.0, "0.5 to 2 (a calibrated wheel within a factor 2 of nominal)"),
}
"""Allowed ranges of the spec's quantities (SI), wide enough for any wheeled robot from a
toy to a mining truck; values outside are refused as typing errors or unit mistakes."""


def _show(name: str, value: float) -> str:
    if name in ("resolution", "wheel_separation", "wheel_diameter"):
        return format_length(value)
    if name == "wheel_speed":
        return f"{value / RPM:.6g} rpm"
    if name == "interval":
        return f"{value:.6g} s"
    return f"{value:.6g}"


def _check_calibration_covariance(value: object) -> None:
    """A 3 x 3 covariance (:func:`~robosurvey.covariances.check_covariance`'s rule, which the
    uncertainty propagator applies too) as nested tuples of numbers."""
    shown = "calibration_covariance must be a symmetric positive semi-definite 3 x 3 matrix"
    rows = value if isinstance(value, tuple) else ()
    if len(rows) != 3 or not all(
        isinstance(r, tuple)
        and len(r) == 3
        and all(isinstance(v, int | float) and not isinstance(v, bool) for v in r)
        for r in rows
    ):
        raise SpecError(f"{shown} (nested tuples of numbers), got {value!r}")
    check_covariance(rows, "calibration_covariance", error=SpecError)


def _check_positive(name: str, value: object) -> None:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise SpecError(f"{name} must be a positive number, got {value!r}")
    if not (math.isfinite(value) and value > 0):
        raise SpecError(f"{name} must be positive and finite, got {value!r}")


PAPER_ROBOT: Final = RobotSpec(
    name="paper",
    resolution=0.544 * CM,
    wheel_separation=15 * CM,
    wheel_diameter=5 * CM,
    wheel_speed=60 * RPM,
    interval=0.25,
    encoder="single",
)
"""The paper's robot (section III.E): T = 0.25 s, S = 60 rpm, W = 15 cm, D_w = 5 cm,
R = 0.544 cm/pulse, single-channel shaft encoders."""

PRESETS: Final[dict[str, RobotSpec]] = {"paper": PAPER_ROBOT}
"""Built-in robots by name."""

# TOML keys and how each is read.
_LENGTH_KEYS: Final = {
    "resolution": "resolution",
    "width": "wheel_separation",
    "wheel_diameter": "wheel_diameter",
    "wheel_noise": "wheel_noise",
}
_TOML_KEYS: Final = (
    "name",
    "resolution",
    "pulses_per_revolution",
    "width",
    "wheel_diameter",
    "speed",
    "interval",
    "encoder",
    "left_scale",
    "right_scale",
    "max_wheel_speed",
    "scrub",
    "wheel_noise",
    "calibration_covariance",
)


def robot_from_toml(text: str, *, source: str = "robot file") -> RobotSpec:
    """Build a :class:`RobotSpec` from TOML text with explicit units.

    Required: ``width``, ``wheel_diameter`` and one of ``resolution`` (a length per pulse) or
    ``pulses_per_revolution`` (a number). Optional: ``speed`` and ``interval`` (needed to
    simulate, plan or read a log without timestamps, and an error there when missing:
    :meth:`RobotSpec.needed`), ``name``, ``encoder``, ``left_scale``, ``right_scale``,
    ``scrub``, ``wheel_noise``, ``max_wheel_speed`` (an angular speed with its unit, e.g.
    ``"300rpm"``), ``calibration_covariance`` (a 3 x 3 array of numbers: relative errors, no unit).

    Raises
    ------
    SpecError
        Unknown keys, missing keys, or values without units.

    Examples
    --------
    >>> spec = robot_from_toml('''
    ... width = "20cm"
    ... wheel_diameter = "84mm"
    ... pulses_per_revolution = 2796.8
    ... speed = "100rpm"
    ... interval = "50ms"
    ... encoder = "quadrature"
    ... ''')
    >>> round(spec.resolution * 1e6, 3)   # micrometres per tick
    94.356
    """
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise SpecError(f"{source}: not valid TOML: {err}") from err
    return _robot_from_mapping(data, source=source)


def _robot_from_mapping(data: dict[str, Any], *, source: str) -> RobotSpec:
    unknown = sorted(set(data) - set(_TOML_KEYS))
    if unknown:
        raise SpecError(
            f"{source}: unknown key(s) {', '.join(unknown)}; allowed: {', '.join(_TOML_KEYS)}"
        )
    missing = [k for k in ("width", "wheel_diameter") if k not in data]
    if "resolution" in data and "pulses_per_revolution" in data:
        raise SpecError(
            f"{source}: give exactly one of resolution, pulses_per_revolution, not both (each "
            "fixes the wheel travel per pulse)"
        )
    if "resolution" not in data and "pulses_per_revolution" not in data:
        missing.append("exactly one of resolution, pulses_per_revolution")
    if missing:
        raise SpecError(f"{source}: missing {', '.join(missing)}")
    values: dict[str, Any] = {}
    readers = [(key, attr, parse_length) for key, attr in _LENGTH_KEYS.items() if key in data]
    readers += [
        (key, attr, parse)
        for key, attr, parse in (
            ("speed", "wheel_speed", parse_angular_speed),
            ("interval", "interval", parse_time),
            ("max_wheel_speed", "max_wheel_speed", parse_angular_speed),
        )
        if key in data
    ]
    values.update(dict.fromkeys(OPTIONAL_DRIVING))
    for key, attr, parse in readers:
        try:
            values[attr] = parse(data[key], default_unit=None)
        except UnitError as err:
            raise SpecError(f"{source}: {key}: {err}") from err
    if "pulses_per_revolution" in data:
        ppr = data["pulses_per_revolution"]
        try:
            _check_positive("pulses_per_revolution", ppr)
        except SpecError as err:
            raise SpecError(f"{source}: {err}") from err
        values["resolution"] = math.pi * values["wheel_diameter"] / float(ppr)
    for key in ("name", "encoder", "left_scale", "right_scale", "scrub"):
        if key in data:
            values[key] = data[key]
    if "calibration_covariance" in data:
        matrix = data["calibration_covariance"]
        if isinstance(matrix, list) and all(isinstance(r, list) for r in matrix):
            values["calibration_covariance"] = tuple(tuple(r) for r in matrix)
        else:
            values["calibration_covariance"] = matrix  # refused with its value below
    if not isinstance(values.get("name", ""), str):
        raise SpecError(f"{source}: name must be a string, got {values['name']!r}")
    try:
        return RobotSpec(**values, source=source)
    except SpecError as err:
        text = str(err)
        for key, attr in (*_LENGTH_KEYS.items(), ("speed", "wheel_speed")):
            if text.startswith(attr) and key != attr:
                text = f"{key} ({attr}){text[len(attr) :]}"
                break
        raise SpecError(f"{source}: {text}") from err


def load_robot(path: str | Path) -> RobotSpec:
    """Read a robot TOML file (see :func:`robot_from_toml`)."""
    from robosurvey.io.text import read_user_text

    text = read_user_text(path, what="robot file", error=SpecError)
    return robot_from_toml(text, source=str(path))


def resolve_robot(name_or_path: str) -> RobotSpec:
    """A preset by name (``"paper"``) or a TOML file by path."""
    if name_or_path in PRESETS:
        return PRESETS[name_or_path]
    if name_or_path.endswith(".toml") or Path(name_or_path).exists():
        return load_robot(name_or_path)
    raise SpecError(
        f"robot must be a preset ({', '.join(PRESETS)}) or a .toml file, got {name_or_path!r}"
    )


def robot_to_toml(spec: RobotSpec) -> str:
    """Write a spec as TOML that :func:`robot_from_toml` reads back to the same spec.

    >>> robot_from_toml(robot_to_toml(PAPER_ROBOT)) == PAPER_ROBOT
    True
    """
    values = asdict(spec)
    lines = [
        f"name = {_toml_string(spec.name)}",
        f'resolution = "{values["resolution"]!r}m"',
        f'width = "{values["wheel_separation"]!r}m"',
        f'wheel_diameter = "{values["wheel_diameter"]!r}m"',
        *([f'speed = "{values["wheel_speed"]!r}rad/s"'] if spec.wheel_speed is not None else []),
        *([f'interval = "{values["interval"]!r}s"'] if spec.interval is not None else []),
        f"encoder = {_toml_string(spec.encoder)}",
        f"left_scale = {values['left_scale']!r}",
        f"right_scale = {values['right_scale']!r}",
        f"scrub = {values['scrub']!r}",
        f'wheel_noise = "{values["wheel_noise"]!r}m"',
    ]
    if spec.max_wheel_speed is not None:
        lines.append(f'max_wheel_speed = "{values["max_wheel_speed"]!r}rad/s"')
    if spec.calibration_covariance is not None:
        rows = ", ".join(
            "[" + ", ".join(repr(v) for v in r) + "]" for r in spec.calibration_covariance
        )
        lines.append(f"calibration_covariance = [{rows}]")
    optional = (spec.wheel_speed, spec.interval, spec.max_wheel_speed, spec.calibration_covariance)
    assert len(lines) == len(fields(spec)) - 1 - sum(v is None for v in optional)  # not source
    return "\n".join(lines) + "\n"


def _toml_string(text: str) -> str:
    escaped = text.replace("\\", "\\\\").replace('"', '\\"')
    return f'"{escaped}"'
