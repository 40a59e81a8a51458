"""Run (a), the new default, against run (a'), the session-10 explicit-option config, on the same
code: every column of timeseries.parquet, the summary (timings aside) and config.toml.

    python default_vs_explicit.py results/s13/a-default-s1-i90 results/s13/a-explicit-s1-i90
"""
import json
import pathlib
import sys

import pyarrow.parquet as pq

A, B = sys.argv[1:3]
ta, tb = pq.read_table(f"{A}/timeseries.parquet"), pq.read_table(f"{B}/timeseries.parquet")
print("timeseries rows", ta.num_rows, tb.num_rows, "columns", ta.num_columns, tb.num_columns)
same = [c for c in ta.column_names if ta.column(c).equals(tb.column(c))]
print("columns identical bit for bit:", len(same), "of", ta.num_columns)
sa, sb = json.load(open(f"{A}/summary.json")), json.load(open(f"{B}/summary.json"))
timing = {"wall_s", "orbit_ukf_ms", "attitude_ukf_ms", "scenario", "cpu_s", "load_average"}
diff = [k for k in sa if k not in timing and sa[k] != sb.get(k)]
print("summary keys differing (timings excluded):", diff)
ca = pathlib.Path(f"{A}/config.toml").read_text()
cb = pathlib.Path(f"{B}/config.toml").read_text()
print("config.toml identical:", ca == cb)
