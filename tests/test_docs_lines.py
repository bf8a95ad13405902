"""The README and docs/ read in a terminal or a diff: no line over 100 characters (the code's
limit too), except the rows of Markdown tables, which cannot be wrapped."""

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
WIDTH = 100


def long_lines(text: str) -> list[tuple[int, int]]:
    """(line number, length) of every line over WIDTH that is not a table row."""
    return [
        (number, len(line))
        for number, line in enumerate(text.splitlines(), 1)
        if len(line) > WIDTH and not line.lstrip().startswith("|")
    ]


@pytest.mark.parametrize("path", DOCS, ids=lambda p: p.name)
def test_no_line_is_over_100_characters(path):
    found = long_lines(path.read_text(encoding="utf-8"))
    assert not found, ", ".join(f"{path.name}:{n}: {k} characters" for n, k in found)


def test_the_rule_finds_long_prose_and_code_but_not_table_rows():
    text = "\n".join(["x" * 100, "y " * 51, "| " + "z" * 120 + " |", "    $R run " + "-" * 95])
    assert long_lines(text) == [(2, 102), (4, 106)]
    assert len(DOCS) > 5
