#!/usr/bin/env bash
# Runs the cargo-fuzz targets of fuzz/ (nightly toolchain, `cargo install cargo-fuzz`), each for
# SECONDS (default 150, so the four take 10 minutes), seeded with the repo's own valid inputs.
# Crashes land in fuzz/artifacts/TARGET/; corpora in fuzz/corpus/TARGET/ (both git-ignored).
set -euo pipefail
cd "$(dirname "$0")/../fuzz"
SECONDS_EACH=${1:-150}
mkdir -p corpus/scenario corpus/overrides corpus/urdf corpus/states
cp ../crates/detumble/scenarios/*.toml corpus/scenario/
printf 'duration=10\ncontact.friction.mu=0.2\n' > corpus/overrides/seed1
printf 'target.omega_deg=[1.0, 20.0, -1.0]\ncontrol.kind="smc"\n' > corpus/overrides/seed2
cp ../models/*.urdf corpus/urdf/
printf '{"states": [{"q": [0,0,0,1,0,0,0], "v": [0,0,0,0,0,0]}]}' > corpus/states/seed1
for t in scenario overrides urdf states; do
    echo "== fuzz target $t (${SECONDS_EACH} s)"
    cargo +nightly fuzz run "$t" "corpus/$t" -- -max_total_time="$SECONDS_EACH" -max_len=65536 -rss_limit_mb=4096 2>&1 \
        | grep -E "^#[0-9]+ *(DONE|INITED)|Done [0-9]+ runs|SUMMARY|panicked|ERROR" || true
done
if find artifacts -type f 2>/dev/null | grep -q .; then
    find artifacts -type f
    echo "crashes found (the files above)"
    exit 1
fi
echo "no crashes"
