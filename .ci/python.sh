#!/usr/bin/env bash
# The Python package: builds grasplab._native into .ci/venv-python with `maturin develop` (the dev profile
# and the workspace's target directory, so the dependencies the test build compiled are reused: see
# python/Cargo.toml), then runs python/tests, whose client tests start their own `grasplab serve`.
#
#   .ci/python.sh [PATH_TO_GRASPLAB]     (default target/debug/grasplab)
#   CI_INSTALL_ONLY=1 .ci/python.sh      (install the venv's tools and stop)
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${1:-target/debug/grasplab}
venv=.ci/venv-python
maturin=1.16.0
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
if ! "$venv/bin/maturin" --version 2>/dev/null | grep -q "$maturin"; then
    "$venv/bin/pip" install --quiet --disable-pip-version-check "maturin==$maturin"
fi
"$venv/bin/pip" install --quiet --disable-pip-version-check "numpy>=1.21" "httpx>=0.24,<1" "pytest>=7"
[ -z "${CI_INSTALL_ONLY:-}" ] || exit 0
started=$SECONDS
(cd python && VIRTUAL_ENV="$PWD/../$venv" "../$venv/bin/maturin" develop --locked --quiet)
echo "python: maturin develop took $((SECONDS - started)) s" >&2
# From the repository's root, so that `import grasplab` finds the installed package, not python/grasplab
# through the current directory.
GRASPLAB_BIN="$bin" "$venv/bin/python" -m pytest -q -p no:cacheprovider python/tests
