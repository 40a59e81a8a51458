#!/bin/bash
# (a) the new default, 14 days, i0 = 90, seed 1, on a snapshot of the branch's src
cd /work/wt/issue-13
export PYTHONPATH=/work/wt/issue-13/results/s13/snap/src
uptime > results/s13/a_default.load
nice -n 10 /usr/bin/time -v .venv/bin/python -m proxops run eros-navigation --inclination 90 --days 14 --seed 1 --out results/s13/a-default-s1-i90 --overwrite > results/s13/a_default.out 2> results/s13/a_default.time
uptime >> results/s13/a_default.load
