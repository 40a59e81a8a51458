#!/bin/bash
# (a') the session-10 explicit-option config on the same snapshot, after run (a)
cd /work/wt/issue-13
while [ ! -s results/s13/a_default.load ] || [ $(wc -l < results/s13/a_default.load) -lt 2 ]; do sleep 10; done
export PYTHONPATH=/work/wt/issue-13/results/s13/snap/src
uptime > results/s13/a_explicit.load
nice -n 10 /usr/bin/time -v .venv/bin/python -m proxops run eros-navigation --config docs/results/eros-navigation-orbit-degree/n6-s1-i90/config.toml --out results/s13/a-explicit-s1-i90 --overwrite > results/s13/a_explicit.out 2> results/s13/a_explicit.time
uptime >> results/s13/a_explicit.load
