"""The one output writer of the command line: check every output first, write them all last.

A command declares its outputs (and the inputs they must not overwrite) when it builds its
parser; :func:`robosurvey.cli.main` checks every declared location before the handler
computes anything and writes every output only after the handler has returned successfully.
So a bad ``--plot out.txt`` is refused in a millisecond, not after a minute of Monte Carlo; a
failure half-way leaves every existing file as it was; and a command cannot forget a check.

How a command uses it
---------------------
In ``add_parsers``::

    from robosurvey.cli.outputs import FIGURE, JSON, add_input, add_output

    add_input(p, "log", type=Path, metavar="LOG", help="the encoder log")
    add_output(p, "--json", kind=JSON, help="write the results as JSON")
    add_output(p, "--plot", kind=FIGURE, help="the figure")

In the handler, ``args.outputs`` is the checked :class:`Outputs`::

    out: Outputs = args.outputs
    ...compute...
    out.put("json", dumps(doc))             # text, bytes, or a function writing to a handle
    out.put_figure("plot", make_figure)     # built (and matplotlib imported) only if wanted
    out.say(summary)                        # printed after the files are written
    return 0

(:func:`robosurvey.cli.common.emit` does the last three lines for the usual ``--json`` /
``--plot`` pair.) ``out.wanted(dest)`` says whether an output was asked for and
``out.format(dest)`` which format its suffix chose (``"csv"``, ``"tum"``, ``"png"``, ...).
Puts are collected; ``main`` commits them when the handler returns 0 and throws them away
otherwise.

What is checked before computing, for every output
--------------------------------------------------
- the suffix is one the output can write (``--plot out.txt`` is refused, naming the allowed);
- the location is not a folder, not read-only (a regular file without write permission is
  never replaced, even by root), not under a regular file, and its folder exists and takes new
  files (probed by creating and removing a temporary file, so ``/proc``, read-only mounts and
  permissions are all caught the same way);
- it is not one of the command's inputs (``odometry run log.csv --out log.csv``), and no two
  outputs name the same file;
- ``-`` (standard output) is allowed only for outputs that can stream (JSON, CSV, TUM, TOML,
  and figures when standard output is not a terminal: ``--plot - | display`` works, a PNG is
  never printed onto a terminal), and for at most one output of a command.

How each output is written, after computing
-------------------------------------------
- a regular file (or a symbolic link to one, which stays a link): into a temporary file beside
  it, then renamed onto it (:func:`robosurvey.io.atomic.stage`); every output of the command is
  staged before the first rename, and the renames run with Ctrl-C held back until they are
  done, so a command writes all its outputs or none;
- a device, FIFO or socket, or a link to one (``/dev/null``, ``/dev/stdout``): opened and
  written in place, never replaced;
- ``-``: standard output (text, or bytes for a figure);
- a folder output (the report): created if missing, its files staged and renamed as above;
  other files in it are left alone;
- a new-folder output (a ROS bag): the tool writes into a temporary folder beside the target,
  renamed onto it at the end; the target must not exist;
- an append output (``odometry live --out``): opened for appending during the command, since a
  live recording must be readable while it grows; nothing in it is ever truncated.

The text summary (:meth:`Outputs.say`) goes to standard output after the files are written,
or to standard error when an output took standard output.
"""

from __future__ import annotations

import argparse
import contextlib
import errno
import io
import os
import signal
import stat
import sys
import tempfile
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import FrameType
from typing import IO, Any, BinaryIO, Final, Literal

from robosurvey.errors import OutputError
from robosurvey.io.atomic import Staged, stage, stage_directory

__all__ = [
    "BAG",
    "FIGURE",
    "JSON",
    "PATH",
    "RECORDING",
    "REPORT",
    "ROBOT_SPEC",
    "TRAJECTORY",
    "Content",
    "OutputKind",
    "Outputs",
    "add_input",
    "add_output",
]

Shape = Literal["file", "folder", "new_folder", "append"]
Content = str | bytes | Callable[[BinaryIO], Any]
"""What :meth:`Outputs.put` takes: text (written as UTF-8), bytes, or a function that writes
the bytes to a binary handle (for writers that stream, e.g. a columnar engine)."""


