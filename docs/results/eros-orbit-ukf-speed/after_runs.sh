#!/bin/bash
# the same 1-day runs on the new code (commit in after.commit), then the 14-day 150-deg seed-2 run
cd /work/wt/issue-13
git rev-parse --short HEAD > results/s12/after.commit
uptime
nice -n 10 /usr/bin/time -v .venv/bin/proxops run eros-navigation --config results/s12/n6-1d.toml --out results/s12/after-n6 --quiet 2> results/s12/after-n6.time
uptime
nice -n 10 /usr/bin/time -v .venv/bin/proxops run eros-navigation --days 1 --out results/s12/after-def --quiet 2> results/s12/after-def.time
uptime
date
nice -n 10 /usr/bin/time -v .venv/bin/proxops run eros-navigation --config results/s12/n6-s2-i150.toml --out results/s12/n6-s2-i150 --quiet 2> results/s12/n6-s2-i150.time
date
uptime
