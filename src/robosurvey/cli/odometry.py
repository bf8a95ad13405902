"""``robosurvey odometry``: the square path, the interval error bound, logs to trajectories."""

from __future__ import annotations

import argparse
import sys
from collections import deque
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, BinaryIO, Final

from robosurvey.choices import COUNTERS, METHOD_NAMES, TIME_UNITS, TURN_KINDS
from robosurvey.cli.common import OneLineParser, duration, emit, length, positive_int
from robosurvey.cli.outputs import (
    BAG,
    FIGURE,
    JSON,
    RECORDING,
    TRAJECTORY,
    add_input,
    add_output,
)
from robosurvey.errors import InputError, LogFormatError, UnknownNameError

if TYPE_CHECKING:
    from robosurvey.robot import RobotSpec

__all__ = ["add_parsers"]


def add_parsers(subparsers: argparse._SubParsersAction[OneLineParser]) -> None:
    """Register ``odometry`` and its subcommands."""
    odometry = subparsers.add_parser(
        "odometry",
        help="wheel-encoder odometry",
        description="Pulse counts to poses, the paper's square path and its error bound.",
    )
    sub = odometry.add_subparsers(
        title="commands", metavar="COMMAND", required=True, parser_class=OneLineParser
    )

    square = sub.add_parser(
        "square",
        help="the unidirectional square path (Tables 1 and 2)",
        description="Simulate the paper's square path and integrate its "
        "pulses with each method, beside the true poses.",
    )
    add_input(square, "--robot", default="paper", help="paper or FILE.toml (default paper)")
    square.add_argument(
        "--side", type=length, default=1.0, help="side length, e.g. 1m (metres; default 1m)"
    )
    square.add_argument(
        "--direction",
        choices=("cw", "ccw"),
        default="cw",
        help="clockwise or counter-clockwise (default cw)",
    )
    square.add_argument(
        "--turns",
        choices=TURN_KINDS,
        default="pivot",
        help="pivot on one wheel (the paper) or spin on the spot (default pivot)",
    )
    square.add_argument(
        "--methods",
        default=",".join(METHOD_NAMES),
        help=f"comma-separated (default {','.join(METHOD_NAMES)})",
    )
    add_output(square, "--json", kind=JSON, metavar="FILE|-", help="write the results as JSON")
    add_output(
        square, "--plot", kind=FIGURE, metavar="FILE.png", help="the square's tracks, per method"
    )
    square.set_defaults(handler=run_square_cmd)

    bound = sub.add_parser(
        "bound",
        help="the worst-case error inside one interval (eq. 12-17)",
        description="The largest position error the odometry can make inside one estimation "
        "interval (the paper's eq. 12-17), with the paper's constants and with the correct "
        "kinematics, and a table over wheel speeds and intervals.",
    )
    add_input(bound, "--robot", default="paper", help="paper or FILE.toml (default paper)")
    add_output(bound, "--json", kind=JSON, metavar="FILE|-", help="write the results as JSON")
    bound.set_defaults(handler=run_bound)

    run = sub.add_parser(
        "run",
        help="integrate an encoder log",
        description="Read an encoder log (CSV or whitespace text with a header: "
        "t or stamp_ns, and left,right per interval or left_total,right_total "
        "counters) and write the poses, the start pose first, as TUM (.tum) or "
        "CSV (t,x,y,theta,method). Malformed lines are reported with their line "
        "numbers and skipped.",
    )
    add_input(run, "log", type=Path, metavar="LOG", help="the encoder log")
    add_input(run, "--robot", required=True, help="paper or FILE.toml")
    run.add_argument(
        "--method", default="paper", help=f"one of {', '.join(METHOD_NAMES)} (default paper)"
    )
    add_output(
        run,
        "--out",
        kind=TRAJECTORY,
        required=True,
        metavar="TRAJ.tum|TRAJ.csv",
        help="the trajectory, as TUM when on standard output",
    )
    _log_arguments(run)
    run.add_argument("--strict", action="store_true", help="the first malformed line is an error")
    run.add_argument(
        "--max-gap",
        type=duration,
        default=None,
        metavar="S",
        help="report pauses longer than this, e.g. 2s or 500ms (seconds; default: five median "
        "intervals)",
    )
    _covariance_arguments(run)
    add_output(
        run,
        "--plot",
        kind=FIGURE,
        metavar="FILE.png",
        help="the trajectory, with 95 %% position ellipses when --covariance is given",
    )
    run.set_defaults(handler=run_log)

    live = sub.add_parser(
        "live",
        help="odometry of a robot on a serial port, as it drives",
        description="Read counter lines (left_total,right_total by default) "
        "from a microcontroller on a serial port, print each pose and append "
        "it to a TUM file. Needs pyserial (pip install 'robosurvey[serial]').",
    )
    live.add_argument("--port", required=True, help="e.g. /dev/ttyUSB0")
    live.add_argument(
        "--baud", type=positive_int, default=115200, help="bits per second (default 115200)"
    )
    add_input(live, "--robot", required=True, help="paper or FILE.toml")
    live.add_argument(
        "--method", default="paper", help=f"one of {', '.join(METHOD_NAMES)} (default paper)"
    )
    add_output(
        live,
        "--out",
        kind=RECORDING,
        metavar="TRAJ.tum",
        help="append each pose to this TUM file as it arrives; an existing recording is "
        "appended to, never truncated (the header is written only into a new or empty file)",
    )
    live.add_argument(
        "--fields",
        default="left_total,right_total",
        help="roles of each line's fields in order (t, stamp_ns, left_total, "
        "right_total); default left_total,right_total with the host's clock",
    )
    live.add_argument(
        "--counter",
        choices=tuple(COUNTERS),
        default=None,
        help="counter width, for counters that wrap",
    )
    _time_unit_argument(live)
    live.add_argument(
        "--readings",
        type=positive_int,
        default=None,
        help="stop after this many readings (default: until Ctrl-C)",
    )
    live.add_argument(
        "--idle",
        type=duration,
        default=None,
        metavar="S",
        help="stop after this long without a line, e.g. 10s (seconds; default: never)",
    )
    live.add_argument(
        "--retries",
        type=positive_int,
        default=10,
        help="reconnection attempts after a lost connection (default 10)",
    )
    live.set_defaults(handler=run_live)

    bag = sub.add_parser(
        "bag",
        help="odometry from wheel joint states in a ROS bag",
        description="Read sensor_msgs/msg/JointState wheel positions from a "
        "rosbag2 (or ROS 1 bag), compute odometry, write TUM and optionally a "
        "new bag of nav_msgs/msg/Odometry. Needs rosbags (pip install "
        "'robosurvey[ros]').",
    )
    add_input(bag, "bag", type=Path, metavar="BAG", help="a rosbag2 folder or a ROS 1 .bag")
    bag.add_argument(
        "--joint-states",
        default="/joint_states",
        metavar="TOPIC",
        help="the JointState topic (default /joint_states)",
    )
    bag.add_argument("--left-joint", required=True, metavar="NAME", help="left wheel joint")
    bag.add_argument("--right-joint", required=True, metavar="NAME", help="right wheel joint")
    add_input(bag, "--robot", required=True, help="paper or FILE.toml (wheel radii, width)")
    bag.add_argument(
        "--method", default="exact", help=f"one of {', '.join(METHOD_NAMES)} (default exact)"
    )
    add_output(
        bag,
        "--out",
        kind=TRAJECTORY,
        metavar="TRAJ.tum|TRAJ.csv",
        help="write the trajectory (default: none)",
    )
    bag.add_argument(
        "--write-odometry",
        default=None,
        metavar="TOPIC",
        help="also write nav_msgs/msg/Odometry on this topic into a new bag",
    )
    _covariance_arguments(bag, bag=True)
    add_output(
        bag,
        "--bag-out",
        kind=BAG,
        metavar="DIR",
        default_from=_default_bag_out,
        help="the new bag, a folder that must not exist (default, when --write-odometry is "
        "given: beside BAG, its name with _odometry: run/ or run/run.mcap -> run_odometry/, "
        "run.bag -> run_odometry/)",
    )
    bag.set_defaults(handler=run_bag)


