"""The output writer, the failure translator and the resource guard, through ``main``."""

import errno
import json
import os
import stat
import subprocess
import sys
from pathlib import Path

import pytest

from robosurvey.cli.failures import describe
from robosurvey.errors import ResourceError
from robosurvey.resources import _meminfo, check_memory, check_work, format_bytes

SMALL_SURVEY = ("survey", "--rows", "3", "--cols", "3", "--trials", "50", "--quiet")


def one_error_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("robosurvey") and "error:" in lines[0], err
    assert "Traceback" not in err
    return lines[0]


@pytest.fixture
def in_tmp(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "adir").mkdir()
    (tmp_path / "garbage.bin").write_bytes(bytes(range(256)) * 4)
    return tmp_path


# The cases the integrator's hook runs: exit 2 and one line on stderr, each.
HOOK_CASES = [
    (["survey", "--rows", "5", "--cols", "6", "--json", "adir"], "--json adir: is a folder"),
    (["survey", "--rows", "5", "--cols", "6", "--seed", "-1"], "invalid seed '-1'"),
    (["survey", "--rows", "5", "--cols", "6", "--robot", "garbage.bin"], "garbage.bin"),
    (["plan", "--rows", "5", "--cols", "6", "--out", "garbage.bin/x.csv"], "not a folder"),
    (["survey", "--rows", "5", "--cols", "6", "--plot", "out.txt"], "suffix '.txt'"),
]


@pytest.mark.parametrize(("argv", "message"), HOOK_CASES)
def test_the_hook_cases_are_one_line_and_exit_2(in_tmp, cli, argv, message):
    status, out, err = cli(*argv)
    assert status == 2
    assert message in one_error_line(err)
    assert out == ""
    assert sorted(p.name for p in in_tmp.iterdir()) == ["adir", "garbage.bin"]


def test_errors_have_the_prefixes_docs_cli_md_states(in_tmp, cli):
    """docs/cli.md promised ``robosurvey: error: ...`` for all bad input, but a subcommand's
    parser prints its own name (``robosurvey umbmark simulate: error: ...``). The page now
    states both forms; each kind of error is held to the form the page gives it."""
    import re

    page = (Path(__file__).parents[1] / "docs" / "cli.md").read_text()
    row = next(line for line in page.splitlines() if line.startswith("| 2 |"))
    forms = re.findall(r"`(robosurvey[^`]*: error: \.\.\.[^`]*)`", row)
    assert len(forms) == 2, row

    def pattern(form, command):
        text = re.escape(form.replace("<command>", command)).replace(re.escape("..."), ".+")
        return "^" + text + "$"

    parsed, found = (f for f in sorted(forms, key=lambda f: "<command>" not in f))
    status, _, err = cli("umbmark", "simulate", "--runs", "0")
    assert status == 2 and re.match(pattern(parsed, "umbmark simulate"), one_error_line(err))
    assert "--runs" in err
    status, _, err = cli("umbmark", "simulate", "--robot", "no.toml")
    assert status == 2 and re.match(pattern(found, ""), one_error_line(err))
    assert "no.toml" in err
    status, _, err = cli("umbmark", "simulate", "--no-such-option")  # the top parser's
    assert status == 2 and re.match(pattern(found, ""), one_error_line(err))
    assert "--no-such-option" in err


def test_a_bad_output_is_refused_before_any_computing(in_tmp, cli, monkeypatch):
    import robosurvey.coverage.survey as survey  # where the handler finds it when it runs

    def never(*args, **kwargs):
        raise AssertionError("computed before checking the outputs")

    monkeypatch.setattr(survey, "compare_planners", never)
    status, _, err = cli(*SMALL_SURVEY, "--json", "ok.json", "--plot", "adir")
    assert status == 2 and "--plot adir" in one_error_line(err)
    assert not (in_tmp / "ok.json").exists()


@pytest.mark.parametrize(
    ("option", "target", "reason"),
    [
        ("--json", "/proc/x.json", "cannot write in /proc"),
        ("--json", "/sys/x.json", "cannot write in /sys"),
        ("--json", "missing/x.json", "folder missing does not exist"),
        ("--json", "garbage.bin/deeper/x.json", "garbage.bin is not a folder"),
        ("--plot", "figure", "no suffix is not supported"),
        ("--plot", "figure.PNG.txt", "suffix '.txt' is not supported; use .png, .svg or .pdf"),
        ("--json", "", "empty file name"),
    ],
)
def test_unwritable_places_are_named(in_tmp, cli, option, target, reason):
    status, _, err = cli(*SMALL_SURVEY, option, target)
    assert status == 2 and reason in one_error_line(err)


