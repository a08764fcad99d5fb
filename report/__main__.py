"""`python -m report ...` is `python -m solver reproduce ...`: the same interrupts (one line, exit
130 / 143, no process left behind) and the same end (multiprocessing's resource tracker stopped)."""
import sys

from solver.__main__ import main
from solver._interrupt import end_tracker

code = main(["reproduce", *sys.argv[1:]])
end_tracker()
sys.exit(code)
