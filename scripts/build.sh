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
cd "$WS"
catkin_make -DCMAKE_BUILD_TYPE=Release -DCATKIN_ENABLE_TESTING=ON -j"$JOBS" "$@"