def _default_bag_out(args: argparse.Namespace) -> str | None:
    if args.write_odometry is None:
        return None
    bag = args.bag
    if bag.suffix in (".db3", ".mcap") and (bag.parent / "metadata.yaml").is_file():
        bag = bag.parent if bag.parent.name else bag.absolute().parent  # the rosbag2 folder
    elif bag.suffix == ".bag" and bag.is_file():  # a ROS 1 bag: its stem, not run.bag_odometry
        bag = bag.with_suffix("")
    return str(bag.with_name(bag.name + "_odometry"))


def _covariance_arguments(parser: argparse.ArgumentParser, *, bag: bool = False) -> None:
    where = "the CSV trajectory's cov_* columns" + (" and the Odometry messages" if bag else "")
    parser.add_argument(
        "--covariance",
        action="store_true",
        help=f"propagate each pose's covariance from the wheel noise into {where} "
        "(Chong-Kleeman: each wheel's travel variance is wheel_noise times its travel), plus "
        "the calibration's own error when the robot spec states calibration_covariance",
    )
    parser.add_argument(
        "--wheel-noise",
        type=length,
        default=None,
        metavar="K",
        help="the wheel noise k, a length such as 2e-5m (metres; default: wheel_noise of the "
        "robot spec); implies --covariance",
    )


