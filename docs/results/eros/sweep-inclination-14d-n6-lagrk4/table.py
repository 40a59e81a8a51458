"""Tables 6.5-6.7 of a (possibly partial) eros-inclination study beside the previous default's
archived full study and the thesis, from the runs' own summary.json files.

    python table.py NEW_STUDY_DIR OLD_study_summary.json

Per inclination and variant (learning / keplerian): fuel m_F, dR mean / max, T_U, signed mean
pitch, mean |attitude error| (yaw, pitch, roll), CPU; averages over the inclinations whose
learning AND keplerian runs are complete (and the old study's and thesis's over the same
inclinations, so like is compared with like).
"""
import json
import sys
from pathlib import Path

new_dir, old_path = Path(sys.argv[1]), Path(sys.argv[2])
old = json.loads(old_path.read_text())
TH = old["thesis"]
INC = [30, 60, 90, 120, 150]
th = {"learning": (TH["table_6_5_learning"], TH["table_6_6_learning_torque_mNm"]),
      "keplerian": (TH["table_6_5_keplerian"], TH["table_6_7_keplerian_torque_mNm"])}
new: dict = {}
for v in ("learning", "keplerian"):
    for i in INC:
        f = new_dir / "runs" / f"{v}-i{i}-a34" / "summary.json"
        if f.exists():
            s = json.loads(f.read_text())
            if s.get("complete"):
                new[(v, i)] = s
done = [i for i in INC if ("learning", i) in new and ("keplerian", i) in new]
KEYS = ("fuel_kg", "dR_mean_m", "dR_max_m", "torque_mean_mNm")
print(f"complete pairs: {done} (complete runs: {sorted(new)})\n")
print("| variant, i0 | m_F new / old / thesis [kg] | dR mean new / old / thesis [m] | dR max new"
      " / old / thesis [m] | T_U new / old / thesis [mN m] | pitch signed mean new / old [deg] |"
      " mean abs att. error (y, p, r) new [deg] | QP fail orb / att | CPU [s] |")
print("|---|---|---|---|---|---|---|---|---|")
avg: dict = {}
for v in ("learning", "keplerian"):
    for i in INC:
        if (v, i) not in new:
            continue
        s, o = new[(v, i)], old["measured"][v]["per_inclination"][str(i)]
        t5, t6 = th[v]
        k = INC.index(i)
        tv = [t5["fuel_kg"][k], t5["dR_mean_m"][k], t5["dR_max_m"][k], t6[k]]
        if i in done:
            for q, key in enumerate(KEYS):
                avg.setdefault((v, key), []).append((s[key], o[key], tv[q]))
        print(f"| {v} {i} | {s['fuel_kg']:.4f} / {o['fuel_kg']:.4f} / {tv[0]} | "
              f"{s['dR_mean_m']:.2f} / {o['dR_mean_m']:.2f} / {tv[1]} | "
              f"{s['dR_max_m']:.1f} / {o['dR_max_m']:.1f} / {tv[2]} | "
              f"{s['torque_mean_mNm']:.3f} / {o['torque_mean_mNm']:.3f} / {tv[3]} | "
              f"{s['pitch_mean_signed_deg']:+.5f} / {o['pitch_mean_signed_deg']:+.5f} | "
              + ", ".join(f"{x:.4f}" for x in s["attitude_error_mean_deg"])
              + f" | {s['orbit_qp_failures']} / {s['attitude_qp_failures']} | {s['cpu_s']:.0f} |")
print(f"\nAverages over {done} (new / old / thesis over the same inclinations):")
for v in ("learning", "keplerian"):
    print(f"{v}: " + "; ".join(
        f"{key} " + " / ".join(f"{sum(r[c] for r in avg[(v, key)]) / len(done):.4g}"
                               for c in range(3)) for key in KEYS if (v, key) in avg))
if done:
    def mean(v, key, c):
        return sum(r[c] for r in avg[(v, key)]) / len(done)
    for key in ("dR_mean_m", "fuel_kg", "torque_mean_mNm"):
        r = [mean("keplerian", key, c) / mean("learning", key, c) for c in range(3)]
        print(f"ratio keplerian / learning, {key}: new {r[0]:.3f}, old {r[1]:.3f}, "
              f"thesis {r[2]:.3f}")
cpu = [s["cpu_s"] for s in new.values()]
if cpu:
    print(f"\nCPU per run: {min(cpu):.0f}-{max(cpu):.0f} s, sum {sum(cpu):.0f} s over "
          f"{len(cpu)} runs")