def test_a_read_only_file_is_never_replaced_even_by_root(in_tmp, cli):
    kept = in_tmp / "kept.json"
    kept.write_text("precious")
    kept.chmod(0o444)
    status, _, err = cli(*SMALL_SURVEY, "--json", str(kept))
    assert status == 2 and "is read-only" in one_error_line(err)
    assert kept.read_text() == "precious"


def test_two_outputs_naming_one_file_are_refused(in_tmp, cli):
    status, _, err = cli("umbmark", "simulate", "--json", "a.toml", "--write-spec", "./a.toml")
    assert status == 2 and "name the same file" in one_error_line(err)
    status, _, err = cli(*SMALL_SURVEY, "--json", "-", "--plot", "-")
    assert status == 2 and "cannot both go to standard output" in one_error_line(err)


def test_an_output_that_is_an_input_is_refused(in_tmp, cli):
    log = in_tmp / "log.csv"
    log.write_text("t,left,right\n0,1,1\n0.25,2,2\n")
    before = log.read_bytes()
    status, _, err = cli("odometry", "run", str(log), "--robot", "paper", "--out", "log.csv")
    assert status == 2 and "is also an input" in one_error_line(err)
    assert log.read_bytes() == before
    robot = in_tmp / "r.toml"
    robot.write_text(
        'width = "15cm"\nwheel_diameter = "5cm"\nresolution = "0.544cm"\nspeed = "60rpm"\n'
        'interval = "0.25s"\n'
    )
    kept = robot.read_bytes()
    status, _, err = cli("umbmark", "simulate", "--robot", "r.toml", "--write-spec", "r.toml")
    assert status == 2 and "is also an input (r.toml)" in one_error_line(err)
    assert robot.read_bytes() == kept


def test_devices_are_written_in_place_and_links_to_files_stay_links(in_tmp, cli):
    status, _, _ = cli(*SMALL_SURVEY, "--json", "/dev/null")
    assert status == 0
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)
    real = in_tmp / "real.json"
    real.write_text("old")
    (in_tmp / "link.json").symlink_to(real)
    status, _, _ = cli(*SMALL_SURVEY, "--json", "link.json")
    assert status == 0
    assert (in_tmp / "link.json").is_symlink()
    assert json.loads(real.read_text())["grid"]["rows"] == 3


def test_a_fifo_is_written_in_place(in_tmp, cli):
    fifo = in_tmp / "pipe"
    os.mkfifo(fifo)
    received = []

    import threading

    def read() -> None:
        with open(fifo, "rb") as handle:
            received.append(handle.read())

    reader = threading.Thread(target=read)
    reader.start()
    status, _, _ = cli("plan", "--rows", "2", "--cols", "2", "--out", str(fifo))
    reader.join(timeout=30)
    assert status == 0 and stat.S_ISFIFO(os.stat(fifo).st_mode)
    assert received[0].decode().splitlines()[0] == "step,row,col,x_m,y_m"


