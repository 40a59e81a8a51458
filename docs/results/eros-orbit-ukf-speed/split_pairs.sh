#!/bin/bash
# the step's split by stage, the session's starting code and the new code back to back (degree 6 + RK4)
cd /work/wt/issue-13
for i in 1 2; do
PYTHONPATH=results/s12/base/src nice -n 10 .venv/bin/python results/s12/split.py 6 rk4 400
nice -n 10 .venv/bin/python results/s12/split.py 6 rk4 400
done
