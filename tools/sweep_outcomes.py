#!/usr/bin/env python3
"""Outcomes of a sweep by cause, as a Markdown table (standard library only).

    python3 tools/sweep_outcomes.py OUT/NAME/results.csv [--by control.law.kind]
        [--lost-duty 0.5] [--reasons]

Every case is put in one class:
  detumbled        the run reached stop_omega_deg (its simulated_time is the time to stop)
  released         the supervisor let go (the message says why)
  diverged         the dynamics failed (status diverged) or the case could not be set up (error)
  lost contact     ran to its duration with an effector touching less than --lost-duty of the
                   time after first contact (or never touching)
  funnel clamps    ran to its duration in contact, with PPASMC funnel clamp events
  still braking    ran to its duration in regular contact, not yet below the stop rate
The classes are checked in this order, so a case that lost contact and clamped counts as lost
contact. The column "regular grip" counts detumbled and still braking: the cases that ended
without a release, a divergence, a loss of contact or funnel clamps. Needs the columns status, simulated_time, and, when kept, contact_duty[k] and
clamp_events[k].
"""
import argparse
import csv
import statistics
import sys

# the supervisor's release reasons, by the start of their message (sim/supervisor.rs)
REASONS = [
    ("normal force", "normal force on effector"),
    ("impedance limit", "impedance adjustment"),
    ("drive limit", "drive x_c"),
    ("funnel clamps", "funnel clamp events"),
    ("drift", "target drifted"),
    ("actuator limits", "arm "),
    ("non-tip contact", "non-tip contact"),
]

CLASSES = ["detumbled", "released", "diverged", "lost contact", "funnel clamps", "still braking"]


def number(row, key):
    try:
        return float(row[key])
    except (KeyError, ValueError, TypeError):
        return float("nan")


def columns(row, name):
    return [k for k in row if k.startswith(name + "[")]


def classify(row, lost_duty):
    status = row["status"]
    if status == "detumbled":
        return "detumbled"
    if status == "released":
        return "released"
    if status in ("diverged", "error"):
        return "diverged"
    duty = [number(row, k) for k in columns(row, "contact_duty")]
    if duty and any(not (d >= lost_duty) for d in duty):  # NaN: never touched
        return "lost contact"
    clamps = [number(row, k) for k in columns(row, "clamp_events")]
    if any(c > 0 for c in clamps):
        return "funnel clamps"
    return "still braking"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("results")
    ap.add_argument("--by", default=None, help="a column to group by (e.g. control.law.kind)")
    ap.add_argument("--lost-duty", type=float, default=0.5, help="contact duty below which contact counts as lost [-]")
    ap.add_argument("--reasons", action="store_true", help="also a table of the release reasons")
    args = ap.parse_args()
    with open(args.results, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit("no cases in " + args.results)
    groups = {}
    for r in rows:
        groups.setdefault(r[args.by] if args.by else "all", []).append(r)
    head = [args.by or "cases", "n"] + CLASSES + ["regular grip", "time to stop, median [s]", "p90 [s]"]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for key, rs in groups.items():
        counts = {c: 0 for c in CLASSES}
        for r in rs:
            counts[classify(r, args.lost_duty)] += 1
        stops = sorted(number(r, "simulated_time") for r in rs if r["status"] == "detumbled")
        med = f"{statistics.median(stops):.0f}" if stops else "-"
        p90 = f"{stops[min(len(stops) - 1, int(0.9 * len(stops)))]:.0f}" if stops else "-"
        share = lambda k: f"{k} ({100 * k / len(rs):.0f} %)"
        regular = counts["detumbled"] + counts["still braking"]
        cells = [key, str(len(rs))] + [share(counts[c]) for c in CLASSES] + [share(regular), med, p90]
        print("| " + " | ".join(cells) + " |")
    if args.reasons:
        print()
        head = [args.by or "cases", "released"] + [r[0] for r in REASONS] + ["other"]
        print("| " + " | ".join(head) + " |")
        print("|" + "---|" * len(head))
        for key, rs in groups.items():
            rel = [r for r in rs if r["status"] == "released"]
            counts = [0] * (len(REASONS) + 1)
            for r in rel:
                why = r.get("message", "").split(": ", 1)[-1]
                k = next((i for i, (_, start) in enumerate(REASONS) if why.startswith(start)), len(REASONS))
                counts[k] += 1
            print("| " + " | ".join([key, str(len(rel))] + [str(c) for c in counts]) + " |")


if __name__ == "__main__":
    main()
