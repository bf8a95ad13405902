"""A live robot over a serial port (pyserial, extra ``serial``): counter lines in, poses out.

The trajectory file is appended to as the lines arrive, one flushed line per pose, so a crash
or Ctrl-C loses nothing already read (it is the one file robosurvey does not write atomically:
it must be readable while it grows). The caller opens it (for appending: an earlier recording
is never truncated) and closes it.
"""

from __future__ import annotations

import contextlib
import sys
import time
from collections.abc import Callable
from typing import IO, Any

from robosurvey.errors import RobosurveyError
from robosurvey.io.logs import CounterStream
from robosurvey.io.trajectories import TUM_HEADER, append_tum
from robosurvey.odometry.streaming import Odometry

__all__ = ["follow_port"]


def _serial() -> Any:
    try:
        import serial
    except ImportError as err:
        raise RobosurveyError(
            "reading a serial port needs pyserial: pip install 'robosurvey[serial]'"
        ) from err
    return serial


def follow_port(
    port: str,
    baud: int,
    stream: CounterStream,
    odometry: Odometry,
    *,
    out: IO[str] | None = None,
    max_readings: int | None = None,
    idle: float | None = None,
    retries: int = 10,
    retry_delay: float = 1.0,
    echo: Callable[[str], None] = print,
    warn: Callable[[str], None] = lambda text: print(text, file=sys.stderr),
    opener: Callable[..., Any] | None = None,
) -> int:
    """Read counter lines from ``port`` until ``max_readings`` readings, ``idle`` seconds
    without a line, or Ctrl-C, and integrate them with ``odometry``.

    ``stream`` checks each line (the log reader's rules) and gives its interval's counts;
    each reading's pose is echoed (``t x y theta``) and appended to ``out``, an open text
    file (TUM; the header is written only when the file is empty, so an existing recording is
    continued, never truncated). A line is taken once its line end has arrived (a read that
    times out within a line waits for the rest); a line still without its end when the
    reading stops (or the connection is lost) is reported and not used, as the log reader
    treats a log's last line without a line end. Malformed
    lines are reported and skipped; a lost connection is reopened up to ``retries`` times,
    ``retry_delay`` seconds apart, the counters' last reading kept (a counter that reset shows
    as a jump and is not integrated). Returns the number of readings.

    Raises
    ------
    RobosurveyError
        The port cannot be opened, or the connection stays lost.
    """
    serial = _serial()
    open_port = opener if opener is not None else serial.Serial
    errors: tuple[type[BaseException], ...] = (serial.SerialException, OSError)

    def connect() -> Any:
        try:
            return open_port(port, baud, timeout=0.2)
        except errors as err:
            raise RobosurveyError(f"cannot open serial port {port!r}: {err}") from err

    device = connect()
    handle = out
    if handle is not None and handle.tell() == 0:
        handle.write(TUM_HEADER + "\n")
        handle.flush()
    line = 0
    reported = 0
    pending = b""  # what arrived since the last line end (a read times out within a line)

    def cut() -> None:  # the line begun in ``pending`` never ends: reported, not used
        nonlocal pending
        issue = stream.cut(pending.decode("utf-8", "replace"), line + 1)
        if issue is not None:
            warn(f"robosurvey: {port}: {issue}")
        pending = b""

    last_data = time.monotonic()
    try:
        while max_readings is None or stream.readings < max_readings:
            if idle is not None and time.monotonic() - last_data > idle:
                warn(f"robosurvey: no data from {port} for {idle:g} s; stopping")
                break
            try:
                raw = device.readline()
            except errors as err:
                warn(f"robosurvey: connection to {port} lost ({err}); reconnecting")
                cut()
                reported = len(stream.issues)
                device = _reconnect(device, connect, retries, retry_delay, warn)
                continue
            if not raw:
                continue
            last_data = time.monotonic()
            pending += raw
            if not pending.endswith(b"\n"):  # the rest of the line is still to come
                continue
            line += 1
            text, pending = pending.decode("utf-8", "replace"), b""
            result = stream.feed(text, line, time.monotonic())
            for issue in stream.issues[reported:]:
                warn(f"robosurvey: {port}: {issue}")
            reported = len(stream.issues)
            if result is None:
                continue
            t, left, right = result
            x, y, theta = odometry.update_signed(left, right)
            echo(f"{t:.6f} {x:.6f} {y:.6f} {theta:.6f}")
            if handle is not None:
                append_tum(handle, t, (x, y, theta))
    except KeyboardInterrupt:
        warn("robosurvey: stopped")
    finally:
        cut()
        for issue in stream.finish():
            warn(f"robosurvey: {port}: {issue}")
        device.close()
    return stream.readings


def _reconnect(
    device: Any,
    connect: Callable[[], Any],
    retries: int,
    delay: float,
    warn: Callable[[str], None],
) -> Any:
    with contextlib.suppress(Exception):  # a broken port may fail to close; nothing to keep
        device.close()
    last: BaseException | None = None
    for attempt in range(1, retries + 1):
        time.sleep(delay)
        try:
            return connect()
        except RobosurveyError as err:
            last = err
            warn(f"robosurvey: reconnect {attempt}/{retries} failed")
    raise RobosurveyError(f"connection lost and not regained after {retries} attempts: {last}")