def _wheel_noise(args: argparse.Namespace, spec: RobotSpec) -> float | None:
    """The wheel noise the covariance uses, None when no covariance is asked for."""
    if not (args.covariance or args.wheel_noise is not None):
        return None
    k = spec.wheel_noise if args.wheel_noise is None else float(args.wheel_noise)
    if k <= 0:
        raise InputError(
            f"--covariance needs a wheel noise: give --wheel-noise or set wheel_noise in "
            f"the robot spec ({spec.name} has none)"
        )
    return k


def _check_covariance_output(args: argparse.Namespace, dest: str) -> None:
    outputs = args.outputs
    if outputs.wanted(dest) and outputs.format(dest) != "csv":
        raise InputError(
            "--covariance writes covariance columns, which only a CSV trajectory has: "
            "give --out TRAJ.csv"
        )


def _time_unit_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--time-unit",
        choices=tuple(TIME_UNITS),
        default="s",
        help="unit of the t column: s, or ms and us for a microcontroller's millis() and "
        "micros() (default s; stamp_ns is always nanoseconds)",
    )
    parser.add_argument(
        "--time-wraps",
        action="store_true",
        help="the t column is a 32-bit unsigned clock that wraps, as millis() and micros() "
        "do: each step is taken the shortest way round 2^32",
    )


def _clock_options(args: argparse.Namespace) -> list[str]:
    """The options of :func:`_time_unit_argument` given, as the user wrote them: they are
    about a ``t`` column, and refused for a log or stream without one."""
    given = (
        (args.time_unit != "s", f"--time-unit {args.time_unit}"),
        (args.time_wraps, "--time-wraps"),
    )
    return [option for wanted, option in given if wanted]


def _log_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--columns",
        default=None,
        metavar="ROLE=NAME,...",
        help="column names for the roles t, stamp_ns, left, right, left_total, "
        "right_total, e.g. t=time,left=enc_l,right=enc_r",
    )
    parser.add_argument(
        "--counter",
        choices=tuple(COUNTERS),
        default=None,
        help="width of cumulative counters that wrap (u16, i16, u32, i32)",
    )
    _time_unit_argument(parser)


def _methods(text: str) -> list[str]:
    names = [n.strip() for n in text.split(",") if n.strip()]
    for name in names:
        if name not in METHOD_NAMES:
            raise UnknownNameError(
                f"unknown odometry method {name!r}; choose from {', '.join(METHOD_NAMES)}"
            )
    if not names:
        raise UnknownNameError(f"--methods is empty; choose from {', '.join(METHOD_NAMES)}")
    return names


