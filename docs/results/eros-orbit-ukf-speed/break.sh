#!/bin/bash
# break-on-purpose on a copy of the package (results/s12/break/src); each case restored after
cd /work/wt/issue-13
B=results/s12/break/src/proxops
run() { PYTHONPATH=results/s12/break/src nice -n 10 .venv/bin/python -m pytest -q -p no:cacheprovider tests/test_eros_orbit_process_fused.py 2>&1 | tail -1; }
brk() { # file, python replace old, new
  .venv/bin/python - "$1" "$2" "$3" <<'PY'
import sys
p, a, b = sys.argv[1:]
s = open(p).read(); assert s.count(a) == 1, a; open(p, 'w').write(s.replace(a, b))
PY
}
echo "1 stage-1 shortcut: G's row 1 dropped"; brk $B/estimation/eros_orbit_process.py "for i in range(3):
                acc = 0.0" "for i in range(2):
                acc = 0.0"; run; cp /tmp/eop.orig $B/estimation/eros_orbit_process.py
echo "2 stage 2 at the step-start DCM (R0 for Rh)"; brk $B/estimation/eros_orbit_process.py "_rate(m, Rh, u_O, mu, radius, C, S, n_max, V, W, r, v, a_A, k2)" "_rate(m, R0, u_O, mu, radius, C, S, n_max, V, W, r, v, a_A, k2)"; run; cp /tmp/eop.orig $B/estimation/eros_orbit_process.py
echo "3 the command's normal component dropped"; brk $B/estimation/eros_orbit_process.py "kx * ax + ky * ay + kz * az + u_O[2], out)" "kx * ax + ky * ay + kz * az, out)"; run; cp /tmp/eop.orig $B/estimation/eros_orbit_process.py
echo "4 partials: S's y-component sign flipped"; brk $B/astro/gravity_sh.py "sg = 1.0 if is_c else -1.0" "sg = 1.0"; run; cp /tmp/gsh.orig $B/astro/gravity_sh.py
echo "5 partials: the factor f halved"; brk $B/astro/gravity_sh.py "            f = (n - m + 2) * (n - m + 1)
            G[0, j]" "            f = 0.5 * (n - m + 2) * (n - m + 1)
            G[0, j]"; run; cp /tmp/gsh.orig $B/astro/gravity_sh.py
echo "6 measurements: rows compared on 5 MEE only"; brk $B/estimation/eros_orbit_process.py "    for i in range(6):
        if X[k, i] != X[j, i]:" "    for i in range(5):
        if X[k, i] != X[j, i]:"; run; cp /tmp/eop.orig $B/estimation/eros_orbit_process.py
echo "7 the degree-6 terms skipped in the fused kernel (n_max - 1 in _rate)"; brk $B/estimation/eros_orbit_process.py "mu, radius, C, S, 2, n_max, V, W)" "mu, radius, C, S, 2, n_max - 1, V, W)"; run; cp /tmp/eop.orig $B/estimation/eros_orbit_process.py
