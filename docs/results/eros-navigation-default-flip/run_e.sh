#!/bin/bash
# (e) the default at i0 = 90 seed 2 and 120 seed 1, 14 days navigation only (re-runs of session 11's option runs on the default's code)
cd /work/wt/issue-13
for c in "90 2" "120 1"; do
  set -- $c
  uptime > results/s13/e_i$1_s$2.load
  nice -n 10 /usr/bin/time -v .venv/bin/proxops run eros-navigation --inclination $1 --days 14 --seed $2 --out results/s13/e-default-s$2-i$1 --overwrite > results/s13/e_i$1_s$2.out 2> results/s13/e_i$1_s$2.time
  uptime >> results/s13/e_i$1_s$2.load
done
