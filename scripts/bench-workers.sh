#!/usr/bin/env bash
# Throughput of `grasplab worker` processes (a benchmark, not a test): grasp simulations per second
# with one and with two worker processes sharing one PostgreSQL database.
#
#   scripts/bench-workers.sh [POSTGRES_URL]   (default postgres://127.0.0.1:5432/test; needs psql, curl, jq)
#
# Environment: WORKERS (the counts to try, default "1 2"), THREADS (compute threads per worker,
# default 1: N workers then use N cores, which is what scaling out adds), JOBS (default "region
# search"; also "design").
#
# For each count N, on a fresh database created next to POSTGRES_URL's (and dropped after): a release
# server that runs no jobs itself (`serve --workers 0`), N workers (`--workers 1 --threads THREADS`),
# and the jobs, one after the other: `region` is Fig. 11 (65,025 lattice points, 32 units), `search`
# the exhaustive search of the Fig. 16 problem (616 trials, about 600,000 simulations), `design` the
# example family (examples/design-family.json: 18 hands, 54 pairs, a unit per pair searched). Each job's
# time runs from its creation to its completion as stored (the database's timestamps); its
# simulations are the job's own count.
set -euo pipefail
cd "$(dirname "$0")/.."
. scripts/lib.sh
admin=${1:-postgres://127.0.0.1:5432/test}
counts=${WORKERS:-1 2}
threads=${THREADS:-1}
jobs=${JOBS:-region search}
for tool in psql curl jq; do
    command -v "$tool" >/dev/null || { echo "$tool is missing" >&2; exit 1; }
done
cargo build --release --locked --bin grasplab >&2
bin=${CARGO_TARGET_DIR:-target}/release/grasplab
tmp=$(mktemp -d)
pids=()
database=
cleanup() {
    for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
    wait 2>/dev/null || true
    [ -n "$database" ] && psql -q "$admin" -c "DROP DATABASE IF EXISTS $database WITH (FORCE)" >/dev/null 2>&1
    rm -rf "$tmp"
}
trap cleanup EXIT

# The job documents.
region=$(cat examples/fig11-rectangle.json)
search=$(jq '.method = "exhaustive"' examples/fig16-search.json)
design=$(cat examples/design-family.json)

seconds_between() { # RFC 3339 timestamps with milliseconds -> seconds
    python3 -c 'import sys, datetime as d; p = lambda s: d.datetime.fromisoformat(s.replace("Z", "+00:00")); print(f"{(p(sys.argv[2]) - p(sys.argv[1])).total_seconds():.2f}")' "$1" "$2"
}

printf '| workers | threads each | job | simulations | seconds | simulations per second |\n'
printf '| --- | --- | --- | --- | --- | --- |\n'
for n in $counts; do
    database="grasplab_bench_$(date +%s)_$n"
    psql -q "$admin" -c "CREATE DATABASE $database" >/dev/null
    url="${admin%/*}/$database"
    token=$("$bin" token --database-url "$url" create --name bench 2>/dev/null)
    RUST_LOG=warn "$bin" serve --listen 127.0.0.1:0 --database-url "$url" --workers 0 --rate-limit 0 \
        2> "$tmp/server.log" &
    pids=($!)
    base=$(listening_address "$tmp/server.log")
    for i in $(seq "$n"); do
        RUST_LOG=warn "$bin" worker --database-url "$url" --workers 1 --threads "$threads" 2> "$tmp/worker-$i.log" &
        pids+=($!)
    done
    sleep 1
    for job in $jobs; do
        case $job in
            region) doc=$region; collection=regions ;;
            search) doc=$search; collection=searches ;;
            design) doc=$design; collection=designs ;;
            *) echo "unknown job $job" >&2; exit 1 ;;
        esac
        id=$(curl -fsS -H "Authorization: Bearer $token" -H 'content-type: application/json' -d "$doc" \
            "$base/api/$collection" | jq -r .id)
        while :; do
            state=$(curl -fsS -H "Authorization: Bearer $token" "$base/api/$collection/$id")
            status=$(jq -r .status <<<"$state")
            [ "$status" = queued ] || [ "$status" = running ] || break
            sleep 0.2
        done
        [ "$status" = completed ] || { echo "$job ended $status: $state" >&2; exit 1; }
        sims=$(jq -r .progress.simulations <<<"$state")
        secs=$(seconds_between "$(jq -r .created_at <<<"$state")" "$(jq -r .finished_at <<<"$state")")
        rate=$(python3 -c "print(round($sims / $secs))")
        printf '| %s | %s | %s | %s | %s | %s |\n' "$n" "$threads" "$job" "$sims" "$secs" "$rate"
    done
    for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
    wait 2>/dev/null || true
    pids=()
    psql -q "$admin" -c "DROP DATABASE IF EXISTS $database WITH (FORCE)" >/dev/null
    database=
done
