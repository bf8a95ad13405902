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