def run_square_cmd(args: argparse.Namespace) -> int:
    """Handler of ``robosurvey odometry square``."""
    from robosurvey.budgets import check_square
    from robosurvey.odometry.square import run_square
    from robosurvey.robot import resolve_robot

    spec = resolve_robot(args.robot)
    methods = _methods(args.methods)
    check_square(spec, side=args.side, methods=len(methods))
    result = run_square(
        spec,
        side=args.side,
        direction=args.direction,
        turns=args.turns,
        methods=methods,
    )
    lines = [
        f"square of {args.side:g} m, {args.direction}, {args.turns} turns, robot {spec.name}",
        f"{'method':<16}{'final error [m]':>16}",
    ]
    lines += [f"{name:<16}{err:>16.4f}" for name, err in result.final_errors.items()]

    def figure() -> Any:
        from robosurvey.plot.odometry import square_figure

        return square_figure(result)

    return emit(args, result.to_dict(), "\n".join(lines), figure)


def run_bound(args: argparse.Namespace) -> int:
    """Handler of ``robosurvey odometry bound``."""
    from robosurvey.odometry.bounds import bound_table, interval_error_bound
    from robosurvey.robot import resolve_robot

    spec = resolve_robot(args.robot)
    paper = interval_error_bound(spec, kinematics="paper")
    correct = interval_error_bound(spec, kinematics="correct")
    table = bound_table(spec)
    doc = {
        "robot": spec.name,
        "paper_constants": {
            "emax_m": paper.emax,
            "emax_mid_m": paper.emax_mid,
            "turn_time_s": paper.turn_time,
        },
        "corrected": {
            "emax_m": correct.emax,
            "emax_mid_m": correct.emax_mid,
            "turn_time_s": correct.turn_time,
        },
        "table": [
            {
                "rpm": row.rpm,
                "T": row.interval,
                "emax_m": row.correct.emax,
                "emax_mid_m": row.correct.emax_mid,
                "emax_paper_m": row.paper.emax,
                "emax_mid_paper_m": row.paper.emax_mid,
            }
            for row in table
        ],
    }
    summary = "\n".join(
        [
            f"robot {spec.name}: error inside one interval of {spec.interval:g} s",
            f"  paper's constants (eq. 4): E_max {paper.emax * 100:.3f} cm, "
            f"midpoint (eq. 17) {paper.emax_mid * 100:.3f} cm",
            f"  correct kinematics:        E_max {correct.emax * 100:.3f} cm, "
            f"midpoint (eq. 17) {correct.emax_mid * 100:.3f} cm",
        ]
    )
    return emit(args, doc, summary)


def _check_method(name: str) -> None:
    if name not in METHOD_NAMES:
        raise UnknownNameError(
            f"unknown odometry method {name!r}; choose from {', '.join(METHOD_NAMES)}"
        )


