"""``python -m robosurvey`` runs the command line."""

from robosurvey.cli import run

run()