@dataclass(frozen=True, slots=True, kw_only=True)
class OutputKind:
    """What an output option can write.

    ``formats`` maps each allowed suffix (lower case, with the dot) to a format name; empty
    means any file name, in ``default_format``. ``stdout``: ``-`` is allowed. ``binary``:
    the content is bytes not meant for a terminal. ``shape``: a file, a folder of files, a new
    folder written by a tool, or a file appended to while the command runs.
    """

    name: str
    formats: Mapping[str, str] = field(default_factory=dict)
    default_format: str = ""
    stdout: bool = False
    binary: bool = False
    shape: Shape = "file"

    def describe(self) -> str:
        """The allowed names, for help texts: ``".png, .svg or .pdf"``."""
        suffixes = list(self.formats)
        if not suffixes:
            return "any file name"
        if len(suffixes) == 1:
            return suffixes[0]
        return ", ".join(suffixes[:-1]) + " or " + suffixes[-1]


JSON: Final = OutputKind(name="JSON", default_format="json", stdout=True)
FIGURE: Final = OutputKind(
    name="figure",
    formats={".png": "png", ".svg": "svg", ".pdf": "pdf"},
    default_format="png",
    stdout=True,
    binary=True,
)
TRAJECTORY: Final = OutputKind(
    name="trajectory",
    formats={".tum": "tum", ".txt": "tum", ".csv": "csv"},
    default_format="tum",
    stdout=True,
)
PATH: Final = OutputKind(
    name="path",
    formats={".csv": "csv", ".json": "json", ".geojson": "geojson"},
    default_format="csv",
    stdout=True,
)
ROBOT_SPEC: Final = OutputKind(
    name="robot spec", formats={".toml": "toml"}, default_format="toml", stdout=True
)
REPORT: Final = OutputKind(name="report folder", shape="folder")
BAG: Final = OutputKind(name="bag", shape="new_folder")
RECORDING: Final = OutputKind(
    name="recording", formats={".tum": "tum", ".txt": "tum"}, default_format="tum", shape="append"
)

_OUTPUTS_KEY: Final = "_robosurvey_outputs"
_INPUTS_KEY: Final = "_robosurvey_inputs"


@dataclass(frozen=True, slots=True)
class _Declared:
    dest: str
    option: str
    kind: OutputKind
    default_from: Callable[[argparse.Namespace], str | None] | None


def add_output(
    parser: argparse._ActionsContainer,
    *flags: str,
    kind: OutputKind,
    help: str,
    default: str | None = None,
    default_from: Callable[[argparse.Namespace], str | None] | None = None,
    **kwargs: Any,
) -> argparse.Action:
    """Add an output option to ``parser`` and declare it to the writer.

    ``help`` is completed with the allowed names and ``-`` where it applies. ``default_from``
    computes the location from the other options when the option is not given (the
    ``--bag-out`` beside ``BAG``); it returns None when there is no output.
    """
    suffixes = kind.describe()
    extra = []
    if kind.shape == "file" and kind.formats:
        extra.append(suffixes)
    if kind.stdout:
        extra.append("- for standard output")
    if default is not None:
        extra.append(f"default {default}")
    text = help + (f" ({'; '.join(extra)})" if extra else "")
    action = parser.add_argument(*flags, default=default, help=text, **kwargs)
    declared = list(parser.get_default(_OUTPUTS_KEY) or [])
    declared.append(_Declared(action.dest, flags[0], kind, default_from))
    parser.set_defaults(**{_OUTPUTS_KEY: tuple(declared)})
    return action


def add_input(parser: argparse._ActionsContainer, *flags: str, **kwargs: Any) -> argparse.Action:
    """Add an input option (or positional) to ``parser`` and declare it: no output of the
    command may overwrite a file given here. Values that are not existing paths (``paper``)
    are ignored by the check."""
    action = parser.add_argument(*flags, **kwargs)
    declared = list(parser.get_default(_INPUTS_KEY) or [])
    declared.append(action.dest)
    parser.set_defaults(**{_INPUTS_KEY: tuple(declared)})
    return action


