"""Ground truth: a differential-drive robot driven by a motion program, with its encoders.

The program is a list of :class:`Segment` of constant wheel rotation rates, built from what
the robot *believes* about itself (its :class:`~robosurvey.robot.RobotSpec`, calibration
included): a straight leg of 1 m runs both wheels until the robot's own odometry would read
1 m, a 90-degree turn until it would read 90 degrees. Its controller is taken to run faster
than the odometry interval, so a movement ends at the commanded wheel rotation, not at the
next estimation instant.

The true robot differs from the belief by :class:`RobotErrors`: unequal wheel diameters
(Borenstein & Feng's E_d = D_R / D_L), a wheelbase error (E_b = b_actual / b_nominal), a
common diameter scale, per-interval random slip of each wheel and occasional bumps that kick
the heading. Its motion is integrated exactly, in closed form for every piece of constant
wheel speeds. The encoders count wheel rotation, carrying the fractional pulse from interval
to interval (a count is never rounded per interval), and are read every T.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any, Final, Literal, get_args

import numpy as np
from numpy.typing import NDArray

from robosurvey.budgets import check_simulation
from robosurvey.errors import InputError
from robosurvey.robot import RobotSpec

__all__ = [
    "EDGE",
    "Move",
    "MoveEnd",
    "RobotErrors",
    "Segment",
    "Simulation",
    "Stopping",
    "arc",
    "end_move",
    "odometry_driven_program",
    "pivot",
    "pulse_count",
    "pulses_per_radian",
    "simulate",
    "spin",
    "straight",
    "wait",
]


def pulse_count(phase: NDArray[np.float64]) -> NDArray[np.int64]:
    """Pulses counted when an encoder has turned through ``phase`` pulses since the start.

    The floor of the phase; 1e-9 of a pulse is added so that a phase meant to be a whole
    number of pulses is not counted one short by floating-point rounding.
    """
    return np.floor(np.asarray(phase) + 1e-9).astype(np.int64)


def pulses_per_radian(spec: RobotSpec) -> float:
    """Encoder pulses per radian of wheel rotation."""
    return spec.pulses_per_revolution / (2 * math.pi)


STOP, STRAIGHT, TURN, MIXED = 0, 1, 2, 3
"""Movement codes: the paper's movement 1 (straight), 2 (turn) and 3 (both in one interval)."""


@dataclass(frozen=True, slots=True, kw_only=True)
class Segment:
    """Constant wheel rotation rates for a while.

    Attributes
    ----------
    left, right
        Wheel angular rates [rad/s], positive rolling forward.
    duration
        [s], non-negative.
    movement
        :data:`STRAIGHT`, :data:`TURN` or :data:`STOP`, as the paper classifies movements.
    label
        What the segment is, for tables (``"straight 1 m"``, ``"pivot -90 deg"``).
    """

    left: float
    right: float
    duration: float
    movement: int
    label: str = ""

    def __post_init__(self) -> None:
        if not (math.isfinite(self.duration) and self.duration >= 0):
            raise InputError(f"segment duration must be non-negative, got {self.duration!r}")


def _belief(spec: RobotSpec) -> tuple[float, float, float]:
    """Believed wheel radii (left, right) [m] and wheelbase [m]."""
    dl, dr = spec.wheel_diameters
    return dl / 2, dr / 2, spec.wheel_separation


def straight(spec: RobotSpec, distance: float) -> Segment:
    """Drive ``distance`` [m] (negative: backwards) in a line, as the robot believes it.

    The wheel the robot believes smaller turns at the wheel speed, the other proportionally
    slower, so that its odometry sees no turn.
    """
    rl, rr, _ = _belief(spec)
    omega = spec.needed("speed", "simulating")
    left, right = (omega, omega * rl / rr) if rr > rl else (omega * rr / rl, omega)
    speed = left * rl  # believed ground speed of both wheels
    sign = 1.0 if distance >= 0 else -1.0
    return Segment(
        left=sign * left,
        right=sign * right,
        duration=abs(distance) / speed,
        movement=STRAIGHT,
        label=f"straight {distance:g} m",
    )


