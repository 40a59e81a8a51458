#!/bin/bash
# proxops bench eros alternating: the session's starting code (archived src copy) and the new code
cd /work/wt/issue-13
for i in 1 2 3; do
  uptime
  PYTHONPATH=results/s12/base/src nice -n 10 /usr/bin/time -f "%U %S %e" .venv/bin/python -m proxops bench eros --json --output results/s12/bench-base-$i.json > /dev/null 2>> results/s12/bench_pairs.time
  nice -n 10 /usr/bin/time -f "%U %S %e" .venv/bin/proxops bench eros --json --output results/s12/bench-new-$i.json > /dev/null 2>> results/s12/bench_pairs.time
done
uptime
