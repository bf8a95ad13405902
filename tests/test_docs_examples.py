"""The README and docs/ as a new user reads them: the examples run, the references resolve.

What runs, page by page (README.md, then docs/*.md), in the order the page gives it, in one
temporary folder per page that looks like the repository root: ``.venv`` (the environment
running the tests) and ``src`` (the shipped data) are linked into it, and the files a user
brings are put into it: ``robot.toml`` is the README's robot block, the others (an encoder
log, hand-measured UMBmark returns, a small campaign) are ``tests/data/docs/``.

- A fenced block marked ``sh``: every line (backslash continuations joined) that starts with
  ``robosurvey`` or ``$R`` is a command; ``NAME=VALUE`` lines set shell variables, evaluated
  by bash (``F=$(.venv/bin/python -c ...)``); other lines (``make``, ``dask``) are not
  robosurvey's and are not run. A command's words are expanded by bash (variables, globs),
  then it runs in this process (``robosurvey.cli.main``, so the interpreter starts once); it
  must exit 0 and every output it names (``--out``, ``--plot``, ``--json``, ...) must exist
  afterwards. A pipe into ``jq FILTER`` is checked by following FILTER's path (``.key``,
  ``[]``) in the JSON printed: it must lead to at least one value (so the test needs no
  jq). Where a command says ``$R``, the page must have set ``R`` to the environment's
  ``robosurvey`` (``R=.venv/bin/robosurvey``).
- A fenced block marked ``python`` runs with ``exec`` in a fresh namespace (as a script in a
  new interpreter when it guards on ``__name__ == "__main__"``, as a campaign's worker
  processes need); it must not raise.
- A fenced block marked ``toml`` is loaded by what reads it: a ``[campaign]`` table by
  ``load_campaign``, anything else as a robot by ``load_robot``.
- A fenced block marked ``text`` with ``<!-- output -->`` on the line above it is what the
  ``sh`` block before it prints: each of its lines (spaces squeezed) must be a line of the
  commands' standard output and error, in the same order. That keeps the figures a page
  quotes from a command equal to what the command prints now.
- A fenced block in any other language, or unmarked, is text (output, a layout, SQL) and is
  not run; an unmarked block with a line starting ``robosurvey`` or ``$R`` fails the test:
  commands go in ``sh`` blocks.

Opting out. An HTML comment on the lines just above a block's fence:

- ``<!-- not run: REASON -->``: the whole block;
- ``<!-- not run "WORDS": REASON -->``: the commands of the block whose words after
  ``robosurvey`` (or ``$R``), as written, start with WORDS.

An opted-out command is still parsed by robosurvey's own parser (its options must exist);
``test_opt_outs_are_listed`` names each with its reason, and the terminal summary lists
them. A command that takes more than about 10 s here is opted out with its measured time as
the reason (the whole file takes 19 s on the 2 shared cores at a load of 4, 15 Dec 2026).
pytest's terminal summary also gives their total time and the five slowest.

References: every relative Markdown link and every path named in a code span (``docs/...``,
``benchmarks/...``, ``coverage/strips.py``) exists; every ``robosurvey.x.y`` names a module
or an attribute; every ``--option`` written after ``robosurvey COMMAND`` is an option of that
command, and every other ``--option`` in a code span is one of some command.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import json
import os
import re
import shlex
import shutil
import subprocess
import sys
import time
import tomllib
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest

from robosurvey.campaign import load_campaign
from robosurvey.cli import build_parser, main
from robosurvey.robot import load_robot

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
INPUTS = ROOT / "tests" / "data" / "docs"
RUN_LANGUAGES = ("sh", "python", "toml")

FENCE = re.compile(r"^(?P<indent> *)```(?P<lang>[\w-]*)\s*$")
OUTPUT = re.compile(r"^\s*<!-- output -->\s*$")
OPT_OUT = re.compile(r'^\s*<!-- not run(?: "(?P<words>[^"]+)")?: (?P<reason>.+?) -->\s*$')
COMMAND = re.compile(r"^(?:robosurvey|\$R)(?:\s|$)")
ASSIGNMENT = re.compile(r"^(?P<name>[A-Za-z_]\w*)=(?P<value>.*)$")


# --- reading the pages ------------------------------------------------------------------------
@dataclass(frozen=True, slots=True, kw_only=True)
class Block:
    """One fenced block: its page, first line (the fence's), language, text and opt-outs."""

    page: str
    line: int
    lang: str
    text: str
    opt_outs: tuple[tuple[str | None, str], ...]  # (words or None for the whole block, reason)
    is_output: bool = False  # marked <!-- output -->: what the sh block before it prints

    @property
    def where(self) -> str:
        return f"{self.page}:{self.line}"

    def opted_out(self, words: str | None = None) -> str | None:
        """The reason this block (``words`` None) or this command is not run, or None."""
        for prefix, reason in self.opt_outs:
            if prefix is None:
                return reason
            if words is not None and words.startswith(prefix):
                return reason
        return None


def blocks_of(path: Path) -> list[Block]:
    """Every fenced block of a Markdown page, with the opt-out comments just above it."""
    lines = path.read_text(encoding="utf-8").splitlines()
    found: list[Block] = []
    number = 0
    while number < len(lines):
        opening = FENCE.match(lines[number])
        if not opening:
            number += 1
            continue
        indent, lang = len(opening["indent"]), opening["lang"]
        body: list[str] = []
        end = number + 1
        while end < len(lines) and not FENCE.match(lines[end]):
            body.append(lines[end][indent:] if lines[end][:indent].isspace() else lines[end])
            end += 1
        opt_outs = []
        above = number - 1
        is_output = above >= 0 and bool(OUTPUT.match(lines[above]))
        while above >= 0 and (match := OPT_OUT.match(lines[above])):
            opt_outs.insert(0, (match["words"], match["reason"]))
            above -= 1
        found.append(
            Block(
                page=path.relative_to(ROOT).as_posix(),
                line=number + 1,
                lang=lang,
                text="\n".join(body),
                opt_outs=tuple(opt_outs),
                is_output=is_output,
            )
        )
        number = end + 1
    return found


def logical_lines(text: str) -> Iterator[str]:
    """The lines of a shell block with backslash continuations joined, blank lines dropped."""
    pending = ""
    for raw in text.splitlines():
        if raw.rstrip().endswith("\\"):
            pending += raw.rstrip()[:-1] + " "
            continue
        line = (pending + raw).strip()
        pending = ""
        if line:
            yield line


def split_pipe(line: str) -> tuple[str, str | None]:
    """``line`` cut at its first unquoted ``|`` outside a comment: (command, consumer)."""
    quote = None
    for i, char in enumerate(line):
        if quote:
            quote = None if char == quote else quote
        elif char in "'\"":
            quote = char
        elif char == "#" and (i == 0 or line[i - 1].isspace()):
            return line, None
        elif char == "|":
            return line[:i].strip(), line[i + 1 :].strip()
    return line, None


def command_words(line: str) -> str:
    """The words after ``robosurvey``/``$R``, without a trailing comment (for matching)."""
    words = shlex.split(split_pipe(line)[0], comments=True)
    return " ".join(words[1:])


@dataclass(frozen=True, slots=True, kw_only=True)
class Example:
    """One thing the test runs (or lists as opted out): a command, a Python or TOML block."""

    block: Block
    kind: str  # "assign", "command", "python", "toml", "output"
    text: str
    skip: str | None  # the opt-out reason

    @property
    def name(self) -> str:
        head = self.text.splitlines()[0] if self.text else ""
        return f"{self.block.where} {self.kind}: {head[:70]}"


def examples_of(page: Path) -> list[Example]:
    """What a page asks the reader to run, in order."""
    found: list[Example] = []
    last_sh: Block | None = None
    for block in blocks_of(page):
        if block.is_output:
            assert last_sh is not None, f"{block.where}: an output block follows no sh block"
            found.append(
                Example(block=block, kind="output", text=block.text, skip=last_sh.opted_out())
            )
        elif block.lang == "sh":
            last_sh = block
            for line in logical_lines(block.text):
                if COMMAND.match(line):
                    words = command_words(line)
                    found.append(
                        Example(
                            block=block,
                            kind="command",
                            text=line,
                            skip=block.opted_out(words),
                        )
                    )
                elif ASSIGNMENT.match(line) and not line.startswith("#"):
                    found.append(
                        Example(block=block, kind="assign", text=line, skip=block.opted_out())
                    )
        elif block.lang in ("python", "toml"):
            found.append(
                Example(block=block, kind=block.lang, text=block.text, skip=block.opted_out())
            )
    return found


ALL_BLOCKS = [block for page in PAGES for block in blocks_of(page)]
ALL_EXAMPLES = [example for page in PAGES for example in examples_of(page)]
OPTED_OUT = [e for e in ALL_EXAMPLES if e.skip is not None]


# --- running them -------------------------------------------------------------------------------
@dataclass(slots=True)
class Shell:
    """The reader's shell: the folder, the variables set so far, what ran and how long."""

    folder: Path
    variables: dict[str, str] = field(default_factory=dict)
    timings: list[tuple[str, float]] = field(default_factory=list)
    printed: list[str] = field(default_factory=list)  # by the latest sh block's commands
    printing_block: int = 0

    def environment(self) -> dict[str, str]:
        return {**os.environ, **self.variables}

    def bash(self, script: str) -> str:
        done = subprocess.run(
            ["bash", "-c", script],
            cwd=self.folder,
            env=self.environment(),
            capture_output=True,
            text=True,
            check=False,
        )
        assert done.returncode == 0, f"bash failed on {script!r}: {done.stderr.strip()}"
        return done.stdout

    def assign(self, line: str) -> None:
        match = ASSIGNMENT.match(line)
        assert match is not None
        self.variables[match["name"]] = self.bash(f"printf %s {match['value']}")

    def expand(self, words: str) -> list[str]:
        """``words`` as bash passes them to a program: variables and globs expanded."""
        if not words.strip():
            return []
        return self.bash(f"printf '%s\\0' {words}").split("\0")[:-1]


def declared_outputs(argv: list[str]) -> list[str]:
    """The output locations a command line names (not standard output), by its parser."""
    from robosurvey.cli import outputs

    try:
        args = build_parser().parse_args(argv)
    except (argparse.ArgumentError, SystemExit):
        return []  # main() reports it
    found = []
    for item in getattr(args, outputs._OUTPUTS_KEY, ()) or ():
        value = getattr(args, item.dest, None)
        if value is not None and str(value) != "-":
            found.append(str(value))
    return found


def jq_values(document: Any, path: str) -> list[Any]:
    """The values a jq path of ``.key`` and ``[]`` steps leads to in ``document``."""
    assert re.fullmatch(r"(\.\w+|\[\])+", path), f"not a jq path this test follows: {path}"
    values = [document]
    for step in re.findall(r"\.\w+|\[\]", path):
        if step == "[]":
            values = [item for value in values for item in value]
        else:
            values = [value[step[1:]] for value in values]
    return values


def run_command(shell: Shell, example: Example, capsys: pytest.CaptureFixture[str]) -> None:
    command, consumer = split_pipe(example.text)
    program, _, rest = command.partition(" ")
    if program == "$R":
        assert "R" in shell.variables, f"{example.name}: $R is used before it is set"
        robosurvey = shell.folder / shell.variables["R"]
        assert robosurvey.name == "robosurvey" and os.access(robosurvey, os.X_OK), (
            f"{example.name}: $R is {shell.variables['R']}, not an executable robosurvey"
        )
    argv = shell.expand(rest)
    outputs = declared_outputs(argv)
    capsys.readouterr()
    started = time.perf_counter()
    status = main(argv)
    shell.timings.append((example.name, time.perf_counter() - started))
    out, err = capsys.readouterr()
    if shell.printing_block != example.block.line:
        shell.printing_block, shell.printed = example.block.line, []
    shell.printed += (out + err).splitlines()
    assert status == 0, f"{example.name}: exit status {status}\n{err.strip()}"
    missing = [name for name in outputs if not (shell.folder / name).exists()]
    assert not missing, f"{example.name}: wrote no {', '.join(missing)}"
    if consumer is not None:
        tool = shlex.split(consumer, comments=True)
        assert tool[0] == "jq" and len(tool) == 2, (
            f"{example.name}: the test follows only `| jq PATH`, not `| {consumer}`"
        )
        values = jq_values(json.loads(out), tool[1])
        assert values, f"{example.name}: {tool[1]} leads to nothing in the JSON printed"


def squeezed(line: str) -> str:
    return " ".join(line.split())


def check_output(shell: Shell, example: Example) -> None:
    """Each line of an output block is a line printed by the sh block before it, in order."""
    printed = iter(squeezed(line) for line in shell.printed)
    for line in filter(None, map(squeezed, example.text.splitlines())):
        assert line in printed, (
            f"{example.name}: not printed (in this order): {line!r}; printed:\n"
            + "\n".join(shell.printed)
        )


def run_python(shell: Shell, example: Example) -> None:
    started = time.perf_counter()
    if 'if __name__ == "__main__":' in example.text:
        script = shell.folder / f"example_{example.block.line}.py"
        script.write_text(example.text + "\n", encoding="utf-8")
        done = subprocess.run(
            [sys.executable, script.name],
            cwd=shell.folder,
            capture_output=True,
            text=True,
            check=False,
        )
        assert done.returncode == 0, f"{example.name}:\n{done.stderr.strip()}"
    else:
        code = compile(example.text, example.block.where, "exec")
        exec(code, {"__name__": "__docs__"})
    shell.timings.append((example.name, time.perf_counter() - started))


def run_toml(shell: Shell, example: Example) -> None:
    path = shell.folder / f"example_{example.block.line}.toml"
    path.write_text(example.text + "\n", encoding="utf-8")
    if "campaign" in tomllib.loads(example.text):
        load_campaign(path)
    else:
        load_robot(path)


def robot_block() -> str:
    """The README's robot TOML: the user's ``robot.toml`` in every page's folder."""
    (block,) = [b for b in blocks_of(ROOT / "README.md") if b.lang == "toml"]
    return block.text


def reader_folder(tmp_path: Path) -> Path:
    """A folder that looks like the repository root, with the files a user brings."""
    (tmp_path / ".venv").symlink_to(sys.prefix, target_is_directory=True)
    (tmp_path / "src").symlink_to(ROOT / "src", target_is_directory=True)
    for source in INPUTS.iterdir():
        if source.name == "README.md":
            continue
        shutil.copy(source, tmp_path / source.name)
    (tmp_path / "robot.toml").write_text(robot_block() + "\n", encoding="utf-8")
    return tmp_path


TIMINGS: list[tuple[str, float]] = []


@pytest.mark.parametrize(
    "page",
    [p for p in PAGES if any(e.skip is None for e in examples_of(p))],
    ids=lambda p: p.name,
)
def test_the_examples_of_a_page_run(page, tmp_path, monkeypatch, capsys):
    folder = reader_folder(tmp_path)
    monkeypatch.chdir(folder)
    shell = Shell(folder)
    try:
        for example in examples_of(page):
            if example.skip is not None:
                continue
            if example.kind == "assign":
                shell.assign(example.text)
            elif example.kind == "command":
                run_command(shell, example, capsys)
            elif example.kind == "python":
                run_python(shell, example)
            elif example.kind == "output":
                check_output(shell, example)
            else:
                run_toml(shell, example)
    finally:
        TIMINGS.extend(shell.timings)


@pytest.mark.parametrize("example", OPTED_OUT, ids=lambda e: f"{e.name} [{e.skip}]")
def test_opt_outs_are_listed(example):
    """An example not run says why, and an opted-out command still parses (its options
    exist); the terminal summary lists every one."""
    assert example.skip and len(example.skip) > 5
    if example.kind == "command":
        words = shlex.split(split_pipe(example.text)[0], comments=True)[1:]
        with contextlib.redirect_stderr(sys.stdout):
            build_parser().parse_args(words)


def test_unmarked_blocks_hold_no_commands():
    commands = [
        f"{b.where}: {line}"
        for b in ALL_BLOCKS
        if b.lang not in RUN_LANGUAGES
        for line in b.text.splitlines()
        if COMMAND.match(line.strip())
    ]
    assert not commands, "commands outside ```sh blocks: " + "; ".join(commands)


def test_opt_out_comments_are_read():
    text = '<!-- not run: needs a robot -->\n<!-- not run "report": 340 s -->\n```sh\n$R x\n```'
    page = ROOT / "tests" / "_docs_probe.md"
    try:
        page.write_text(text, encoding="utf-8")
        (block,) = blocks_of(page)
    finally:
        page.unlink()
    assert block.opt_outs == ((None, "needs a robot"), ("report", "340 s"))
    assert block.opted_out("report --out r") == "needs a robot"
    # a words opt-out alone skips the commands it names and runs the others
    text = '<!-- not run "report": 340 s -->\n```sh\n$R report --out r\n$R plan --out p\n```'
    try:
        page.write_text(text, encoding="utf-8")
        examples = examples_of(page)
    finally:
        page.unlink()
    assert [(e.kind, e.text, e.skip) for e in examples] == [
        ("command", "$R report --out r", "340 s"),
        ("command", "$R plan --out p", None),
    ]
    assert examples[0].block.opted_out() is None  # the block as a whole runs


def test_the_runner_reads_shell_lines_as_bash_does(tmp_path):
    assert list(logical_lines("a \\\n  b\n\nc")) == ["a    b", "c"]
    assert split_pipe("$R x --json - | jq '.a[] | .b'") == ("$R x --json -", "jq '.a[] | .b'")
    assert split_pipe("$R x '|' y   # a | b") == ("$R x '|' y   # a | b", None)
    assert command_words("$R plan --out p.csv   # a comment") == "plan --out p.csv"
    shell = Shell(tmp_path)
    (tmp_path / "b_2.csv").touch()
    (tmp_path / "b_1.csv").touch()
    shell.assign("D=$(printf %s ab)")
    assert shell.expand("--x $D/*.csv 'q r' b_*.csv   # c") == [
        "--x",
        "ab/*.csv",
        "q r",
        "b_1.csv",
        "b_2.csv",
    ]
    doc = {"planners": [{"e": 1.5}, {"e": 2.5}]}
    assert jq_values(doc, ".planners[].e") == [1.5, 2.5]
    assert jq_values({"planners": []}, ".planners[].e") == []
    with pytest.raises(KeyError):
        jq_values(doc, ".planners[].f")


def test_an_output_block_must_match_what_was_printed(tmp_path):
    block = Block(page="probe.md", line=3, lang="text", text="", opt_outs=(), is_output=True)
    shell = Shell(tmp_path, printed=["E_max 0.513  cm", "eq. 17 0.256 cm"])
    check_output(shell, Example(block=block, kind="output", text="E_max 0.513 cm", skip=None))
    for stale in ("E_max 0.514 cm", "eq. 17 0.256 cm\nE_max 0.513 cm"):
        with pytest.raises(AssertionError, match="not printed"):
            check_output(shell, Example(block=block, kind="output", text=stale, skip=None))


def test_a_failing_command_fails_the_page(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    block = Block(page="probe.md", line=1, lang="sh", text="", opt_outs=())
    shell = Shell(tmp_path)
    bad = Example(block=block, kind="command", text="robosurvey survey --rows 0", skip=None)
    with pytest.raises(AssertionError, match="exit status 2"):
        run_command(shell, bad, capsys)
    unwritten = Example(
        block=block, kind="command", text="robosurvey odometry bound --json -", skip=None
    )
    run_command(shell, unwritten, capsys)  # standard output is not a file to look for
    assert declared_outputs(["odometry", "bound", "--json", "-"]) == []
    assert declared_outputs(["odometry", "bound", "--json", "b.json"]) == ["b.json"]
    # a command that exits 0 but writes no file it names fails the page
    monkeypatch.setattr(sys.modules[__name__], "main", lambda argv: 0)
    named = Example(
        block=block, kind="command", text="robosurvey odometry bound --json b.json", skip=None
    )
    with pytest.raises(AssertionError, match=r"wrote no b\.json"):
        run_command(shell, named, capsys)


# --- references -------------------------------------------------------------------------------
def prose_of(path: Path) -> str:
    """A page without its fenced blocks (commands in blocks are checked by running them)."""
    kept, inside = [], False
    for line in path.read_text(encoding="utf-8").splitlines():
        if FENCE.match(line):
            inside = not inside
            continue
        if not inside:
            kept.append(line)
    return "\n".join(kept)


def code_spans(text: str) -> list[str]:
    return re.findall(r"`([^`\n]+)`", text)


def _path_bases() -> list[Path]:
    package = ROOT / "src" / "robosurvey"
    return [ROOT, ROOT / "src", package, *sorted(p for p in package.rglob("*") if p.is_dir())]


PATH_BASES = _path_bases()
TOP_FOLDERS = {p.name for p in ROOT.iterdir() if p.is_dir()} | {"robosurvey"}
PACKAGES = {p.name for base in PATH_BASES[2:] for p in base.iterdir() if p.is_dir()}
PATH_LIKE = re.compile(r"[\w.-]+(/[\w.*-]*)+")


def named_paths(text: str) -> list[str]:
    """Paths a page names: a code span's first word made of path characters whose first
    folder is one of the repository's (``docs/``, ``benchmarks/``, ``src/``), or a module
    named by its package folder (``coverage/strips.py``). Other paths (``report/index.html``,
    ``sweep/results``) are what commands write, not what ships."""
    found = []
    for span in code_spans(text):
        word = span.split()[0]
        first = word.split("/")[0]
        if PATH_LIKE.fullmatch(word) and (
            first in TOP_FOLDERS or (first in PACKAGES and word.endswith(".py"))
        ):
            found.append(word)
    return found


def path_exists(word: str, page: Path) -> bool:
    for base in [page.parent, *PATH_BASES]:
        if any(base.glob(word.rstrip("/"))) if "*" in word else (base / word).exists():
            return True
    return False


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_links_and_named_paths_exist(page):
    text = page.read_text(encoding="utf-8")
    links = [
        target.split("#")[0]
        for target in re.findall(r"\]\(([^)\s]+)\)", text)
        if not re.match(r"[a-z]+:", target) and not target.startswith("#")
    ]
    broken = [t for t in links if t and not (page.parent / t).exists()]
    broken += [w for w in named_paths(prose_of(page)) if not path_exists(w, page)]
    assert not broken, f"{page.name}: no such file: {', '.join(broken)}"


def resolves(dotted: str) -> bool:
    """Whether ``robosurvey.a.b.c`` names a module or an attribute of one."""
    parts = dotted.split(".")
    for cut in range(len(parts), 0, -1):
        try:
            target: Any = importlib.import_module(".".join(parts[:cut]))
        except ImportError:
            continue
        for name in parts[cut:]:
            if not hasattr(target, name):
                return False
            target = getattr(target, name)
        return True
    return False


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_named_modules_and_attributes_exist(page):
    names = {
        match
        for span in code_spans(prose_of(page))
        for match in re.findall(r"\brobosurvey(?:\.\w+)+", span)
    }
    missing = sorted(n for n in names if not resolves(n))
    assert not missing, f"{page.name}: no such module or attribute: {', '.join(missing)}"


def command_options() -> dict[tuple[str, ...], set[str]]:
    """Every command path (``("odometry", "run")``) with its options, from the parser."""
    table: dict[tuple[str, ...], set[str]] = {}

    def walk(parser: argparse.ArgumentParser, path: tuple[str, ...]) -> None:
        options = {s for a in parser._actions for s in a.option_strings}
        table[path] = options
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                for name, sub in action.choices.items():
                    walk(sub, (*path, name))

    walk(build_parser(), ())
    return table


OPTIONS = command_options()
EVERY_OPTION = set().union(*OPTIONS.values())


def unknown_options(span: str) -> list[str]:
    """The ``--options`` of a code span that robosurvey has not (for its command, when the
    span starts with ``robosurvey COMMAND``)."""
    words = span.split()
    given = [w.split("=")[0] for w in words if re.fullmatch(r"--[a-z][\w-]*(=.*)?", w)]
    if words and words[0] == "robosurvey":
        path: tuple[str, ...] = ()
        for word in words[1:]:
            if (*path, word) not in OPTIONS:
                break
            path = (*path, word)
        return [o for o in given if o not in OPTIONS[path]]
    return [o for o in given if o not in EVERY_OPTION]


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_options_named_in_the_text_exist(page):
    unknown = [
        f"`{span}`: {option}"
        for span in code_spans(prose_of(page))
        for option in unknown_options(span)
    ]
    assert not unknown, f"{page.name}: no such option: " + "; ".join(unknown)


def test_the_reference_checks_can_fail():
    assert unknown_options("robosurvey odometry run LOG --out x --frobnicate") == ["--frobnicate"]
    assert unknown_options("robosurvey survey --pieces 4") == ["--pieces"]
    assert unknown_options("--pieces breaks") == []
    assert not resolves("robosurvey.io.logs.no_such_thing")
    assert resolves("robosurvey.io.logs.LogReader")
    assert named_paths("see `docs/nowhere.md` and `sweep/results` and `deg/s`") == [
        "docs/nowhere.md"
    ]
    assert not path_exists("docs/nowhere.md", ROOT / "README.md")
    assert path_exists("coverage/strips.py", ROOT / "docs" / "surveying.md")