def pivot(spec: RobotSpec, angle: float) -> Segment:
    """Turn by ``angle`` [rad] on one wheel (the paper's movement 2): for a left
    (counter-clockwise, positive) turn the right wheel drives and the left is inhibited."""
    rl, rr, b = _belief(spec)
    omega = spec.needed("speed", "simulating")
    radius = rr if angle >= 0 else rl
    duration = abs(angle) * b / (omega * radius)
    left, right = (0.0, omega) if angle >= 0 else (omega, 0.0)
    return Segment(
        left=left,
        right=right,
        duration=duration,
        movement=TURN,
        label=f"pivot {math.degrees(angle):g} deg",
    )


def spin(spec: RobotSpec, angle: float) -> Segment:
    """Turn by ``angle`` [rad] on the spot, wheels at equal and opposite ground speeds."""
    rl, rr, b = _belief(spec)
    omega = spec.needed("speed", "simulating")
    left, right = (omega, omega * rl / rr) if rr > rl else (omega * rr / rl, omega)
    speed = left * rl
    sign = 1.0 if angle >= 0 else -1.0
    return Segment(
        left=-sign * left,
        right=sign * right,
        duration=abs(angle) * (b / 2) / speed,
        movement=TURN,
        label=f"spin {math.degrees(angle):g} deg",
    )


def arc(spec: RobotSpec, radius: float, angle: float) -> Segment:
    """Drive along an arc of ``radius`` [m] (of the axle centre) through ``angle`` [rad];
    positive angles turn left. The outer wheel turns at the wheel speed."""
    if not (math.isfinite(radius) and radius > 0):
        raise InputError(f"arc radius must be positive, got {radius!r}")
    rl, rr, b = _belief(spec)
    sign = 1.0 if angle >= 0 else -1.0
    inner_ground, outer_ground = radius - b / 2, radius + b / 2
    outer_rate = spec.needed("speed", "simulating")
    if sign > 0:  # right wheel outside
        right = outer_rate
        left = outer_rate * rr / outer_ground * inner_ground / rl
    else:
        left = outer_rate
        right = outer_rate * rl / outer_ground * inner_ground / rr
    outer_speed = outer_rate * (rr if sign > 0 else rl)
    duration = abs(angle) * outer_ground / outer_speed
    return Segment(
        left=left,
        right=right,
        duration=duration,
        movement=TURN,
        label=f"arc r={radius:g} m {math.degrees(angle):g} deg",
    )


def wait(duration: float) -> Segment:
    """Stand still for ``duration`` [s]."""
    return Segment(
        left=0.0, right=0.0, duration=duration, movement=STOP, label=f"wait {duration:g} s"
    )


ERROR_RATIO_RANGE: Final = (0.5, 2.0)
"""Allowed E_d, E_b and scale: a true wheel or wheelbase within a factor 2 of nominal (real
robots are within a few per cent; anything outside is a typing error)."""