Mode = Literal["stdout", "replace", "in_place", "folder", "new_folder", "append"]


@dataclass(slots=True, kw_only=True)
class _Target:
    declared: _Declared
    given: str
    mode: Mode
    path: Path | None
    format: str
    content: Content | None = None
    files: dict[str, Content] = field(default_factory=dict)
    staged_folder: Staged | None = None


class Outputs:
    """The checked outputs of one command; build with :meth:`from_args`."""

    def __init__(self, targets: Mapping[str, _Target]) -> None:
        self._targets = dict(targets)
        self._messages: list[tuple[str, bool]] = []
        self._appending: list[IO[str]] = []
        self._committed = False

    # --- building and checking ----------------------------------------------------------
    @classmethod
    def from_args(cls, args: argparse.Namespace) -> Outputs:
        """Check every output declared for the command ``args`` belongs to.

        Raises
        ------
        OutputError
            The first location that cannot be written, naming the option and the reason.
        """
        declared: Sequence[_Declared] = getattr(args, _OUTPUTS_KEY, ()) or ()
        inputs = _input_paths(args)
        targets: dict[str, _Target] = {}
        for item in declared:
            value = getattr(args, item.dest, None)
            if value is None and item.default_from is not None:
                value = item.default_from(args)
            if value is None:
                continue
            targets[item.dest] = _check(item, str(value), inputs)
        _check_distinct(list(targets.values()))
        return cls(targets)

    @classmethod
    def none(cls) -> Outputs:
        """No outputs (for handlers called outside :func:`robosurvey.cli.main`)."""
        return cls({})

    # --- what the handler asks -----------------------------------------------------------
    def wanted(self, dest: str) -> bool:
        """Whether the output ``dest`` (the option's argparse dest) was asked for."""
        return dest in self._targets

    def format(self, dest: str) -> str:
        """The format chosen by the output's suffix (``"csv"``, ``"tum"``, ``"png"``...)."""
        return self._target(dest).format

    def location(self, dest: str) -> str:
        """The output's location as the user gave it (for messages)."""
        return self._target(dest).given

    def put(self, dest: str, content: Content) -> None:
        """Set the content of a file output; it is written at :meth:`commit`."""
        target = self._target(dest)
        if target.mode in ("folder", "new_folder", "append"):
            raise TypeError(f"output {dest!r} is a {target.mode}, not a file")
        target.content = content

    def put_figure(self, dest: str, make: Callable[[], Any], *, dpi: int = 130) -> None:
        """Render ``make()`` (a matplotlib Figure) in the output's format, if it is wanted."""
        if not self.wanted(dest):
            return
        from robosurvey.plot import figure_bytes

        self.put(dest, figure_bytes(make(), self.format(dest), dpi=dpi))

    def put_in(self, dest: str, name: str, content: Content) -> None:
        """Add the file ``name`` to a folder output (the report)."""
        target = self._target(dest)
        if target.mode != "folder" or target.path is None:
            raise TypeError(f"output {dest!r} is not a folder")
        if Path(name).name != name or name in ("", ".", ".."):
            raise ValueError(f"a file in a folder output needs a plain name, got {name!r}")
        inside = target.path / name
        if inside.is_dir() or (inside.exists() and not _writable_file(inside)):
            raise OutputError(
                f"{target.declared.option} {target.given}: {name} in it is "
                f"{'a folder' if inside.is_dir() else 'read-only'}; cannot replace it"
            )
        target.files[name] = content

    def staging_folder(self, dest: str) -> Path:
        """A path (not yet existing) for a tool to write a new folder into; renamed onto the
        output's location at :meth:`commit`."""
        target = self._target(dest)
        if target.mode != "new_folder" or target.path is None:
            raise TypeError(f"output {dest!r} is not a new folder")
        if target.staged_folder is None:
            target.staged_folder = stage_directory(target.path)
        return target.staged_folder.tmp

    def open_append(self, dest: str) -> IO[str]:
        """Open an append output now (UTF-8 text); the caller writes and flushes as it goes.
        Returns the open handle; ``handle.tell() == 0`` means the file is new or empty."""
        target = self._target(dest)
        if target.mode not in ("append", "in_place") or target.path is None:
            raise TypeError(f"output {dest!r} is not an append output")
        handle = target.path.open("a", encoding="utf-8", newline="\n")
        self._appending.append(handle)
        return handle

    def say(self, text: str, *, to_stderr: bool = False) -> None:
        """A message for the user, printed after the outputs are written: on standard output
        (standard error if an output took standard output, or with ``to_stderr``)."""
        self._messages.append((text, to_stderr))

    # --- writing -------------------------------------------------------------------------
    def commit(self) -> None:
        """Write every output that was put: stage all, then publish all (Ctrl-C held back).

        Raises
        ------
        OutputError
            A wanted output was never given its content (a bug in the command).
        """
        missing = [
            t.declared.option
            for t in self._targets.values()
            if t.mode in ("stdout", "replace", "in_place") and t.content is None
        ]
        if missing:
            raise OutputError(f"internal error: no content for {', '.join(missing)}")
        staged: list[Staged] = []
        streams: list[tuple[_Target, bytes]] = []
        made: list[Path] = []
        try:
            for target in self._targets.values():
                if target.mode == "replace" and target.path is not None:
                    staged.append(stage(target.path, _writer(target.content)))
                elif target.mode in ("stdout", "in_place"):
                    streams.append((target, _as_bytes(target.content)))
                elif target.mode == "folder" and target.path is not None:
                    if not target.path.exists():
                        target.path.mkdir()
                        made.append(target.path)
                    for name, content in target.files.items():
                        staged.append(stage(target.path / name, _writer(content)))
                elif target.mode == "new_folder" and target.staged_folder is not None:
                    if not target.staged_folder.tmp.exists():
                        raise OutputError(
                            f"internal error: nothing was written for {target.declared.option}"
                        )
                    staged.append(target.staged_folder)
            with _interrupts_held():
                for item in staged:
                    item.publish()
                staged.clear()
                for target, data in streams:
                    _write_stream(target, data)
        except BaseException:
            for item in staged:
                item.discard()
            for folder in made:
                with contextlib.suppress(OSError):
                    folder.rmdir()
            raise
        self._committed = True
        self._close_appending()
        for text, to_stderr in self._messages:
            print(text, file=sys.stderr if to_stderr or self.uses_stdout() else sys.stdout)

    def discard(self) -> None:
        """Drop everything staged but not committed (called when the command failed)."""
        for target in self._targets.values():
            if target.staged_folder is not None and not self._committed:
                target.staged_folder.discard()
        self._close_appending()

    def uses_stdout(self) -> bool:
        """Whether an output goes to standard output (messages then go to standard error)."""
        return any(t.mode == "stdout" for t in self._targets.values())

    def _close_appending(self) -> None:
        for handle in self._appending:
            with contextlib.suppress(OSError):
                handle.close()
        self._appending.clear()

    def _target(self, dest: str) -> _Target:
        try:
            return self._targets[dest]
        except KeyError:
            raise KeyError(f"output {dest!r} was not asked for; check wanted() first") from None


