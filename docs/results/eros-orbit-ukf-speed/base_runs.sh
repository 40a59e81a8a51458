#!/bin/bash
# baseline 1-day runs on the code at the session's start (archived copy of src at HEAD)
cd /work/wt/issue-13
export PYTHONPATH=results/s12/base/src
uptime
nice -n 10 /usr/bin/time -v .venv/bin/python -m proxops run eros-navigation --config results/s12/n6-1d.toml --out results/s12/before-n6 --quiet 2> results/s12/before-n6.time
uptime
nice -n 10 /usr/bin/time -v .venv/bin/python -m proxops run eros-navigation --days 1 --out results/s12/before-def --quiet 2> results/s12/before-def.time
uptime
