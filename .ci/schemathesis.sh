#!/usr/bin/env bash
# schemathesis against a running server, from the committed api/openapi.json: every check, at least
# 1000 generated cases, 0 server errors and 0 responses outside the schema allowed.
#
#   .ci/schemathesis.sh [PATH_TO_GRASPLAB]     (default target/debug/grasplab)
#   CI_INSTALL_ONLY=1 .ci/schemathesis.sh      (install the tool and stop)
#
# Installs schemathesis into .ci/venv on first use. The server runs on a fresh database with small
# job budgets (so that generated jobs are mostly refused, and those accepted finish quickly) and no
# rate limit (schemathesis is one client sending as fast as it can).
set -euo pipefail
cd "$(dirname "$0")/.."
. scripts/lib.sh
bin=${1:-target/debug/grasplab}
version=4.32.5
venv=.ci/venv
if ! "$venv/bin/schemathesis" --version 2>/dev/null | grep -q "$version"; then
    python3 -m venv "$venv"
    "$venv/bin/pip" install --quiet --disable-pip-version-check "schemathesis==$version"
fi
[ -z "${CI_INSTALL_ONLY:-}" ] || exit 0
tmp=$(mktemp -d)
server_pid=
cleanup() { [ -n "$server_pid" ] && kill "$server_pid" 2>/dev/null; wait 2>/dev/null || true; rm -rf "$tmp"; }
trap cleanup EXIT
db="sqlite://$tmp/grasplab.db"
token=$("$bin" token --database-url "$db" create --name schemathesis 2>/dev/null)
RUST_LOG=warn "$bin" serve --listen 127.0.0.1:0 --database-url "$db" --workers 1 --threads 1 \
    --rate-limit 0 --max-job-cost 20000 2> "$tmp/server.log" &
server_pid=$!
base=$(listening_address "$tmp/server.log" 30)
report=target/schemathesis
mkdir -p "$report"
status=0
# Every check but positive_data_acceptance ("a schema-valid request must be accepted"): the schema
# says which fields and types exist, but not the rules that tie fields together (a disc needs a
# radius, a chuck an l0, a range two ordered ends, an R_a a nonempty lattice), which validation
# enforces with a 422 naming each field. Those 422s are correct answers, not failures.
# One worker: Debian's Python 3.11 parses source in `ast` with a recursion counter that is not
# thread-safe (CPython gh-106905, fixed in 3.12), and hypothesis parses its strategies' lambdas from
# every worker thread, so two workers now and then stop the run with "AST constructor recursion
# depth mismatch", a failure of the tool, not of the server.
"$venv/bin/schemathesis" run api/openapi.json --url "$base" --checks all --exclude-checks positive_data_acceptance \
    --max-examples "${SCHEMATHESIS_MAX_EXAMPLES:-40}" --seed 1 --workers 1 --no-color \
    --header "Authorization: Bearer $token" --request-timeout 30 \
    --report junit --report-dir "$report" | tee "$report/output.txt" || status=$?
if grep -q "internal error" "$tmp/server.log"; then
    echo "the server logged internal errors:" >&2
    grep "internal error" "$tmp/server.log" | sort | uniq -c | head -20 >&2
fi
if grep -q "panicked" "$tmp/server.log"; then
    echo "the server panicked:" >&2
    grep -A5 panicked "$tmp/server.log" >&2
    status=1
fi
# At least 1000 generated cases in all.
cases=$(grep -oE '[0-9]+ generated' "$report/output.txt" | grep -oE '[0-9]+' | tail -1 || true)
echo "schemathesis: ${cases:-0} cases generated" >&2
if [ "${cases:-0}" -lt 1000 ]; then
    echo "fewer than 1000 cases were generated" >&2
    status=1
fi
exit "$status"
