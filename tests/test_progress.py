import subprocess
import sys

import pytest

# each: the call without its bar, then with it; a hidden bar must make no tqdm at all, whose
# first bar (even a disabled one) makes a multiprocessing lock that a campaign's worker
# stopped by Ctrl-C leaves behind as a leaked semaphore (a warning on stderr)
CALLS = {
    "mission": (
        "from robosurvey.coverage.grid import Grid\n"
        "from robosurvey.mission import run_mission\n"
        "from robosurvey.robot import PAPER_ROBOT\n"
        "grid = Grid(rows=3, cols=4, cell_size=0.3)\n"
        "def call(shown):\n"
        "    run_mission(grid, PAPER_ROBOT, planner='lawnmower', objects=2, curve_objects=5,"
        " progress=shown)\n"
    ),
    "umbmark": (
        "from robosurvey.odometry.simulator import RobotErrors\n"
        "from robosurvey.odometry.umbmark import calibrate_simulated\n"
        "from robosurvey.robot import PAPER_ROBOT\n"
        "def call(shown):\n"
        "    calibrate_simulated(PAPER_ROBOT, errors=RobotErrors(), side=1.0, runs=1,"
        " progress=shown)\n"
    ),
    "montecarlo": (
        "from robosurvey.coverage.grid import Grid, Target\n"
        "from robosurvey.coverage.montecarlo import simulate_detections\n"
        "from robosurvey.coverage.planners import plan\n"
        "grid = Grid(rows=3, cols=4, cell_size=0.3)\n"
        "def call(shown):\n"
        "    simulate_detections(plan('lawnmower', grid), grid, Target(dx=0.1, dy=0.1),"
        " trials=10, progress=shown)\n"
    ),
}


@pytest.mark.parametrize("name", sorted(CALLS))
def test_a_hidden_progress_bar_makes_no_tqdm_and_no_lock(name):
    code = (
        CALLS[name] + "import sys\n"
        "call(False)\n"
        "print('tqdm' in sys.modules)\n"
        "call(True)\n"
        "from tqdm import tqdm\n"
        "print(hasattr(tqdm, '_lock'))\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["False", "True"]
