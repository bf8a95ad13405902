"""Run every benchmark script of this folder and print one table (``make bench``).

Run: ``.venv/bin/python benchmarks/_run.py [NAME ...]`` (all scripts when no name is given;
``make bench BENCH="logs odometry"`` passes names). See ``benchmarks/README.md``.
"""

from __future__ import annotations

import importlib.util
import sys
import time
import traceback
from pathlib import Path

from _bench import Row, load, table

HERE = Path(__file__).resolve().parent


def scripts(names: list[str]) -> list[Path]:
    """The benchmark scripts, all or the named ones, in name order."""
    found = sorted(p for p in HERE.glob("*.py") if not p.name.startswith("_"))
    if not names:
        return found
    by_name = {p.stem: p for p in found}
    unknown = [n for n in names if n not in by_name]
    if unknown:
        sys.exit(f"unknown benchmark(s) {', '.join(unknown)}; there are {', '.join(by_name)}")
    return [by_name[n] for n in names]


def rows_of(path: Path) -> list[Row]:
    """Import one script and call its ``rows()``."""
    spec = importlib.util.spec_from_file_location(f"bench_{path.stem}", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    rows: list[Row] = module.rows()
    return rows


def main() -> int:
    started = time.perf_counter()
    print(f"before: {load()}", flush=True)
    every: list[Row] = []
    failed = []
    for path in scripts(sys.argv[1:]):
        start = time.perf_counter()
        try:
            found = rows_of(path)
        except Exception:
            traceback.print_exc()
            failed.append(path.stem)
            continue
        every += found
        print(f"{path.stem}: {len(found)} rows in {time.perf_counter() - start:.0f} s", flush=True)
    print(f"after: {load()}; {time.perf_counter() - started:.0f} s in all\n")
    print(table(every))
    if failed:
        print(f"\nfailed: {', '.join(failed)}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
