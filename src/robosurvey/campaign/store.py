"""The results folder of a campaign: a Parquet dataset written in batches as cases finish.

Layout::

    DIR/campaign.json        which campaign this is (name, study, axes), its format
    DIR/campaign.toml        the campaign file of the latest run, as given
    DIR/results/part-*.parquet   one row per case, each file written whole (temporary
                             file, then a rename), so a crash never leaves half a file
    DIR/.lock                held while a run writes (a second run into DIR is refused)

A folder holds one campaign, known by its name and study: running it again adds the cases it
lacks (a grown axis, another version) and skips the stored ones; another campaign is
refused before anything in the folder changes. Any Parquet reader (pandas, DuckDB, polars,
pyarrow) reads ``DIR/results`` as one table.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import time
import uuid
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any, Final

import pyarrow as pa
import pyarrow.dataset as ds
import pyarrow.parquet as pq

from robosurvey import __version__
from robosurvey.campaign.parameters import ColumnType
from robosurvey.campaign.spec import Campaign
from robosurvey.campaign.studies import Study
from robosurvey.errors import InputError, RobosurveyError
from robosurvey.io.atomic import atomic_open, write_text_atomic

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "FORMAT",
    "MANIFEST",
    "RESULTS",
    "ResultWriter",
    "StoreError",
    "check_folder",
    "open_store",
    "read_manifest",
    "read_results",
    "result_files",
    "results_schema",
]

FORMAT: Final = 1
"""Version of the folder layout and of the columns every study has."""
MANIFEST: Final = "campaign.json"
SOURCE: Final = "campaign.toml"
RESULTS: Final = "results"
LOCK: Final = ".lock"

_ARROW: Final[dict[ColumnType, pa.DataType]] = {
    "int": pa.int64(),
    "float": pa.float64(),
    "str": pa.string(),
}
_RUN_COLUMNS: Final = (
    ("seconds", pa.float64()),
    ("worker", pa.string()),
    ("robosurvey_version", pa.string()),
    ("numpy_version", pa.string()),
    ("python_version", pa.string()),
)


class StoreError(InputError):
    """The results folder cannot hold this campaign (another one, not a folder, in use)."""


def results_schema(study: Study) -> pa.Schema:
    """The columns of a study's results: ``key``, every parameter, ``seed``, ``status``,
    ``error``, every measured figure, then how and where the case ran."""
    columns = [("key", pa.string())]
    columns += [(p.name, _ARROW[p.column]) for p in study.parameters]
    columns += [("seed", pa.int64()), ("status", pa.string()), ("error", pa.string())]
    columns += [(name, _ARROW[kind]) for name, kind in study.metrics.items()]
    columns += list(_RUN_COLUMNS)
    return pa.schema(columns)


def read_manifest(folder: Path) -> dict[str, Any] | None:
    """The manifest of the campaign stored in ``folder``, or None when it has none."""
    path = folder / MANIFEST
    if not path.exists():
        return None
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise StoreError(f"{path} is not a campaign manifest: {err}") from err
    if not isinstance(doc, dict) or not {"name", "study", "format"} <= set(doc):
        raise StoreError(f"{path} is not a campaign manifest (name, study, format)")
    return doc


def check_folder(folder: Path, campaign: Campaign) -> None:
    """Refuse ``folder`` unless it is new, empty, or holds this campaign; change nothing.

    Raises
    ------
    StoreError
        It is ``-``, a file, it holds another campaign (another name or study), or it is not empty
        and holds no campaign, or its parent cannot be written.
    """
    if str(folder) == "-":  # it made a folder named '-'
        raise StoreError("--out -: a campaign's results are a folder, not standard output")
    if folder.exists() and not folder.is_dir():
        raise StoreError(f"--out {folder} is a file, not a folder")
    if not folder.exists():
        parent = next(p for p in folder.absolute().parents if p.exists())
        if not parent.is_dir() or not os.access(parent, os.W_OK | os.X_OK):
            raise StoreError(f"cannot create {folder}: {parent} is not a writable folder")
        return
    manifest = read_manifest(folder)
    if manifest is None:
        if any(folder.iterdir()):
            raise StoreError(
                f"{folder} is not empty and holds no campaign: give a new or empty folder"
            )
        return
    if (manifest["name"], manifest["study"]) != (campaign.name, campaign.study.name):
        raise StoreError(
            f"{folder} holds campaign {manifest['name']!r} (study {manifest['study']}), not "
            f"{campaign.name!r} (study {campaign.study.name}): give another --out"
        )
    if manifest["format"] != FORMAT:
        raise StoreError(
            f"{folder} was written in campaign format {manifest['format']}, this robosurvey "
            f"writes format {FORMAT}: give another --out"
        )
    if not os.access(folder, os.W_OK | os.X_OK):
        raise StoreError(f"{folder} is not writable")


def result_files(folder: Path) -> list[Path]:
    """The finished Parquet files of a results folder, oldest first."""
    return sorted((folder / RESULTS).glob("part-*.parquet"))


def read_results(folder: str | Path) -> pd.DataFrame:
    """Every stored row of the campaign in ``folder`` as a pandas DataFrame, sorted by key.

    Files written by other versions may lack columns added since; those are null there.

    Raises
    ------
    StoreError
        ``folder`` holds no campaign, or a results file cannot be read.
    """
    import pandas as pd

    folder = Path(folder)
    if not folder.is_dir() or read_manifest(folder) is None:
        raise StoreError(f"{folder} holds no campaign (no {MANIFEST})")
    files = result_files(folder)
    try:
        schemas = [pq.read_schema(path) for path in files]
        if not files:
            return pd.DataFrame({"key": pd.Series(dtype=str), "status": pd.Series(dtype=str)})
        dataset = ds.dataset(files, schema=pa.unify_schemas(schemas), format="parquet")
        table = dataset.to_table()
    except (OSError, pa.ArrowException) as err:
        raise StoreError(f"cannot read the results in {folder / RESULTS}: {err}") from err
    frame: pd.DataFrame = table.to_pandas().sort_values("key", ignore_index=True)
    return frame


class ResultWriter:
    """Appends result rows to a campaign folder, one Parquet file per batch.

    Made by :func:`open_store`, which holds the folder's lock while it is open.
    """

    def __init__(self, folder: Path, campaign: Campaign) -> None:
        self.folder = folder
        self.campaign = campaign
        self.schema = results_schema(campaign.study)
        self._run = time.strftime("%Y%m%dT%H%M%S") + f"-{uuid.uuid4().hex[:8]}"
        self._batches = 0

    def stored(self) -> dict[str, str]:
        """``key -> status`` of every stored row (of any version)."""
        out: dict[str, str] = {}
        for path in result_files(self.folder):
            try:
                table = pq.read_table(path, columns=["key", "status"])
            except (OSError, pa.ArrowException) as err:
                raise StoreError(f"cannot read stored results {path}: {err}") from err
            out.update(zip(table["key"].to_pylist(), table["status"].to_pylist(), strict=True))
        return out

    def write(self, rows: Sequence[Mapping[str, Any]]) -> Path | None:
        """Write ``rows`` as one new Parquet file (atomically); None when there are none."""
        if not rows:
            return None
        table = pa.Table.from_pylist(list(rows), schema=self.schema)
        self._batches += 1
        path = self.folder / RESULTS / f"part-{self._run}-{self._batches:05d}.parquet"
        try:
            with atomic_open(path, "wb") as handle:
                pq.write_table(table, handle, compression="zstd")
        except OSError as err:
            raise RobosurveyError(
                f"cannot write results to {path.parent}: {err.strerror or err}"
            ) from err
        return path


def _lock(folder: Path) -> IO[str]:
    handle = (folder / LOCK).open("a")
    try:
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        handle.close()
        raise StoreError(f"another run is writing to {folder}; wait for it to end") from None
    return handle


@contextlib.contextmanager
def open_store(folder: Path, campaign: Campaign) -> Iterator[ResultWriter]:
    """Create or reopen ``folder`` for ``campaign`` (after :func:`check_folder`), lock it, and
    record the campaign; yield the writer."""
    check_folder(folder, campaign)
    try:
        (folder / RESULTS).mkdir(parents=True, exist_ok=True)
        lock = _lock(folder)
    except OSError as err:
        raise StoreError(f"cannot create {folder}: {err.strerror}") from err
    try:
        manifest = {
            "format": FORMAT,
            "name": campaign.name,
            "study": campaign.study.name,
            "axes": [
                [name, [campaign.study.parameter(name).column_value(v) for v in values]]
                for name, values in campaign.axes
            ],
            "written_by": __version__,
        }
        try:
            write_text_atomic(folder / MANIFEST, json.dumps(manifest, indent=2) + "\n")
            write_text_atomic(folder / SOURCE, campaign.source)
        except OSError as err:
            raise StoreError(f"cannot write to {folder}: {err.strerror or err}") from err
        yield ResultWriter(folder, campaign)
    finally:
        lock.close()
