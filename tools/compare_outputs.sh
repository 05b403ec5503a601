#!/usr/bin/env bash
# Byte-for-byte comparison of run outputs between two builds of detumble (refactors must not
# change a single digit).
#
#   tools/compare_outputs.sh record DIR [BIN]   run the cases with BIN, keep their outputs in DIR
#   tools/compare_outputs.sh check  DIR [BIN]   run them again with BIN and compare with DIR
#   tools/compare_outputs.sh rev    REV [BIN]   build REV in a temporary worktree, record with
#                                               it, then check BIN against it
#
# BIN defaults to target/release/detumble. The cases are the four runs of `detumble paper`
# (full length) and one 60 s run per integrator (the sampled ones with the apparent-inertia
# estimate, which zero-order-hold control needs). A BIN that knows `--timeseries` runs with
# `--timeseries both`. Compared: timeseries.npz (deterministic: fixed zip timestamps),
# timeseries.csv and contacts.csv where written, and summary.json without its wall-clock,
# version and folder fields. A CSV whose every row starts with the reference's row (channels
# appended) or a summary that keeps every reference value (fields added) is reported as
# `extends` (tools/compare_extends.py), which passes. Exit status 0 when every file is the same
# or extends, 1 otherwise (the differing files are listed).
set -euo pipefail

mode=${1:?usage: compare_outputs.sh record|check|rev DIR|REV [BIN]}
arg=${2:?usage: compare_outputs.sh record|check|rev DIR|REV [BIN]}
bin=${3:-target/release/detumble}
root=$(cd "$(dirname "$0")/.." && pwd)

# name | scenario | --set options
cases=(
  "sim2_ppasmc|sim2_ppasmc|"
  "sim2_smc|sim2_smc|"
  "sim1_deformable|sim1_deformable|"
  "sim1_undeformable|sim1_undeformable|"
  "int_linearly_implicit|sim2_ppasmc|integrator=linearly_implicit duration=60"
  "int_rosenbrock2|sim2_ppasmc|integrator=rosenbrock2 duration=60"
  "int_bdf2|sim2_ppasmc|integrator=bdf2 duration=60"
  "int_rk4|sim2_ppasmc|integrator=rk4 control.beta_estimate=apparent duration=60"
  "int_semi_implicit_euler|sim2_ppasmc|integrator=semi_implicit_euler control.beta_estimate=apparent duration=60"
  "int_rk4_smc|sim2_smc|integrator=rk4 control.beta_estimate=apparent duration=60"
)

run_all() { # BIN DIR
  local b=$1 d=$2 pids=() n=0
  # builds from before timeseries.npz write only the CSV and have no --timeseries
  local both=0
  if "$b" run --help 2>/dev/null | grep -q -- '--timeseries'; then both=1; fi
  mkdir -p "$d"
  for c in "${cases[@]}"; do
    IFS='|' read -r name sc sets <<<"$c"
    local args=(run "$sc" --out "$d/$name" --no-plots --set "name=$name")
    if ((both)); then args+=(--timeseries both); fi
    for s in $sets; do args+=(--set "$s"); done
    # a diverging case is still compared (its status and records must match too)
    ("$b" "${args[@]}" >"$d/$name.log" 2>&1 || true) &
    pids+=($!)
    n=$((n + 1))
    if ((n % 2 == 0)); then wait "${pids[@]}"; pids=(); fi
  done
  wait "${pids[@]}" 2>/dev/null || true
}

strip_json() { # drop wall-clock and provenance fields, which differ between any two runs
  python3 - "$1" <<'EOF'
import json, sys
def clean(v):
    if isinstance(v, dict):
        return {k: clean(x) for k, x in v.items() if k not in ("wall_time", "real_time_factor", "git", "detumble_version", "generator", "folder")}
    if isinstance(v, list):
        return [clean(x) for x in v]
    return v
print(json.dumps(clean(json.load(open(sys.argv[1]))), sort_keys=True, indent=1))
EOF
}

compare() { # REF NEW
  local ref=$1 new=$2 bad=0
  for c in "${cases[@]}"; do
    IFS='|' read -r name _ _ <<<"$c"
    local a="$ref/$name/$name" b="$new/$name/$name"
    for f in timeseries.npz timeseries.csv contacts.csv; do
      if [[ -f "$a/$f" || -f "$b/$f" ]]; then
        if cmp -s "$a/$f" "$b/$f"; then
          echo "same    $name/$f"
        elif [[ $f == *.csv && -f "$a/$f" && -f "$b/$f" ]] && python3 "$root/tools/compare_extends.py" "$a/$f" "$b/$f"; then
          echo "extends $name/$f (every row starts with the reference's: channels appended)"
        else
          echo "DIFFERS $name/$f"; bad=1
        fi
      fi
    done
    if [[ -f "$a/summary.json" && -f "$b/summary.json" ]]; then
      if diff -q <(strip_json "$a/summary.json") <(strip_json "$b/summary.json") >/dev/null; then
        echo "same    $name/summary.json"
      elif python3 "$root/tools/compare_extends.py" "$a/summary.json" "$b/summary.json"; then
        echo "extends $name/summary.json (every reference value equal: keys added)"
      else
        echo "DIFFERS $name/summary.json"; bad=1
      fi
    else
      echo "MISSING $name/summary.json"; bad=1
    fi
  done
  return $bad
}

case $mode in
  record) run_all "$bin" "$arg" ;;
  check)
    tmp=$(mktemp -d)
    run_all "$bin" "$tmp/new"
    compare "$arg" "$tmp/new"
    ;;
  rev)
    tmp=$(mktemp -d)
    git -C "$root" worktree add --detach "$tmp/src" "$arg" >/dev/null
    (cd "$tmp/src" && CARGO_TARGET_DIR="$root/target/compare-base" cargo build --release -q -p detumble-cli)
    git -C "$root" worktree remove --force "$tmp/src"
    run_all "$root/target/compare-base/release/detumble" "$tmp/ref"
    run_all "$bin" "$tmp/new"
    compare "$tmp/ref" "$tmp/new"
    ;;
  *) echo "unknown mode $mode" >&2; exit 2 ;;
esac
