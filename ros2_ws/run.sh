#!/usr/bin/env bash
# Run a node or tool the way `ros2 run <pkg> <exe> [args...]` would.
# On a full ROS 2 install the real `ros2 run` is used; here (ROS 2 from the package index, no
# ros2 CLI) the workspace overlay is sourced and the installed executable is run directly.
set -euo pipefail
if [ $# -lt 2 ]; then
    echo "usage: $0 <package> <executable> [args...]" >&2
    exit 2
fi
WS="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
pkg="$1"; exe="$2"; shift 2
if [ ! -f "$WS/install/setup.sh" ]; then
    echo "run.sh: workspace not built; run $WS/setup.sh first" >&2
    exit 1
fi
if [ -x "$WS/.venv/bin/python" ]; then
    # shellcheck disable=SC1091
    . "$WS/.venv/bin/activate"
fi
# DDS liveliness: a dead node leaves the graph within ~2 s (fastdds.xml), not 20 s.
export FASTRTPS_DEFAULT_PROFILES_FILE="${FASTRTPS_DEFAULT_PROFILES_FILE:-$WS/fastdds.xml}"
export FASTDDS_DEFAULT_PROFILES_FILE="${FASTDDS_DEFAULT_PROFILES_FILE:-$WS/fastdds.xml}"
# colcon's setup scripts read unset variables; relax -u while sourcing.
set +u
# shellcheck disable=SC1091
. "$WS/install/setup.sh"
set -u
if command -v ros2 >/dev/null 2>&1; then
    exec ros2 run "$pkg" "$exe" "$@"
fi
target="$WS/install/$pkg/lib/$pkg/$exe"
if [ ! -x "$target" ]; then
    echo "run.sh: no executable '$exe' in package '$pkg' (looked for $target)" >&2
    exit 1
fi
exec "$target" "$@"