def run_log(args: argparse.Namespace) -> int:
    """Handler of ``robosurvey odometry run``.

    Without ``--covariance`` and ``--plot`` the log is read, integrated and written chunk by
    chunk (bounded memory, whatever its size) into the staged output, which replaces the
    destination only when all of it succeeded. A figure or covariances need the whole
    trajectory: then it is computed in memory first.
    """
    from robosurvey.io.logs import iter_encoder_log, parse_columns
    from robosurvey.robot import resolve_robot

    spec = resolve_robot(args.robot)
    _check_method(args.method)
    noise = _wheel_noise(args, spec)
    if noise is not None:
        _check_covariance_output(args, "out")
    reader = iter_encoder_log(
        args.log,
        columns=parse_columns(args.columns) if args.columns else None,
        counter=args.counter,
        spec=spec,
        strict=args.strict,
        max_gap=args.max_gap,
        time_unit=args.time_unit,
        time_wraps=args.time_wraps,
    )
    for option in _clock_options(args):
        if reader.layout.time_role != "t":
            raise InputError(
                f"{option}: {args.log} has no t column"
                + (" (stamp_ns is always nanoseconds)" if reader.layout.time_role else "")
                + f"; leave {option.split()[0]} out"
            )
    if args.max_gap is not None and reader.layout.time_role is None:  # it was ignored
        raise InputError(
            f"--max-gap: {args.log} has no time column (t or stamp_ns), so no gap to report; "
            "leave --max-gap out"
        )
    outputs = args.outputs
    if noise is not None or outputs.wanted("plot"):  # the whole log, read and integrated
        from robosurvey.budgets import check_log

        check_log(reader.size, f"the log {str(args.log)!r} whole", integrated=True)
    report = _IssueReport(args.log)
    if noise is None and not outputs.wanted("plot"):
        outputs.put("out", lambda handle: _stream_log(args, spec, reader, report, handle))
        return 0
    import numpy as np

    from robosurvey.io.logs import EncoderLog
    from robosurvey.io.trajectories import trajectory_writer
    from robosurvey.odometry.methods import integrate
    from robosurvey.odometry.uncertainty import integrate_with_covariance

    log = EncoderLog.gather(reader)
    report.add(log.issues)
    report.check_steps(log.times, spec.interval)
    directions = None
    left, right = log.left, log.right
    if spec.encoder == "single" and log.cumulative:
        directions = np.column_stack([np.where(left < 0, -1, 1), np.where(right < 0, -1, 1)])
        left, right = np.abs(left), np.abs(right)
    covariances = None
    if noise is None:
        poses = integrate(left, right, spec, method=args.method, directions=directions)
    else:
        poses, covariances = integrate_with_covariance(
            left, right, spec, method=args.method, directions=directions, wheel_noise=noise
        )
    times = (
        log.times
        if log.times is not None
        else np.arange(len(poses), dtype=np.float64) * spec.needed("interval", UNTIMED)
    )
    fmt = outputs.format("out")
    outputs.put(
        "out",
        trajectory_writer(fmt, times, poses, method=args.method, covariances=covariances),
    )
    outputs.put_figure(
        "plot", lambda: _trajectory_figure(poses, covariances, f"{args.log} ({args.method})")
    )
    for line in report.lines():
        outputs.say(line, to_stderr=True)
    outputs.say(
        f"{args.log}: {log.summary()}; {len(poses)} poses written to {args.out}", to_stderr=True
    )
    return 0


def _stream_log(
    args: argparse.Namespace, spec: RobotSpec, reader: Any, report: _IssueReport, handle: BinaryIO
) -> None:
    """Read, integrate and write the log chunk by chunk into ``handle``.

    The writing (polars' CSV writer, which runs outside the GIL) goes to one background
    thread, so that formatting a chunk overlaps reading and integrating the next; at most two
    chunks wait, in order, so memory stays bounded."""
    from concurrent.futures import Future, ThreadPoolExecutor

    import numpy as np

    from robosurvey.io.trajectories import TrajectoryStream
    from robosurvey.odometry.streaming import Odometry

    outputs = args.outputs
    stream = TrajectoryStream(handle, outputs.format("out"), method=args.method)
    odometry = Odometry(spec, method=args.method)
    lines = 0  # poses handed to the writer
    pending: deque[Future[None]] = deque()
    with ThreadPoolExecutor(max_workers=1) as writer:

        def write(times: Any, poses: Any) -> None:
            while len(pending) >= 2:
                pending.popleft().result()  # in order; raises the writer's error here
            pending.append(writer.submit(stream.write, times, poses))

        for chunk in reader:
            report.add(chunk.issues)
            if not len(chunk):
                continue
            report.check_steps(chunk.times, spec.interval)
            if lines == 0:
                start = chunk.start if chunk.start is not None else 0.0
                write(np.array([start]), np.array([odometry.pose]))
                lines = 1
            if reader.cumulative:  # counter differences: signed, whatever the encoder
                poses = odometry.update_signed_many(chunk.left, chunk.right)
            else:  # never negative from a single-channel encoder (the log's rule 7)
                poses = odometry.update_many(chunk.left, chunk.right)
            if chunk.times is not None:
                write(chunk.times, poses)
            else:  # sampled every interval of the spec
                write(
                    np.arange(lines, lines + len(chunk), dtype=np.float64)
                    * spec.needed("interval", UNTIMED),
                    poses,
                )
            lines += len(chunk)
        for future in pending:
            future.result()
    if lines == 0:
        first = f" ({report.first})" if report.first else ""
        raise LogFormatError(f"{args.log}: no usable readings{first}")
    for line in report.lines():
        outputs.say(line, to_stderr=True)
    outputs.say(
        f"{args.log}: {reader.summary()}; {stream.lines} poses written to {args.out}",
        to_stderr=True,
    )


