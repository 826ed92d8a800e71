#!/usr/bin/env bash
# Lint, then run every test: the package tests and the cross-package tests in test/,
# against the installed workspace. Builds it first (ros2_ws/setup.sh), so it works on a
# fresh clone. The linter is ruff with the repository's ruff.toml. The tests run on one
# pytest-xdist worker per core (IPMC_TEST_WORKERS to choose: a number, or 0 for none), each
# worker on a ROS domain of its own (conftest.py); the 15 slowest are listed at the end.
# Extra arguments go to pytest. Exits non-zero on any lint finding or test failure.
set -euo pipefail
WS="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
REPO="$(cd "$WS/.." && pwd)"
"$WS/setup.sh"
# shellcheck disable=SC1091
. "$WS/.venv/bin/activate"
set +u
# shellcheck disable=SC1091
. "$WS/install/setup.sh"
set -u
export MPLBACKEND=Agg
# Tests that start DDS participants stay on this machine and on a domain of their own.
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$(( (RANDOM % 100) + 100 ))}"
# The test processes themselves are DDS participants too: the same liveliness as run.sh's.
export FASTRTPS_DEFAULT_PROFILES_FILE="${FASTRTPS_DEFAULT_PROFILES_FILE:-$WS/fastdds.xml}"
export FASTDDS_DEFAULT_PROFILES_FILE="${FASTDDS_DEFAULT_PROFILES_FILE:-$WS/fastdds.xml}"
cd "$REPO"
ruff check --quiet .
tests=()
for d in ipmc_*/test test; do
    [ -d "$d" ] && tests+=("$d")
done
exec pytest -p no:cacheprovider -n "${IPMC_TEST_WORKERS:-auto}" --dist worksteal \
    --durations=15 "${tests[@]}" "$@"