# --- checks ------------------------------------------------------------------------------
def _input_paths(args: argparse.Namespace) -> list[tuple[str, os.stat_result]]:
    found = []
    for dest in getattr(args, _INPUTS_KEY, ()) or ():
        value = getattr(args, dest, None)
        values = value if isinstance(value, list | tuple) else [value]
        for item in values:
            if item is None or str(item) in ("", "-"):
                continue
            try:
                found.append((str(item), os.stat(item)))
            except (OSError, ValueError):
                continue  # not a file (a preset name) or unreadable: the reader will say
    return found


def _fail(item: _Declared, given: str, reason: str) -> OutputError:
    return OutputError(f"{item.option} {given}: {reason}")


def _check(item: _Declared, given: str, inputs: list[tuple[str, os.stat_result]]) -> _Target:
    kind = item.kind
    if given == "":
        raise _fail(item, "''", "empty file name")
    if given == "-":
        if not kind.stdout or kind.shape != "file":
            raise _fail(item, given, f"a {kind.name} cannot go to standard output; give a name")
        if kind.binary and sys.stdout.isatty():
            raise _fail(
                item, given, f"a {kind.name} is binary; redirect standard output or name a file"
            )
        return _Target(declared=item, given=given, mode="stdout", path=None, format=_fmt(kind))
    if kind.shape in ("file", "append") and given.endswith(("/", os.sep)):
        raise _fail(item, given, "ends in a slash, which names a folder; give a file name")
    path = Path(given)
    info = _stat(item, given, path)
    if kind.shape in ("folder", "new_folder"):
        return _check_folder(item, given, path, info)
    if info is not None and (_is_special_place(path) or not stat.S_ISREG(info.st_mode)):
        # a device or FIFO, or /dev/stdout, /dev/fd/N, /proc/self/fd/N: an open stream,
        # perhaps redirected to a regular file by the shell, which replacing would detach
        fmt = _suffix_format(item, given, path, optional=True)
    else:
        fmt = _suffix_format(item, given, path)
    if info is not None and _is_special_place(path) and not stat.S_ISDIR(info.st_mode):
        return _Target(declared=item, given=given, mode="in_place", path=path, format=fmt)
    if info is not None:
        if stat.S_ISDIR(info.st_mode):
            raise _fail(item, given, "is a folder; give a file name")
        for name, used in inputs:
            if (used.st_dev, used.st_ino) == (info.st_dev, info.st_ino):
                raise _fail(item, given, f"is also an input ({name}); choose another name")
        if not stat.S_ISREG(info.st_mode):  # a device, FIFO or socket: write in place
            if not os.access(path, os.W_OK):
                raise _fail(item, given, "cannot be written (permission denied)")
            return _Target(declared=item, given=given, mode="in_place", path=path, format=fmt)
        if not _writable_file(path, info):
            raise _fail(item, given, "is read-only; it is never replaced")
    real = Path(os.path.realpath(path))  # a link to a file stays a link: write its target
    _check_parent(item, given, real.parent)
    mode: Mode = "append" if kind.shape == "append" else "replace"
    return _Target(declared=item, given=given, mode=mode, path=real, format=fmt)


