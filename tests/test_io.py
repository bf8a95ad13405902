import pytest

from robosurvey.io.atomic import atomic_open, write_text_atomic
from robosurvey.io.results import dumps


def test_an_interrupted_write_leaves_the_old_file_and_no_temporary(tmp_path):
    target = tmp_path / "results.json"
    write_text_atomic(target, "old")

    def interrupted() -> None:
        with atomic_open(target) as handle:
            handle.write("half of the new")
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        interrupted()
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["results.json"]


def test_json_writes_null_for_undefined_numbers():
    assert (
        dumps({"a": float("nan"), "b": [float("inf"), 1.5]})
        == '{\n "a": null,\n "b": [\n  null,\n  1.5\n ]\n}\n'
    )
