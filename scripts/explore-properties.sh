#!/usr/bin/env bash
# Looks for new failures of the property tests (not part of CI): runs them on fresh random cases.
#
#   scripts/explore-properties.sh [RUNS]      (default 4)
#
# CI draws every property's cases from one fixed seed (`.ci/run`), so that a run fails only on what a
# commit changed. That seed's cases are all CI ever sees; this script draws new ones, one random seed
# per run, running in release the whole suites of the crates that hold properties. Tests whose config does not fix
# their case count also take `PROPTEST_CASES` from the environment (e.g. `PROPTEST_CASES=50000`).
#
# A failure prints the seed and the shrunk case. Proptest adds the case to the test's
# `.proptest-regressions` file; commit it with the fix, and every later run replays it first.
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-4}
crates=(-p grasplab-sim -p grasplab-search -p grasplab-spec -p grasplab-outline)
cargo test --release --locked "${crates[@]}" --no-run >&2
for run in $(seq "$runs"); do
    seed=$(od -An -N8 -tu8 /dev/urandom | tr -d ' ')
    echo "==> run $run of $runs: PROPTEST_RNG_SEED=$seed" >&2
    if ! PROPTEST_RNG_SEED=$seed cargo test --release --locked "${crates[@]}" -q; then
        echo "a property failed with PROPTEST_RNG_SEED=$seed" >&2
        exit 1
    fi
done
echo "every property held on $runs fresh seed(s)" >&2