def test_a_failure_after_computing_leaves_every_file_as_it_was(in_tmp, cli, monkeypatch):
    import robosurvey.plot

    (in_tmp / "s.json").write_text("old json")
    (in_tmp / "s.png").write_bytes(b"old png")

    def broken(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device", "s.png")

    monkeypatch.setattr(robosurvey.plot, "figure_bytes", broken)
    status, _, err = cli(*SMALL_SURVEY, "--json", "s.json", "--plot", "s.png")
    assert status == 2 and "s.png: No space left on device" in one_error_line(err)
    assert (in_tmp / "s.json").read_text() == "old json"
    assert (in_tmp / "s.png").read_bytes() == b"old png"
    assert sorted(p.name for p in in_tmp.iterdir()) == ["adir", "garbage.bin", "s.json", "s.png"]


def test_ctrl_c_exits_130_with_nothing_written(in_tmp, cli, monkeypatch):
    import robosurvey.coverage.survey as survey  # where the handler finds it when it runs

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(survey, "compare_planners", interrupted)
    status, out, err = cli(*SMALL_SURVEY, "--json", "s.json")
    assert status == 130 and "interrupted" in err and out == ""
    assert not (in_tmp / "s.json").exists()


def test_a_bug_is_one_line_with_exit_1(in_tmp, cli, monkeypatch):
    import robosurvey.coverage.survey as survey  # where the handler finds it when it runs

    def buggy(*args, **kwargs):
        raise TypeError("unsupported operand")

    monkeypatch.delenv("ROBOSURVEY_DEBUG", raising=False)
    monkeypatch.setattr(survey, "compare_planners", buggy)
    status, _, err = cli(*SMALL_SURVEY)
    assert status == 1
    assert "internal error: TypeError: unsupported operand" in err.strip()
    assert len(err.strip().splitlines()) == 1


def test_plan_goes_to_stdout_and_summaries_step_aside(cli):
    status, out, err = cli("plan", "--rows", "2", "--cols", "2")
    assert status == 0 and out.splitlines()[0] == "step,row,col,x_m,y_m" and err == ""
    status, out, err = cli(*SMALL_SURVEY, "--json", "-")
    assert status == 0 and json.loads(out)["grid"]["cols"] == 3
    assert "Koopman limit" in err  # the table moves to stderr when stdout carries the JSON


PLAN_TO_STDOUT = [sys.executable, "-m", "robosurvey", "plan", "--rows", "2", "--cols", "2"]
PLAN_TO_STDOUT += ["--out", "/dev/null", "--plot", "-"]


def test_a_figure_goes_to_a_pipe_but_never_onto_a_terminal(tmp_path):
    env = dict(os.environ, PYTHONWARNINGS="ignore")
    piped = subprocess.run(
        PLAN_TO_STDOUT,
        capture_output=True,
        env=env,
        timeout=120,
        check=False,
    )
    assert piped.returncode == 0 and piped.stdout[:8] == b"\x89PNG\r\n\x1a\n"
    master, slave = os.openpty()
    try:
        on_tty = subprocess.run(
            PLAN_TO_STDOUT,
            stdout=slave,
            stderr=subprocess.PIPE,
            env=env,
            timeout=120,
            check=False,
        )
    finally:
        os.close(slave)
        os.close(master)
    assert on_tty.returncode == 2
    assert "binary" in one_error_line(on_tty.stderr.decode())


def test_live_recording_appends_and_never_truncates(tmp_path):
    pytest.importorskip("serial")
    from robosurvey.cli.outputs import Outputs
    from robosurvey.io.logs import CounterStream, rules_for_robot
    from robosurvey.io.serial_port import follow_port
    from robosurvey.odometry.streaming import Odometry
    from robosurvey.robot import PAPER_ROBOT

    class Device:
        def __init__(self, port, baud, timeout):
            self.lines = [b"0,0,0\n", b"0.25,7,7\n"]

        def readline(self):
            return self.lines.pop(0) if self.lines else b""

        def close(self):
            pass

    recording = tmp_path / "live.tum"
    args = main_args(["odometry", "live", "--port", "x", "--robot", "paper"], recording)
    for _ in range(2):
        outputs = Outputs.from_args(args)
        stream = CounterStream(
            rules_for_robot(PAPER_ROBOT), fields=("t", "left_total", "right_total")
        )
        follow_port(
            "x",
            9600,
            stream,
            Odometry(PAPER_ROBOT),
            out=outputs.open_append("out"),
            max_readings=2,
            opener=Device,
            echo=lambda _: None,
        )
        outputs.commit()
    lines = recording.read_text().splitlines()
    assert lines[0].startswith("#") and sum(line.startswith("#") for line in lines) == 1
    assert len(lines) == 1 + 2 * 2


def main_args(argv: list[str], out: Path):
    from robosurvey.cli import build_parser

    return build_parser().parse_args([*argv, "--out", str(out)])


# --- the failure translator -----------------------------------------------------------------
def test_describe_names_the_file_and_the_reason():
    assert describe(FileNotFoundError(2, "No such file or directory", "x.csv")) == (
        "x.csv: No such file or directory"
    )
    text = describe(UnicodeDecodeError("utf-8", b"\xff", 0, 1, "invalid start byte"))
    assert text is not None and "byte 0xff at position 0" in text
    assert describe(MemoryError("Unable to allocate 74.5 GiB")) == (
        "not enough memory: Unable to allocate 74.5 GiB; try a smaller size"
    )
    assert describe(ResourceError("x needs\nabout 4 GiB")) == "x needs about 4 GiB"
    assert describe(TypeError("bug")) is None


# --- the resource guard -------------------------------------------------------------------
def test_check_memory_refuses_with_the_estimate_and_what_is_available():
    with pytest.raises(
        ResourceError, match=r"^grid needs about 40 GiB of memory, 22 GiB available$"
    ):
        check_memory(40 * 2**30, "grid", available=22 * 2**30)
    check_memory(10 * 2**30, "grid", available=22 * 2**30)  # fits
    check_memory(100 * 2**20, "small", available=1)  # below SMALL: never refused
    with pytest.raises(ResourceError, match="unbounded"):
        check_memory(float("inf"), "grid", available=22 * 2**30)
    with pytest.raises(ResourceError, match="at most 1e"):
        check_work(2e12, "trials", limit=1e10)


def test_available_memory_reads_meminfo(tmp_path):
    info = tmp_path / "meminfo"
    info.write_text("MemTotal: 100 kB\nMemFree: 10 kB\nMemAvailable:   2048 kB\n")
    assert _meminfo(info) == 2048 * 1024
    info.write_text("MemTotal: 100 kB\n")
    assert _meminfo(info) is None
    assert _meminfo(tmp_path / "missing") is None
    assert format_bytes(2048 * 1024) == "2 MiB"


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["survey", "--rows", "100000", "--cols", "100000"], "needs about 9.31 TiB of memory"),
        (["plan", "--rows", "100000", "--cols", "100000"], "needs about 4.66 TiB of memory"),
        (["umbmark", "simulate", "--side", "1000km"], "GiB of memory"),
        (["mission", "--rows", "1000", "--cols", "1000"], "a mission over 1000 x 1000 cells"),
        (["survey", "--trials", "1000000000"], "would take about"),
    ],
)
def test_work_too_big_is_refused_before_it_starts(cli, argv, message):
    status, out, err = cli(*argv)
    assert status == 2 and message in one_error_line(err) and out == ""


