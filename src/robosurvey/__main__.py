"""``python -m robosurvey`` runs the command line."""

from robosurvey._entry import run

run()
