"""``python -m runner`` does what ``manip-run`` does."""

from runner.app import main

main()