def test_every_command_and_option_is_described_with_its_default():
    import argparse

    from robosurvey.cli import build_parser

    def leaves(parser, name=""):
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                for sub_name, sub in action.choices.items():
                    yield from leaves(sub, f"{name} {sub_name}".strip())
                return
        yield name, parser

    missing = []
    for name, parser in leaves(build_parser()):
        if not parser.description:
            missing.append(f"{name}: no description")
        for action in parser._actions:
            if isinstance(action, argparse._HelpAction):
                continue
            option = action.option_strings[-1] if action.option_strings else action.dest
            text = (action.help or "").lower()
            if not text:
                missing.append(f"{name} {option}: no help")
            elif (
                action.default not in (None, False)
                and not action.required
                and "default" not in text
            ):
                missing.append(f"{name} {option}: default {action.default!r} not shown")
    assert not missing, missing


def test_ctrl_c_while_the_command_line_imports_is_one_line_and_130(monkeypatch, capsys):
    import builtins

    from robosurvey import _entry

    real_import = builtins.__import__

    def interrupted(name, *args, **kwargs):
        if name == "robosurvey.cli":
            raise KeyboardInterrupt
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", interrupted)
    with pytest.raises(SystemExit) as exit_:
        _entry.run()
    assert exit_.value.code == 130
    assert capsys.readouterr().err == "robosurvey: interrupted\n"


def test_a_mission_too_long_for_the_time_limit_is_refused(monkeypatch):
    # with memory to spare, the time alone refuses it: 1e8 objects at the measured rate
    # (MISSION_SECONDS_PER_OBJECT, 4e-5 s) take about 67 min, over the hour; 1e7 take 400 s
    import robosurvey.resources as resources
    from robosurvey.budgets import MISSION_SECONDS_PER_OBJECT, check_mission
    from robosurvey.coverage.grid import Grid

    monkeypatch.setattr(resources, "available_memory", lambda: 2**60)
    grid = Grid(rows=8, cols=8, cell_size=0.3)
    assert (
        MISSION_SECONDS_PER_OBJECT * 1e8 > resources.TIME_LIMIT > MISSION_SECONDS_PER_OBJECT * 1e7
    )
    with pytest.raises(
        ResourceError,
        match=r"100000000 objects would take about 66.7 min \(estimated\); the limit is 60 min",
    ):
        check_mission(grid, objects=100_000_000)
    check_mission(grid, objects=10_000_000)


def test_a_mission_counts_the_memory_of_its_json(monkeypatch):
    # measured: 400,000 objects peak at 0.416 GB without --json and 1.58 GB with it; the
    # budget is 2048 B an object and 6144 B more for the JSON; with 12 GiB available, 9.6 GiB
    # are planned for
    import robosurvey.resources as resources
    from robosurvey.budgets import check_mission
    from robosurvey.coverage.grid import Grid

    monkeypatch.setattr(resources, "available_memory", lambda: 12 * 2**30)
    grid = Grid(rows=8, cols=8, cell_size=0.3)
    check_mission(grid, objects=600_000)  # about 1.1 GiB: fits
    check_mission(grid, objects=1_000_000, json=True)  # about 7.6 GiB: fits
    with pytest.raises(ResourceError, match=r"1500000 objects as JSON needs about 11.4 GiB"):
        check_mission(grid, objects=1_500_000, json=True)
    check_mission(grid, objects=1_500_000)  # the same without the JSON fits