@dataclass(frozen=True, slots=True, kw_only=True)
class RobotErrors:
    """How the true robot differs from its specification.

    Parameters
    ----------
    ed
        E_d = D_R / D_L of the true wheels (the mean diameter is kept).
    eb
        E_b = true wheelbase / nominal wheelbase.
    scale
        True mean wheel diameter / nominal diameter.
    slip
        Standard deviation of each wheel's relative slip, drawn afresh every interval: the
        ground travel is the rolled travel times (1 + slip * N(0, 1)); encoders count the roll.
    bump_rate
        Probability per interval of a bump.
    bump_heading
        Standard deviation of a bump's heading kick [rad].
    wheel_noise
        Chong and Kleeman's (1997) wheel error: each wheel's ground travel is off by a
        zero-mean Gaussian error of variance ``wheel_noise |d|`` [m] (d the rolled travel),
        independently piece by piece, so over an interval the variance is ``wheel_noise`` times
        the interval's travel; encoders count the roll.
    """

    ed: float = 1.0
    eb: float = 1.0
    scale: float = 1.0
    slip: float = 0.0
    bump_rate: float = 0.0
    bump_heading: float = 0.0
    wheel_noise: float = 0.0

    def __post_init__(self) -> None:
        for name in ("ed", "eb", "scale"):
            value = getattr(self, name)
            if not (
                math.isfinite(value) and ERROR_RATIO_RANGE[0] <= value <= ERROR_RATIO_RANGE[1]
            ):
                raise InputError(
                    f"{name} must be between {ERROR_RATIO_RANGE[0]:g} and "
                    f"{ERROR_RATIO_RANGE[1]:g} (a wheel or wheelbase within a factor 2 of "
                    f"nominal), got {value!r}"
                )
        for name in ("slip", "bump_heading", "wheel_noise"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise InputError(f"{name} must be non-negative, got {value!r}")
        if self.bump_heading > math.pi:
            raise InputError(f"bump_heading must be at most pi rad, got {self.bump_heading!r}")
        if not 0 <= self.bump_rate <= 1:
            raise InputError(f"bump_rate must be a probability in [0, 1], got {self.bump_rate!r}")

    def true_geometry(self, spec: RobotSpec) -> tuple[float, float, float]:
        """True wheel radii (left, right) [m] and wheelbase [m] of a robot built to ``spec``.

        The nominal geometry (no calibration factors: those are beliefs, not hardware).
        """
        mean = spec.wheel_diameter * self.scale
        d_left = 2 * mean / (self.ed + 1)
        return d_left / 2, d_left * self.ed / 2, spec.wheel_separation * self.eb


NO_ERRORS: Final = RobotErrors()
"""A true robot exactly as specified."""


@dataclass(frozen=True, slots=True, kw_only=True)
class Simulation:
    """What the simulator saw, sampled every estimation interval T.

    Attributes
    ----------
    times
        ``(N + 1,)`` sample times [s], ``k T``.
    poses
        ``(N + 1, 3)`` true poses (x [m], y [m], theta [rad], unwrapped) at those times.
    counts
        ``(N, 2)`` encoder pulses (left, right) per interval: signed for quadrature encoders,
        unsigned for single-channel ones.
    rotation
        ``(N, 2)`` signed wheel rotation per interval [rad], what an encoder of infinite
        resolution would report (times the believed radius: unquantized wheel travel).
    directions
        ``(N, 2)`` commanded direction (+1/-1) of each wheel per interval, for single-channel
        odometry (the sign of the wheel's net rotation in the interval; 1 when it stood still).
    movements
        ``(N,)`` the commanded movement of each interval: 1 straight, 2 turn, 3 both, 0 stop.
    segment_ends
        ``(S,)`` index of the first sample at or after the end of each program segment.
    end_pose
        True pose when the program ends [m, m, rad].
    """

    times: NDArray[np.float64]
    poses: NDArray[np.float64]
    counts: NDArray[np.int64]
    rotation: NDArray[np.float64]
    directions: NDArray[np.int64]
    movements: NDArray[np.int64]
    segment_ends: NDArray[np.int64]
    end_pose: NDArray[np.float64]


def simulate(
    program: Sequence[Segment],
    spec: RobotSpec,
    *,
    errors: RobotErrors = NO_ERRORS,
    pose: tuple[float, float, float] = (0.0, 0.0, 0.0),
    rng: np.random.Generator | int | None = None,
) -> Simulation:
    """Drive the true robot through ``program`` and read its encoders every ``spec.interval``.

    Parameters
    ----------
    program
        Segments run one after the other.
    spec
        The robot as built (nominal geometry, encoder resolution and kind, interval T).
    errors
        How the true robot differs from ``spec``.
    pose
        True start pose.
    rng
        Generator or seed for slip and bumps.

    Returns
    -------
    Simulation
        ``N = ceil(total duration / T)`` intervals; the last one ends after the program, with
        the robot standing still.

    Raises
    ------
    ResourceError
        The drive's intervals would not fit in the memory available or take longer than the
        time limit (:func:`~robosurvey.budgets.check_simulation`); raised before any is
        simulated.
    """
    if not program:
        raise InputError("a motion program needs at least one segment")
    generator = np.random.default_rng(rng)
    t_interval = spec.needed("interval", "simulating")
    durations = np.array([s.duration for s in program])
    seg_end = np.cumsum(durations)
    total = float(seg_end[-1])
    n = max(1, math.ceil(total / t_interval - 1e-12))
    check_simulation(n, total)
    sample_times = np.arange(n + 1, dtype=np.float64) * t_interval
    # pieces: between consecutive breakpoints of the program and the sampling
    breaks = np.union1d(np.concatenate([[0.0], seg_end]), sample_times)
    start, stop = breaks[:-1], breaks[1:]
    tau = stop - start
    keep = tau > 1e-15
    start, stop, tau = start[keep], stop[keep], tau[keep]
    mid = 0.5 * (start + stop)
    seg = np.minimum(np.searchsorted(seg_end, mid), len(program) - 1)
    running = mid < total
    interval = np.minimum((mid / t_interval).astype(np.int64), n - 1)
    rates = np.array([(s.left, s.right) for s in program])
    omega = np.where(running[:, None], rates[seg], 0.0)  # (P, 2) wheel rates [rad/s]
    rolled = omega * tau[:, None]  # (P, 2) wheel rotation [rad]

    r_left, r_right, b_true = errors.true_geometry(spec)
    slip = np.ones((n, 2))
    if errors.slip > 0:
        slip += errors.slip * generator.standard_normal((n, 2))
    ground = rolled * np.array([r_left, r_right]) * slip[interval]  # (P, 2) ground travel [m]
    if errors.wheel_noise > 0:
        ground = ground + np.sqrt(errors.wheel_noise * np.abs(ground)) * generator.standard_normal(
            ground.shape
        )
    d = 0.5 * (ground[:, 0] + ground[:, 1])
    dtheta = (ground[:, 1] - ground[:, 0]) / b_true
    kick = np.zeros(len(tau))
    if errors.bump_rate > 0 and errors.bump_heading > 0:
        bumps = generator.random(n) < errors.bump_rate
        kicks = np.where(bumps, errors.bump_heading * generator.standard_normal(n), 0.0)
        first_piece = np.searchsorted(interval, np.arange(n))  # a bump at each interval start
        np.add.at(kick, first_piece, kicks)
    # exact integration of each constant-speed piece: chord along the mid heading
    heading_start = pose[2] + np.concatenate([[0.0], np.cumsum(dtheta + kick)[:-1]]) + kick
    half = 0.5 * dtheta
    ratio = np.ones_like(half)
    np.divide(np.sin(half), half, out=ratio, where=half != 0)
    q = heading_start + half
    xy = np.cumsum(d * ratio * np.exp(1j * q)) + complex(pose[0], pose[1])
    heading_end = heading_start + dtheta
    # sample at every interval end: the last piece of each interval
    last_piece = np.searchsorted(interval, np.arange(n), side="right") - 1
    poses = np.empty((n + 1, 3))
    poses[0] = pose
    poses[1:, 0] = xy.real[last_piece]
    poses[1:, 1] = xy.imag[last_piece]
    poses[1:, 2] = heading_end[last_piece]
    # encoders: pulses from cumulative rotation, the fraction carried
    per_radian = pulses_per_radian(spec)
    if spec.encoder == "quadrature":
        turned = np.cumsum(rolled, axis=0)[last_piece] * per_radian
    else:
        turned = np.cumsum(np.abs(rolled), axis=0)[last_piece] * per_radian
    totals = pulse_count(turned)
    counts = np.diff(np.vstack([np.zeros((1, 2), dtype=np.int64), totals]), axis=0)
    net = np.zeros((n, 2))
    np.add.at(net, interval, rolled)
    directions = np.where(net < 0, -1, 1).astype(np.int64)
    kinds = np.array([s.movement for s in program])[seg]
    kinds = np.where(running, kinds, STOP)
    movements = _movements(kinds, interval, n)
    segment_ends = np.minimum(np.ceil(seg_end / t_interval - 1e-9).astype(np.int64), n)
    end_piece = np.searchsorted(stop, total - 1e-12)
    end_pose = np.array([xy.real[end_piece], xy.imag[end_piece], heading_end[end_piece]])
    return Simulation(
        times=sample_times,
        poses=poses,
        counts=counts,
        rotation=net,
        directions=directions,
        movements=movements,
        segment_ends=segment_ends,
        end_pose=end_pose,
    )


def _movements(kinds: NDArray[np.int64], interval: NDArray[np.int64], n: int) -> NDArray[np.int64]:
    """Per interval: 1 or 2 when all its moving pieces are of that kind, 3 when both, else 0."""
    has_straight = np.zeros(n, dtype=bool)
    has_turn = np.zeros(n, dtype=bool)
    np.logical_or.at(has_straight, interval, kinds == STRAIGHT)
    np.logical_or.at(has_turn, interval, kinds == TURN)
    return np.where(
        has_straight & has_turn,
        MIXED,
        np.where(has_turn, TURN, np.where(has_straight, STRAIGHT, STOP)),
    ).astype(np.int64)


Move = tuple[str, float]  # ("straight", m), ("spin" | "pivot", rad) or ("wait", intervals)


# --- the robot drives by its own odometry ----------------------------------------------------

EDGE: Final = 1e-6
"""How far past an encoder edge [pulses] a wheel stops when the controller ends a move at a
pulse: the pulse is seen, then the wheel stops, so its count is that pulse's whatever the
floating-point rounding of the simulator's summed rotation (about 1e-12 pulses)."""


def _pulse_times(rate: float, phase: float, per_radian: float, signed: bool, count: int) -> Any:
    """Times [s] at which a wheel turning at ``rate`` [rad/s] from encoder ``phase`` [pulses]
    is :data:`EDGE` past each of its next ``count`` encoder edges (none when it stands)."""
    if rate == 0:
        return np.empty(0)
    speed = abs(rate) * per_radian  # pulses per second
    now = int(pulse_count(np.array(phase)))
    k = np.arange(1, count + 1)
    if rate > 0 or not signed:
        times = (now + k + EDGE - phase) / speed
    else:  # a quadrature count falls as the phase goes below each whole number
        times = (phase + EDGE - (now - k + 1)) / speed
    return np.maximum(times, 0.0)


Stopping = Literal["interpolated", "pulse"]
STOPPINGS: Final[tuple[str, ...]] = get_args(Stopping)


def check_stopping(stopping: str) -> None:
    """Refuse a ``stopping`` rule other than those of :data:`STOPPINGS`."""
    if stopping not in STOPPINGS:
        raise InputError(f"stopping must be 'interpolated' or 'pulse', got {stopping!r}")


@dataclass(frozen=True, slots=True, kw_only=True)
class MoveEnd:
    """One move driven until the robot's odometry says it is done.

    Attributes
    ----------
    segment
        The move's wheel rates for as long as it lasts; None when the move is nearer done
        without a single pulse than with one (a heading correction smaller than half a pulse).
    phase
        ``(2,)`` encoder phase of each wheel afterwards [pulses]: the cumulative rotation,
        signed for quadrature encoders, of its absolute value for single-channel ones.
    travel
        ``(left, right)`` wheel travel the robot's odometry reads for the move [m], signed:
        the pulses counted times the believed travel per pulse (``"pulse"``), or the believed
        travel of the commanded rotation (``"interpolated"``).
    """

    segment: Segment | None
    phase: NDArray[np.float64]
    travel: tuple[float, float]


_BUILDERS: Final = {"straight": straight, "spin": spin, "pivot": pivot}


def end_move(
    kind: str,
    goal: float,
    belief: RobotSpec,
    phase: NDArray[np.float64],
    *,
    stopping: Stopping = "pulse",
) -> MoveEnd:
    """Drive one move (``straight`` [m], ``spin`` or ``pivot`` [rad]) until the odometry of
    ``belief`` reads ``goal``, from encoder ``phase`` [pulses].

    With ``stopping="interpolated"`` the wheels stop at the rotation the odometry model says
    completes the move, as a motor controller that integrates wheel speed does. With
    ``"pulse"`` they stop just past the encoder pulse whose odometry reading is nearest the goal
    (no pulse at all when that is nearer), so the reading is a whole number of pulses.
    """
    if kind not in _BUILDERS:
        raise InputError(f"unknown move {kind!r}; use straight, spin, pivot or wait")
    check_stopping(stopping)
    per_radian = pulses_per_radian(belief)
    signed = belief.encoder == "quadrature"
    if goal == 0:
        return MoveEnd(segment=None, phase=phase, travel=(0.0, 0.0))
    nominal = _BUILDERS[kind](belief, goal)
    rates = np.array([nominal.left, nominal.right])
    if stopping == "interpolated":
        rl, rr, _ = _belief(belief)
        turned = rates * nominal.duration
        return MoveEnd(
            segment=nominal,
            phase=phase + (turned if signed else np.abs(turned)) * per_radian,
            travel=(float(turned[0] * rl), float(turned[1] * rr)),
        )
    per_wheel = np.array(belief.meters_per_pulse)
    need = (
        int(
            abs(goal)
            / per_wheel.min()
            * (1 if kind == "straight" else belief.wheel_separation)
            * 1.5
        )
        + 8
    )
    times = np.sort(
        np.concatenate(
            [
                _pulse_times(r, p, per_radian, signed, need)
                for r, p in zip(rates.tolist(), phase.tolist(), strict=True)
            ]
        )
    )
    # pulses of the two wheels a few hairs apart (both wheels at one rate, in phase; a
    # quadrature count falls a hair after a wheel stopped past an edge turns back) are one
    # stop: the robot cannot stop between them
    hair = 4 * EDGE / (np.abs(rates[rates != 0]).min() * per_radian)
    stops = times[np.diff(times, append=np.inf) > hair]
    turned = rates * stops[:, None] * per_radian  # (C, 2) rotation [pulses]
    after = phase + (turned if signed else np.abs(turned))
    counted = pulse_count(after) - pulse_count(phase)
    travel = counted * per_wheel * (1 if signed else np.where(rates < 0, -1, 1))
    if kind == "straight":
        progress = np.sign(goal) * 0.5 * (travel[:, 0] + travel[:, 1])
    else:
        progress = np.sign(goal) * (travel[:, 1] - travel[:, 0]) / belief.wheel_separation
    # stop at the pulse whose reading is nearest the goal (the robot brakes in time)
    past = np.flatnonzero(progress >= abs(goal) - 1e-12)
    if past.size == 0:  # pragma: no cover - the event budget always suffices
        raise RuntimeError("odometry never reached the goal")
    stop = int(past[0])
    before = progress[stop - 1] if stop > 0 else 0.0
    if abs(goal) - before < progress[stop] - abs(goal):
        stop -= 1
    if stop < 0:
        return MoveEnd(segment=None, phase=phase, travel=(0.0, 0.0))
    return MoveEnd(
        segment=replace(nominal, duration=float(stops[stop])),
        phase=after[stop],
        travel=(float(travel[stop, 0]), float(travel[stop, 1])),
    )


def odometry_driven_program(
    moves: Sequence[Move], belief: RobotSpec, *, stopping: Stopping = "pulse"
) -> list[Segment]:
    """Motion segments that end when the robot's own odometry says each move is done.

    Each move is relative (a straight of so many metres, a turn of so many radians) and ends
    as :func:`end_move` says: with ``stopping="interpolated"`` at the rotation the odometry
    model (``belief``, calibration included) says completes it; with ``"pulse"`` at the
    encoder pulse whose odometry reading is nearest the goal, the encoders' fractional phase
    carried from move to move: on a coarse encoder (the paper's robot turns 2.1 degrees per
    pulse on the spot) this adds a turn error of up to half a pulse that changes with the
    phase, as large as the systematic errors UMBmark measures. Nothing closes the loop: the
    errors of successive moves add up (:mod:`robosurvey.odometry.waypoints` drives to
    absolute waypoints instead).

    Parameters
    ----------
    moves
        ``("straight", metres)``, ``("spin", radians)``, ``("pivot", radians)`` or
        ``("wait", intervals)``: a stop of that many estimation intervals.
    belief
        What the robot believes about itself (calibration included).
    """
    check_stopping(stopping)
    phase = np.zeros(2)  # encoder phase of each wheel [pulses]
    program: list[Segment] = []
    for kind, goal in moves:
        if kind == "wait":
            program.append(wait(goal * belief.needed("interval", "a wait of intervals")))
            continue
        end = end_move(kind, goal, belief, phase, stopping=stopping)
        if end.segment is not None:
            program.append(end.segment)
        phase = end.phase
    return program
