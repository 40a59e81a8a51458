#!/bin/bash
# (d) the MPC loop on the default, 14 days, i0 = 90, seed 0 (session 11's run of the options)
cd /work/wt/issue-13
uptime > results/s13/d_mpc14.load
nice -n 10 /usr/bin/time -v .venv/bin/proxops run eros --navigation ukf --days 14 --inclination 90 --seed 0 --out results/s13/d-mpc-ukf-14d --overwrite --quiet > results/s13/d_mpc14.out 2> results/s13/d_mpc14.time
uptime >> results/s13/d_mpc14.load
