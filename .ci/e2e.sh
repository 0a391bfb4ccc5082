#!/usr/bin/env bash
# End-to-end tests of the dashboard in headless Chromium (tests/e2e): installs what they need when it is
# missing (Debian's chromium, the npm packages of tests/e2e and web-ui), then runs them against a
# grasplab binary: $1, else $GRASPLAB_BIN, else target/debug/grasplab (built with `cargo build --locked`
# if absent). Screenshots land in target/e2e-screenshots/. With CI_INSTALL_ONLY=1 it installs and stops.
set -euo pipefail
cd "$(dirname "$0")/.."

if [ ! -x /usr/bin/chromium ]; then
  echo "e2e: installing Debian's chromium" >&2
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq chromium >/dev/null
fi

if [ ! -d tests/e2e/node_modules ]; then
  (cd tests/e2e && PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1 npm ci --no-audit --no-fund)
fi
# web-ui's packages are left to the build script (build.rs), which installs them when it builds the
# dashboard: an installation of its own here could run at the same time in the same directory.
[ -z "${CI_INSTALL_ONLY:-}" ] || exit 0
if [ ! -d web-ui/node_modules ]; then
  (cd web-ui && npm ci --no-audit --no-fund)
fi

target_dir="${CARGO_TARGET_DIR:-target}"
bin="${1:-${GRASPLAB_BIN:-$target_dir/debug/grasplab}}"
if [ ! -x "$bin" ]; then
  echo "e2e: $bin is missing; building it" >&2
  cargo build --locked
  bin="$target_dir/debug/grasplab"
fi

start=$(date +%s)
GRASPLAB_BIN="$(realpath "$bin")" node --test --test-concurrency=1 tests/e2e/dashboard.test.mjs
echo "e2e: $(($(date +%s) - start)) s" >&2
