#!/usr/bin/env bash
# The load benchmark (not a test): GET latency at 64 connections while both workers compute.
#
#   scripts/load.sh [DURATION_SECONDS]      (default 20; needs `oha`: `cargo install oha@1.10.0 --locked`)
#
# Starts a release server on a fresh database on loopback, queues two exhaustive searches of the
# Fig. 16 problem and the example family's design (the searches end within seconds; the design keeps
# both workers busy for most of a minute), then drives GET /api/searches/{id}, GET /api/designs/{id}
# and GET /api/objects with 64 connections for the duration each and prints oha's latency summary
# (p50, p90, p99). Rate limiting is off for the run: one
# address sending 64 connections' worth of requests would otherwise be limited, which is the point of
# the limiter but not of this measurement.
set -euo pipefail
cd "$(dirname "$0")/.."
. scripts/lib.sh
duration=${1:-20}
command -v oha >/dev/null || { echo "oha is missing: cargo install oha@1.10.0 --locked" >&2; exit 1; }
cargo build --release --locked --bin grasplab >&2
bin=${CARGO_TARGET_DIR:-target}/release/grasplab
tmp=$(mktemp -d)
server_pid=
cleanup() { [ -n "$server_pid" ] && kill "$server_pid" 2>/dev/null; wait 2>/dev/null; rm -rf "$tmp"; }
trap cleanup EXIT
db="sqlite://$tmp/grasplab.db"
token=$("$bin" token --database-url "$db" create --name load 2>/dev/null)
RUST_LOG=warn "$bin" serve --listen 127.0.0.1:0 --database-url "$db" --workers 2 --rate-limit 0 \
    2> "$tmp/server.log" &
server_pid=$!
base=$(listening_address "$tmp/server.log")
auth="Authorization: Bearer $token"
spec=$(sed 's/"method": "active"/"method": "exhaustive"/' examples/fig16-search.json)
ids=()
for _ in 1 2; do
    ids+=("$(curl -fsS -H "$auth" -H 'content-type: application/json' -d "$spec" "$base/api/searches" \
        | sed 's/.*"id":"\([^"]*\)".*/\1/')")
done
design=$(curl -fsS -H "$auth" -H 'content-type: application/json' -d @examples/design-family.json \
    "$base/api/designs" | sed 's/.*"id":"\([^"]*\)".*/\1/')
curl -fsS -H "$auth" -H 'content-type: application/json' \
    -d '{"name":"disc","spec":{"shape":"disc","radius":0.01}}' "$base/api/objects" >/dev/null
sleep 2
echo "== GET /api/searches/{id} (a search, while the workers compute), 64 connections, ${duration} s" >&2
oha --no-tui -z "${duration}s" -c 64 "$base/api/searches/${ids[0]}"
echo "== GET /api/designs/{id} (the running design), 64 connections, ${duration} s" >&2
oha --no-tui -z "${duration}s" -c 64 "$base/api/designs/$design"
echo "== GET /api/objects, 64 connections, ${duration} s" >&2
oha --no-tui -z "${duration}s" -c 64 "$base/api/objects"
echo "== the searches meanwhile" >&2
for id in "${ids[@]}"; do
    curl -fsS "$base/api/searches/$id" | sed 's/.*"status":"\([a-z]*\)".*"progress":{\([^}]*\)}.*/status \1, \2/' >&2
done
echo "== the design meanwhile" >&2
curl -fsS "$base/api/designs/$design" | sed 's/.*"status":"\([a-z]*\)".*"progress":{"done":\([0-9]*\),"total":\([0-9]*\).*/status \1, \2 of \3 pairs/' >&2
