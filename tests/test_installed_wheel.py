"""The package as a user installs it: a wheel built from this checkout, installed into a fresh
virtual environment, run from a folder outside the repository on the data it ships."""

import json
import os
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def run(*argv: str | Path, cwd: Path, env: dict[str, str] | None = None) -> str:
    done = subprocess.run(
        [str(a) for a in argv],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    return done.stdout


@pytest.fixture(scope="module")
def installed(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[str, str]]:
    """A venv holding only the wheel; the dependencies come from the test environment's
    site-packages through a .pth line, so nothing is downloaded."""
    work = tmp_path_factory.mktemp("wheel")
    run(sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
        "-w", work / "dist", ROOT, cwd=work)  # fmt: skip
    (wheel,) = (work / "dist").glob("robosurvey-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    assert any(n.endswith("LICENSE") for n in names)
    assert any(n.startswith("robosurvey/data/optiodom/square-230620202317/") for n in names)
    assert not any(n.startswith(("tests/", "src/")) for n in names)
    venv = work / "venv"
    run(sys.executable, "-m", "venv", "--without-pip", venv, cwd=work)
    python = venv / "bin" / "python"
    site = run(python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])", cwd=work)
    (Path(site.strip()) / "deps.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    run(sys.executable, "-m", "pip", "--python", python, "install", "--no-deps", "--no-index",
        "-q", wheel, cwd=work)  # fmt: skip
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["PATH"] = f"{venv / 'bin'}{os.pathsep}{env.get('PATH', '')}"
    return venv, env


def test_the_installed_package_runs_on_the_data_it_ships(installed, tmp_path):
    venv, env = installed
    where = run(
        venv / "bin" / "python",
        "-c",
        "import robosurvey, robosurvey.data as d; print(robosurvey.__file__); "
        "print(len(d.OPTIODOM_SETS)); print(d.optiodom_runs('square-230620202317')[0])",
        cwd=tmp_path,
        env=env,
    ).split()
    assert where[0].startswith(str(venv)) and where[1] == "8"
    assert where[2].startswith(str(venv))
    runs = sorted(Path(where[2]).parent.glob("*_run-*.csv"))
    doc = json.loads(
        run(
            venv / "bin" / "robosurvey",
            "umbmark",
            "calibrate",
            "--runs",
            *runs,
            "--format",
            "optiodom",
            "--json",
            "-",
            cwd=tmp_path,
            env=env,
        )
    )
    assert len(doc["runs"]) == 10
    assert doc["after"]["emax_syst_m"] < doc["before"]["emax_syst_m"]


def test_the_installed_package_plans_on_the_example_field_it_ships(installed, tmp_path):
    venv, env = installed
    fields = run(
        venv / "bin" / "python", "-c", "import robosurvey.data as d; print(d.FIELDS_DIR)",
        cwd=tmp_path, env=env,
    ).strip()  # fmt: skip
    assert fields.startswith(str(venv))
    out = tmp_path / "path.geojson"
    run(
        venv / "bin" / "robosurvey", "plan",
        "--area", f"{fields}/l-field.geojson", "--obstacles", f"{fields}/l-field-pond.geojson",
        "--prior", f"{fields}/l-field-prior.geojson", "--cell", "5m", "--grid-angle", "auto",
        "--planner", "lawnmower", "--out", out,
        cwd=tmp_path, env=env,
    )  # fmt: skip
    doc = json.loads(out.read_text())
    lon, lat = doc["features"][0]["geometry"]["coordinates"][0]
    assert -8.621 < lon < -8.619 and 41.249 < lat < 41.251  # written back in lon/lat