def _trajectory_figure(poses: Any, covariances: Any, title: str) -> Any:
    from robosurvey.plot.odometry import trajectory_figure

    return trajectory_figure(poses, covariances, title=title)


UNTIMED: Final = "a log without timestamps (sampled every interval)"
"""What needs the robot's interval in ``odometry run`` (:meth:`RobotSpec.needed`)."""
STEP_RATIO: Final = (1e-4, 1e2)
"""Median step between a log's readings over the robot's interval beyond which ``odometry
run`` asks whether the time column is in seconds (milliseconds or microseconds read as
seconds give 1e3 or 1e6)."""


class _IssueReport:
    """The issues of a log as the command prints them: the first ``limit``, how many more,
    and loudly every interval rejected as an impossible jump (count and first lines)."""

    def __init__(self, source: object, limit: int = 20) -> None:
        self.source, self.limit = source, limit
        self.unit_warning: str | None = None
        self.steps_checked = False
        self.shown: list[Any] = []
        self.more = 0
        self.jumps = 0
        self.jump_lines: list[int] = []

    @property
    def first(self) -> Any:
        """The first issue, or None."""
        return self.shown[0] if self.shown else None

    def add(self, issues: Sequence[Any]) -> None:
        room = self.limit - len(self.shown)
        self.shown += issues[: max(room, 0)]
        self.more += max(0, len(issues) - max(room, 0))
        for issue in issues:
            if issue.kind == "jump":
                self.jumps += 1
                if len(self.jump_lines) < self.limit:
                    self.jump_lines.append(issue.line)

    def check_steps(self, times: Any, interval: float | None) -> None:
        """Warn once when the readings' median step (of the first
        :data:`~robosurvey.io.logs.MEDIAN_WINDOW` + 1, as the gap rule takes) is outside
        :data:`STEP_RATIO` times the robot's interval: a time column in other units than
        seconds (microseconds in ``t``, say) would go into the trajectory as seconds. No
        check for a robot that states no interval."""
        if self.steps_checked or times is None or len(times) < 2 or interval is None:
            return
        import numpy as np

        from robosurvey.io.logs import MEDIAN_WINDOW

        self.steps_checked = True
        step = float(np.median(np.diff(times[: MEDIAN_WINDOW + 1])))
        ratio = step / interval
        if step > 0 and not STEP_RATIO[0] <= ratio <= STEP_RATIO[1]:
            self.unit_warning = (
                f"robosurvey: warning: {self.source}: the readings are a median {step:.3g} s "
                f"apart, {ratio:.3g} times the robot's interval of {interval:.3g} s: is the "
                "time column in seconds? a millis() or micros() clock is read with "
                "--time-unit ms or us; the trajectory's times are written as read"
            )

    def lines(self) -> list[str]:
        out = [f"robosurvey: {self.source}: {issue}" for issue in self.shown]
        if self.unit_warning is not None:
            out.append(self.unit_warning)
        if self.more:
            out.append(f"robosurvey: {self.source}: ... and {self.more} more")
        if self.jumps:
            shown = ", ".join(map(str, self.jump_lines)) + (
                ", ..." if self.jumps > len(self.jump_lines) else ""
            )
            out.append(
                f"robosurvey: warning: {self.source}: {self.jumps} interval(s) REJECTED as "
                "impossible jumps and not integrated (the trajectory holds still over them), "
                f"lines {shown}"
            )
        return out