def _check_folder(item: _Declared, given: str, path: Path, info: os.stat_result | None) -> _Target:
    if item.kind.shape == "new_folder":
        if info is not None or path.is_symlink():
            raise _fail(item, given, "exists; the output must be a new folder")
        real = Path(os.path.realpath(path))
        _check_parent(item, given, real.parent)
        return _Target(declared=item, given=given, mode="new_folder", path=real, format="")
    if info is not None:
        if not stat.S_ISDIR(info.st_mode):
            raise _fail(item, given, "is not a folder")
        real = Path(os.path.realpath(path))
        _check_parent(item, given, real)
    else:
        real = Path(os.path.realpath(path))
        _check_parent(item, given, real.parent)
    return _Target(declared=item, given=given, mode="folder", path=real, format="")


def _is_special_place(path: Path) -> bool:
    absolute = os.path.abspath(path)
    return absolute.startswith(("/dev/", "/proc/"))


def _stat(item: _Declared, given: str, path: Path) -> os.stat_result | None:
    try:
        return path.stat()
    except FileNotFoundError:
        return None
    except NotADirectoryError:
        blocker = _first_non_folder(path)
        raise _fail(item, given, f"{blocker} is not a folder") from None
    except OSError as err:
        raise _fail(item, given, err.strerror or str(err)) from None


def _first_non_folder(path: Path) -> str:
    for parent in reversed(path.parents):
        if parent.exists() and not parent.is_dir():
            return str(parent)
    return str(path.parent)


def _suffix_format(item: _Declared, given: str, path: Path, *, optional: bool = False) -> str:
    kind = item.kind
    if not kind.formats:
        return kind.default_format
    suffix = path.suffix.lower()
    if optional and suffix not in kind.formats:
        return kind.default_format
    if suffix not in kind.formats:
        shown = f"suffix {suffix!r}" if suffix else "no suffix"
        raise _fail(item, given, f"{shown} is not supported; use {kind.describe()}")
    return kind.formats[suffix]


