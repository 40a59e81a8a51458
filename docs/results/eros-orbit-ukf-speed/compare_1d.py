"""Before / after time series of the 1-day degree-6 + lag + RK4 run: where and how much they differ."""
import sys
import numpy as np
import pyarrow.parquet as pq
a = pq.read_table(sys.argv[1]); b = pq.read_table(sys.argv[2])
col = lambda t, c: np.asarray(t[c], float)
t = col(a, "t")
print("rows", a.num_rows, b.num_rows, "t equal", np.array_equal(t, col(b, "t")))
print("n_landmarks equal:", np.array_equal(col(a, "n_landmarks"), col(b, "n_landmarks")))
pa = np.stack([col(a, f"pos_err_rtn_{i}") for i in range(3)], 1)
pb = np.stack([col(b, f"pos_err_rtn_{i}") for i in range(3)], 1)
d = np.linalg.norm(pa - pb, axis=1); na = np.linalg.norm(pa, axis=1)
for q in (1, 10, 100, 300, 600, 1200, 1800, 2399):
    print(f"  step {q:5d} t={t[q]/3600:6.2f} h: |d pos err| {d[q]:.3e} m  (|pos err| {na[q]:.2f} m)")
first = np.argmax(d > 0); print("first differing row", first, "t", t[first])
for c in ("C20", "C22", "S22", "C60", "S66"):
    ea, eb, sa = col(a, f"est_{c}"), col(b, f"est_{c}"), col(a, f"sd_{c}")
    dd = np.abs(ea - eb) / sa
    print(f"  {c}: max |d est| / sd {dd.max():.2e} (at end {dd[-1]:.2e}); end est {ea[-1]:+.6e} vs {eb[-1]:+.6e}")
for c in ("thrust_0", "thrust_1", "torque_0"):
    x, y = col(a, c), col(b, c)
    print(f"  {c}: max |d| {np.abs(x-y).max():.2e} of max {np.abs(x).max():.2e}")
print(f"position error mean {na.mean():.6f} vs {np.linalg.norm(pb,axis=1).mean():.6f} m")
# growth: max |d| in each 2-h window
w = (t // 7200).astype(int)
print("max |d pos err| per 2 h:", " ".join(f"{d[w==k].max():.1e}" for k in range(w.max()+1)))
