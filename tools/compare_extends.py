#!/usr/bin/env python3
"""Whether NEW extends REF: a CSV whose every row starts with REF's row (channels appended),
or a JSON whose every key of REF (recursively) has REF's value (keys added). Exit 0 if so.
    python3 tools/compare_extends.py REF NEW
Used by tools/compare_outputs.sh for outputs that grew channels or summary fields."""
import json
import sys

IGNORED = ("wall_time", "real_time_factor", "git", "detumble_version", "generator", "folder")


def json_extends(a, b):
    if isinstance(a, dict):
        return isinstance(b, dict) and all(k in IGNORED or (k in b and json_extends(v, b[k])) for k, v in a.items())
    if isinstance(a, list):
        return isinstance(b, list) and len(a) == len(b) and all(json_extends(x, y) for x, y in zip(a, b))
    return a == b


def csv_extends(ref, new):
    with open(ref) as fa, open(new) as fb:
        la, lb = fa.read().splitlines(), fb.read().splitlines()
    if len(la) != len(lb):
        return False
    # cells never hold commas in detumble's time series
    return all(b.split(",")[: len(a.split(","))] == a.split(",") for a, b in zip(la, lb))


ref, new = sys.argv[1], sys.argv[2]
if ref.endswith(".json"):
    ok = json_extends(json.load(open(ref)), json.load(open(new)))
else:
    ok = csv_extends(ref, new)
sys.exit(0 if ok else 1)
