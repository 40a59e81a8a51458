"""Columns of two runs' timeseries.parquet that are not identical bit for bit (NaN = NaN).
Usage: python bitwise.py BEFORE_DIR AFTER_DIR"""
import sys

import numpy as np
import pyarrow.parquet as pq

a, b = (pq.read_table(f"{d}/timeseries.parquet") for d in sys.argv[1:3])
diff = [c for c in a.column_names
        if not np.array_equal(np.asarray(a[c]), np.asarray(b[c]), equal_nan=True)]
print(f"rows {a.num_rows} / {b.num_rows}, columns {a.num_columns}; not identical: {len(diff)}",
      diff[:12])