def _fmt(kind: OutputKind) -> str:
    return kind.default_format


def _writable_file(path: Path, info: os.stat_result | None = None) -> bool:
    info = info if info is not None else path.stat()
    return bool(info.st_mode & (stat.S_IWUSR | stat.S_IWGRP | stat.S_IWOTH)) and os.access(
        path, os.W_OK
    )


def _check_parent(item: _Declared, given: str, folder: Path) -> None:
    """The folder must exist, be a folder, and take a new file (probed, then removed).

    Messages name the folder as the user wrote it (relative stays relative)."""
    typed = Path(given).parent  # a link's target folder is shown as it really is
    shown = typed if folder == Path(os.path.realpath(typed)) else folder
    if not folder.exists():
        blocker = _first_non_folder(shown / "x")
        if Path(blocker).exists():
            raise _fail(item, given, f"{blocker} is not a folder")
        raise _fail(item, given, f"folder {shown} does not exist")
    if not folder.is_dir():
        raise _fail(item, given, f"{shown} is not a folder")
    try:
        fd, probe = tempfile.mkstemp(prefix=".robosurvey-probe.", dir=folder)
    except OSError as err:
        reason = err.strerror or str(err)
        if err.errno == errno.ENOENT:
            reason = "no new files can be created there"
        raise _fail(item, given, f"cannot write in {shown} ({reason})") from None
    os.close(fd)
    with contextlib.suppress(OSError):
        os.unlink(probe)


def _check_distinct(targets: list[_Target]) -> None:
    seen: dict[str, _Target] = {}
    to_stdout = [t for t in targets if t.mode == "stdout"]
    if len(to_stdout) > 1:
        options = " and ".join(t.declared.option for t in to_stdout)
        raise OutputError(f"{options} cannot both go to standard output")
    for target in targets:
        if target.mode not in ("replace", "append", "folder", "new_folder") or not target.path:
            continue
        key = str(target.path)
        if key in seen:
            first = seen[key]
            raise OutputError(
                f"{first.declared.option} {first.given} and {target.declared.option} "
                f"{target.given} name the same file"
            )
        seen[key] = target


# --- writing -----------------------------------------------------------------------------
def _writer(content: Content | None) -> Callable[[BinaryIO], Any]:
    if content is None:
        raise OutputError("internal error: an output has no content")
    if isinstance(content, str):
        data = content.encode("utf-8")
        return lambda handle: handle.write(data)
    if isinstance(content, bytes):
        return lambda handle: handle.write(content)
    return content


def _as_bytes(content: Content | None) -> bytes:
    if isinstance(content, bytes):
        return content
    if isinstance(content, str):
        return content.encode("utf-8")
    buffer = io.BytesIO()
    _writer(content)(buffer)
    return buffer.getvalue()


def _write_stream(target: _Target, data: bytes) -> None:
    if target.mode == "stdout":
        sys.stdout.flush()
        buffer = getattr(sys.stdout, "buffer", None)
        if buffer is not None:
            buffer.write(data)
            buffer.flush()
        else:  # a text-only stream (some test harnesses)
            sys.stdout.write(data.decode("utf-8", "replace"))
        return
    assert target.path is not None
    with target.path.open("wb") as handle:  # a device or FIFO: written in place
        handle.write(data)


@contextlib.contextmanager
def _interrupts_held() -> Iterator[None]:
    """Hold Ctrl-C back while outputs are renamed into place, then deliver it."""
    try:
        previous = signal.getsignal(signal.SIGINT)
    except ValueError:  # not the main thread: signals cannot be handled here
        yield
        return
    received: list[int] = []

    def hold(signum: int, frame: FrameType | None) -> None:
        received.append(signum)

    try:
        signal.signal(signal.SIGINT, hold)
    except ValueError:
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
    if received:
        raise KeyboardInterrupt
