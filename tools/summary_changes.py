#!/usr/bin/env python3
"""How far two runs' summaries differ, number by number (standard library only).

    python3 tools/summary_changes.py A B [--top 10]

A and B are run folders (as written by `detumble run`) or their `summary.json` files. Every
numeric field of the summary (lists element by element; wall-clock fields left out) is compared:
prints how many are bit-identical, then the largest relative changes |b - a| / |a| (fields
where a is 0 or NaN are skipped). For refactors that must not change results (use
tools/compare_outputs.sh for a byte-for-byte check of all outputs) and for the size of a
rounding-level or step-size change.

With --table5, only the Table 5 metrics that tests/simulation.rs compares (`table5`): omega_y
slope, displacement range, |F_n| of both effectors, |torque| and torque_y in contact,
tip-distance range, the resultant force on effector 1's normal-force scale (an absolute
change, as in the test) and the joint-error means; sorted, largest first. Note that the
summary's window is the run's own (its last 40 s), not the test's 400-500 s.
"""
import argparse
import json
import math
import os

SKIP = {"wall_time", "real_time_factor"}


def load(path):
    if os.path.isdir(path):
        path = os.path.join(path, "summary.json")
    with open(path) as f:
        return json.load(f)


def numbers(d, prefix=""):
    if isinstance(d, dict):
        for k, v in d.items():
            if k not in SKIP:
                yield from numbers(v, f"{prefix}{k}.")
    elif isinstance(d, list):
        for i, v in enumerate(d):
            yield from numbers(v, f"{prefix[:-1]}[{i}].")
    elif isinstance(d, (int, float)) and not isinstance(d, bool):
        yield prefix[:-1], float(d)


def table5(d):
    s = d["summary"]
    norm = lambda v: math.sqrt(sum(x * x for x in v))
    scale = norm(s["normal_force_in_contact"][0])
    out = {
        "omega_y slope": s["angular_acceleration_y"],
        "displacement range": s["displacement_range"],
        "|F_n| effector 1": scale,
        "|F_n| effector 2": norm(s["normal_force_in_contact"][1]),
        "|torque| in contact": norm(s["torque_in_contact"]),
        "torque_y in contact": s["torque_in_contact"][1],
        "tip-distance range": s["tip_distance_range"],
    }
    for k in range(3):
        out[f"resultant force {k} / |F_n|"] = s["force_in_contact"][k] / scale
    for k, e in enumerate(s["joint_error_mean_deg"]):
        out[f"mean |e| joint {k + 1}"] = e
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--top", type=int, default=10)
    ap.add_argument("--table5", action="store_true", help="only the Table 5 metrics, as tests/simulation.rs compares them")
    args = ap.parse_args()
    if args.table5:
        a, b = table5(load(args.a)), table5(load(args.b))
        rows = sorted(
            ((abs(b[k] - a[k]) if k.startswith("resultant") else abs(b[k] - a[k]) / abs(a[k]), k) for k in a),
            reverse=True,
        )
        for change, k in rows[: args.top]:
            print(f"  {change:.2e}  {k}: {a[k]:.9g} -> {b[k]:.9g}")
        return
    a, b = dict(numbers(load(args.a))), dict(numbers(load(args.b)))
    common = [k for k in a if k in b]
    same = sum(1 for k in common if a[k] == b[k] or (math.isnan(a[k]) and math.isnan(b[k])))
    print(f"{same} of {len(common)} summary numbers bit-identical")
    changes = sorted(
        ((abs(b[k] - a[k]) / abs(a[k]), k) for k in common if a[k] != 0 and not math.isnan(a[k]) and a[k] != b[k]),
        reverse=True,
    )
    for rel, k in changes[: args.top]:
        print(f"  {rel:.2e}  {k}: {a[k]:.9g} -> {b[k]:.9g}")


if __name__ == "__main__":
    main()
