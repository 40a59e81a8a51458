"""Text tables from deg34_causes.py's JSON.

    python deg34_table.py causes.json [--coefs C31,S31,C40]
"""
import argparse
import json

import numpy as np

ap = argparse.ArgumentParser()
ap.add_argument("json")
ap.add_argument("--coefs", default="C31,S31,C40")
a = ap.parse_args()
d = json.load(open(a.json))
cs = a.coefs.split(",")
for run, v in d["fusion"].items():
    print(f"\n## fusion, {run} (pushes in pp of |C|; window = at_days .. end)")
    for c in cs:
        x = v[c]
        # the aliasing the weights pass on: sum_i w_i alias_i (window-mean weights, (6.56))
        al = d["aliasing"][str(len(x["members"]))]
        pred = {deg: sum(m["weight_mean_at_to_end"] * q[c] for m, q in
                         zip(x["members"], al[deg]["per_member_pct"])) for deg in al}
        print(f"{c}: weighted member aliasing " + ", ".join(
            f"{deg} {p:+.2f} %" for deg, p in pred.items()))
        print(f"{c}: fused {x['fused_at_pct']:+.2f} % at {x['at_days']:.1f} d -> "
              f"{x['fused_end_pct']:+.2f} % at {x['t_end_days']:.2f} d (window mean "
              f"{x['fused_mean_at_to_end_pct']:+.2f}, IVW sigma end "
              f"{x['ivw_sigma_end_pct']:.2f} %);"
              f" push sum {x['push_at_to_end_sum_pp']:+.2f} pp, largest member "
              f"{x['largest_push_member']} = "
              f"{100 * x['largest_push_share_of_abs']:.0f} % of sum|push|,"
              f" {x['members_pushing_same_sign_as_sum']} of {len(x['members'])} push that sign,"
              f" {x['members_mean_update_same_sign']} mean updates that sign")
        for j, m in enumerate(x["members"]):
            print(f"   {j} {m['a0_km']:g} km {m['inclination_deg']:g} deg: push 0-at "
                  f"{m['push_0_to_at_pp']:+7.2f}  at-end {m['push_at_to_end_pp']:+7.2f} pp, "
                  f"mean update {m['mean_update_at_to_end_pp']:+.3f} pp, weight "
                  f"{m['weight_mean_at_to_end']:.3f}, end error {m['error_end_pct']:+.2f} % = "
                  f"{m['error_over_sigma_end']:+.1f} sigma ({m['sigma_end_pct']:.2f} %)")
for n, v in d["aliasing"].items():
    print(f"\n## aliasing, {n} satellites (LSQ fit of the degree-15 acceleration, % of |C|)")
    for deg, x in v.items():
        print(f"{deg}: stacked " + ", ".join(f"{c} {x['stacked_pct'][c]:+.2f}" for c in cs))
        for m in x["per_member_pct"]:
            print(f"   {m['a0_km']:g} km {m['inclination_deg']:g} deg: "
                  + ", ".join(f"{c} {m[c]:+.2f}" for c in cs))
        print("   observability (rel. formal sigma, max |corr| with): " + ", ".join(
            f"{c} {x['observability'][c]['rel_formal_sigma']:.3g} "
            f"{x['observability'][c]['max_abs_correlation']:.2f} "
            f"{x['observability'][c]['most_correlated_with']}"
            for c in x["observability"]))

# across the coefficients: does the weighted member aliasing predict the fused error?
for run, v in d["fusion"].items():
    al = d["aliasing"][str(len(next(iter(v.values()))["members"]))]
    for deg in al:
        pred, meas = [], []
        for c in cs:
            x = v[c]
            pred.append(sum(m["weight_mean_at_to_end"] * q[c] for m, q in
                            zip(x["members"], al[deg]["per_member_pct"])))
            meas.append(x["fused_mean_at_to_end_pct"])
        p, m = np.array(pred), np.array(meas)
        print(f"{run}, {deg}: window-mean fused error vs weighted aliasing over {len(cs)} "
              f"coefficients: same sign {int((np.sign(p) == np.sign(m)).sum())}, "
              f"corr {np.corrcoef(p, m)[0, 1]:+.2f}, slope (LSQ through 0) "
              f"{float(p @ m / (p @ p)):.2f}")
