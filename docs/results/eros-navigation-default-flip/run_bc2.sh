#!/bin/bash
# (b) bench eros again (the SH baseline interpreted), (c) 1-day run eros --navigation ukf at the
# default and with the thesis file, on the worktree (code of the next commit)
cd /work/wt/issue-13
uptime > results/s13/b_bench2.load
nice -n 10 /usr/bin/time -v .venv/bin/proxops bench eros --json --output results/s13/bench2.json > results/s13/bench2.out 2> results/s13/bench2.time
uptime >> results/s13/b_bench2.load
for what in default thesis; do
  extra=""; [ $what = thesis ] && extra="--config examples/eros_thesis_navigation_mpc.toml"
  uptime > results/s13/c_$what.load
  nice -n 10 /usr/bin/time -v .venv/bin/proxops run eros --navigation ukf --days 1 --inclination 90 --seed 0 $extra --out results/s13/c-$what-1d --overwrite > results/s13/c_$what.out 2> results/s13/c_$what.time
  uptime >> results/s13/c_$what.load
done
