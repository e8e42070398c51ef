#!/usr/bin/env bash
# Creates the catkin workspace build/ws with this repository linked into its src/, and builds it (Release).
# The package folder links every top-level entry of the repository except build/: linking the repository
# root itself would put the workspace inside its own package, and roslaunch/rospack walk that loop.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
WS="$ROOT/build/ws"
PKG="$WS/src/interaction_lane_grid"
# Debian's ROS tools need Debian's python3, not a pyenv or venv one earlier on PATH.
export PATH="/usr/bin:$PATH"
if [ -L "$PKG" ]; then rm "$PKG"; fi
mkdir -p "$PKG"
for entry in "$ROOT"/* "$ROOT"/.clang-format; do
  name="$(basename "$entry")"
  [ "$name" = "build" ] && continue
  [ -e "$PKG/$name" ] || ln -s "$entry" "$PKG/$name"
done
# Drop links to entries that no longer exist in the repository.
find "$PKG" -maxdepth 1 -xtype l -delete
JOBS="${JOBS:-$(nproc)}"
# ccache, when installed, makes rebuilds after a branch switch or in a second checkout cheap (CCACHE_BASEDIR
# lets checkouts in different folders share results). ILG_CCACHE=0 turns it off.
LAUNCHER=()
if [ "${ILG_CCACHE:-1}" != "0" ] && command -v ccache > /dev/null 2>&1; then
  export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$(dirname "$ROOT")}" CCACHE_NOHASHDIR="${CCACHE_NOHASHDIR:-1}"
  LAUNCHER=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
fi
cd "$WS"
catkin_make -DCMAKE_BUILD_TYPE=Release -DCATKIN_ENABLE_TESTING=ON "${LAUNCHER[@]}" -j"$JOBS" "$@"