def run_live(args: argparse.Namespace) -> int:
    """Handler of ``robosurvey odometry live``."""
    from robosurvey.io.logs import CounterStream, rules_for_robot
    from robosurvey.io.serial_port import follow_port
    from robosurvey.io.text import counted
    from robosurvey.odometry.streaming import Odometry
    from robosurvey.robot import resolve_robot

    spec = resolve_robot(args.robot)
    _check_method(args.method)
    fields = tuple(f.strip() for f in args.fields.split(",") if f.strip())
    for option in _clock_options(args):
        if "t" not in fields:
            raise InputError(
                f"{option} is about a t field, and --fields {','.join(fields)} has none"
            )
    rules = rules_for_robot(
        spec, counter=args.counter, time_unit=args.time_unit, time_wraps=args.time_wraps
    )
    stream = CounterStream(rules, fields=fields)
    outputs = args.outputs
    readings = follow_port(
        args.port,
        args.baud,
        stream,
        Odometry(spec, method=args.method),
        out=outputs.open_append("out") if outputs.wanted("out") else None,
        max_readings=args.readings,
        idle=args.idle,
        retries=args.retries,
    )
    print(
        f"{args.port}: {counted(readings, 'reading')}, {counted(len(stream.issues), 'problem')}",
        file=sys.stderr,
    )
    return 0


def run_bag(args: argparse.Namespace) -> int:
    """Handler of ``robosurvey odometry bag``."""
    import numpy as np

    from robosurvey.io.bags import read_wheel_angles, write_odometry_bag
    from robosurvey.io.text import counted
    from robosurvey.io.trajectories import trajectory_writer
    from robosurvey.odometry.methods import integrate_travel
    from robosurvey.odometry.uncertainty import pose_covariances
    from robosurvey.robot import resolve_robot

    spec = resolve_robot(args.robot)
    _check_method(args.method)
    noise = _wheel_noise(args, spec)
    if noise is not None:
        _check_covariance_output(args, "out")
    angles = read_wheel_angles(args.bag, args.joint_states, args.left_joint, args.right_joint)
    if angles.skipped:
        shown = ", ".join(str(k) for k in angles.skipped[:20])
        more = ", ..." if len(angles.skipped) > 20 else ""
        print(
            f"robosurvey: {args.bag}: {counted(len(angles.skipped), 'message')} on "
            f"{args.joint_states} skipped, their time going backwards or repeated: {shown}{more}",
            file=sys.stderr,
        )
    if angles.interpolated or angles.dropped:
        print(
            f"robosurvey: {args.bag}: the wheels are in messages of their own on "
            f"{args.joint_states}: at {counted(angles.interpolated, 'time')} of "
            f"{len(angles.times)} one wheel's angle is interpolated between its messages"
            + (
                f"; {counted(angles.dropped, 'time')} left out (outside a wheel's messages, "
                "or a gap in them)"
                if angles.dropped
                else ""
            ),
            file=sys.stderr,
        )
    d_left, d_right = spec.wheel_diameters
    travel = (np.diff(angles.left) * d_left / 2, np.diff(angles.right) * d_right / 2)
    poses = integrate_travel(*travel, spec.wheel_separation, method=args.method)
    covariances = None
    if noise is not None:
        covariances = pose_covariances(
            poses,
            *travel,
            spec.wheel_separation,
            noise,
            parameter_covariance=spec.calibration_covariance,
        )
    outputs = args.outputs
    if outputs.wanted("out"):
        write = trajectory_writer(
            outputs.format("out"),
            angles.times,
            poses,
            method=args.method,
            covariances=covariances,
        )
        outputs.put("out", write)
    if args.write_odometry is not None:
        write_odometry_bag(
            outputs.staging_folder("bag_out"),
            args.write_odometry,
            angles.times,
            poses,
            covariances=covariances,
        )
        outputs.say(
            f"odometry written to {outputs.location('bag_out')} on {args.write_odometry}",
            to_stderr=True,
        )
    x, y, theta = poses[-1]
    outputs.say(
        f"{len(poses)} poses from {args.joint_states}; final pose x {x:.4f} m, y {y:.4f} m, "
        f"theta {theta:.4f} rad",
        to_stderr=True,
    )
    return 0
