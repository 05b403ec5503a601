#!/usr/bin/env python3
"""Compare the same cases of two sweeps (e.g. one at half the step), standard library only.

    python3 tools/compare_sweep_cases.py A/results.csv B/results.csv [--ids 3,17,...]
        [--metrics final_omega,angular_deceleration,...]

For every case id present in both (or the ids given), prints its status in A and B, whether the
outcome class is the same, and per metric the relative change |b - a| / max(|a|, |b|) (0 when
both are 0; blank when either is missing or NaN). The last line gives the largest change per
metric and the number of class changes. The metric `release_t` is the supervisor's trigger time,
read from the message. The outcome class is the status, with `duration` split
by tools/sweep_outcomes.py's rules (lost contact, funnel clamps, still braking).
"""
import argparse
import csv
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from sweep_outcomes import classify  # noqa: E402


def number(row, key):
    if key == "release_t":
        # the supervisor's trigger time, from the message `released at t = T s: ...`
        m = row.get("message", "")
        if m.startswith("released at t = "):
            return float(m[len("released at t = "):].split(" ", 1)[0])
        return float("nan")
    try:
        return float(row[key])
    except (KeyError, ValueError, TypeError):
        return float("nan")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--ids", default="")
    ap.add_argument("--metrics", default="release_t,simulated_time,final_omega,angular_deceleration,time_to_stop,normal_force_mean[0],normal_force_mean[1],torque_y_peak")
    ap.add_argument("--lost-duty", type=float, default=0.5)
    args = ap.parse_args()
    rows = []
    for path in (args.a, args.b):
        with open(path, newline="") as f:
            rows.append({r["id"]: r for r in csv.DictReader(f)})
    ra, rb = rows
    ids = [i.strip() for i in args.ids.split(",") if i.strip()] or [i for i in ra if i in rb]
    metrics = [m for m in args.metrics.split(",") if m]
    worst = {m: 0.0 for m in metrics}
    changed = 0
    print("| id | A | B | same class | " + " | ".join(metrics) + " |")
    print("|---|---|---|---|" + "---|" * len(metrics))
    for i in ids:
        if i not in ra or i not in rb:
            print(f"| {i} | {'-' if i not in ra else ra[i]['status']} | {'-' if i not in rb else rb[i]['status']} | missing |")
            continue
        a, b = ra[i], rb[i]
        ca, cb = classify(a, args.lost_duty), classify(b, args.lost_duty)
        same = ca == cb
        changed += not same
        cells = []
        for m in metrics:
            x, y = number(a, m), number(b, m)
            if math.isnan(x) or math.isnan(y):
                cells.append("")
                continue
            s = max(abs(x), abs(y))
            r = abs(x - y) / s if s > 0 else 0.0
            worst[m] = max(worst[m], r)
            cells.append(f"{r:.2e}")
        print(f"| {i} | {ca} | {cb} | {'yes' if same else 'NO'} | " + " | ".join(cells) + " |")
    print(f"| max | | | {changed} changed | " + " | ".join(f"{worst[m]:.2e}" for m in metrics) + " |")


if __name__ == "__main__":
    main()
