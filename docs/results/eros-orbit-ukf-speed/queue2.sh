#!/bin/bash
# after the 14-day run: open-loop 1-day pair (base / new) and the base code with the initial error moved by 1e-12 m
cd /work/wt/issue-13
while pgrep -f "results/s12/after_runs.sh" > /dev/null; do sleep 10; done
uptime
PYTHONPATH=results/s12/base/src nice -n 10 /usr/bin/time -v .venv/bin/python -m proxops run eros-navigation --config results/s12/n6-1d-open.toml --out results/s12/before-open --quiet 2> results/s12/before-open.time
uptime
nice -n 10 /usr/bin/time -v .venv/bin/proxops run eros-navigation --config results/s12/n6-1d-open.toml --out results/s12/after-open --quiet 2> results/s12/after-open.time
uptime
PYTHONPATH=results/s12/base/src nice -n 10 /usr/bin/time -v .venv/bin/python -m proxops run eros-navigation --config results/s12/n6-1d-pert.toml --out results/s12/before-pert --quiet 2> results/s12/before-pert.time
uptime
date
