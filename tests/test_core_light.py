import subprocess
import sys


def test_core_packages_do_not_import_matplotlib():
    code = (
        "import sys, robosurvey.coverage.survey, robosurvey.coverage.planners, robosurvey.robot;"
        "import robosurvey.coverage.field, robosurvey.io.fields;"
        "import robosurvey.odometry;"
        "print('matplotlib' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_the_command_line_imports_no_progress_bar_until_one_is_shown():
    # tqdm's import (with importlib.metadata) is 0.09 s of every command's start
    code = "import sys, robosurvey.cli; print(sorted(m for m in sys.modules if 'tqdm' in m))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
