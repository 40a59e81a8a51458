#!/bin/bash
cd /work/wt/issue-13
export PYTHONPATH=results/s12/base/src
uptime
nice -n 10 /usr/bin/time -v .venv/bin/python -m proxops run eros-navigation --days 1 --out results/s12/before-def --quiet 2> results/s12/before-def.time
uptime
