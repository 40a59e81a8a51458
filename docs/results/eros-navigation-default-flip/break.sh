#!/bin/bash
# break the code on purpose, run the new tests, restore
cd /work/wt/issue-13
T="tests/test_eros_navigation_default.py"
run() { nice -n 10 .venv/bin/python -m pytest -q -p no:cacheprovider $T 2>&1 | tail -1; }
b() { # file, python-replace old, new, label
  cp "$1" /tmp/s13_orig
  python3 - "$1" "$2" "$3" <<'PY'
import sys,pathlib
p=pathlib.Path(sys.argv[1]); s=p.read_text(); assert sys.argv[2] in s, sys.argv[2]; p.write_text(s.replace(sys.argv[2], sys.argv[3],1))
PY
  echo "== $4: $(run)"
  cp /tmp/s13_orig "$1"
}
b src/proxops/scenarios/eros/config.py 'ORBIT_FILTER_DEGREE = 6' 'ORBIT_FILTER_DEGREE = 4' "default degree 4"
b src/proxops/scenarios/eros/sweep.py 'base.setdefault(key, LEGACY_NAVIGATION[key])' 'pass' "case_config: no legacy fill of lag/degree"
b src/proxops/scenarios/eros/sweep.py 'if resume:
        cases = _as_started(cases, out)' 'if False:
        cases = _as_started(cases, out)' "resume: started cases not taken"
b src/proxops/scenarios/eros/sweep.py '        if legacy:' '        if False:' "resume: no refusal of an old campaign"
b src/proxops/scenarios/eros/sweep.py '        shared.update({k: getattr(run, k) for k in _ORBIT_FILTER_RUN_KEYS})' '        pass' "shared_settings: lag/degree not written"
b src/proxops/scenarios/eros/scenario_file.py '        d["filters"] = {**d["filters"], "orbit_process": cfg.filter_tuning().orbit_process}' '        pass' "run_tables: orbit_process not written"
b src/proxops/scenarios/eros/mission_config.py '        if value not in (defaults[key], legacy):' '        if value != defaults[key]:' "perfect: thesis value refused"
b docs/results/eros-navigation-mpc-i90/config.toml 'orbit_filter_degree = 4' 'orbit_filter_degree = 6' "an archive's migrated degree wrong"
b docs/results/eros-navigation-hold-inclinations/i30/config.toml 'orbit_process = "euler"' 'orbit_process = "rk4"' "a navigation archive's migrated process wrong"
b src/proxops/scenarios/eros/mission.py 'return [replace(cfg, inclination_deg=i, a0_km=a, a_ref_km=a, satellites=1,' 'return [replace(cfg, orbit_filter_degree=4, inclination_deg=i, a0_km=a, a_ref_km=a, satellites=1,' "members at degree 4"
git status --short src docs tests | head
