#!/usr/bin/env bash
# Installs the Debian bookworm packages interaction_lane_grid needs (ROS 1 from Debian, under /usr).
# Skips what is installed; runs apt-get update only when something is missing; uses sudo when not root.
set -euo pipefail

PACKAGES=(
  build-essential cmake catkin python3-catkin-pkg
  ros-core-dev ros-base-dev libroscpp-dev libnodelet-dev libnodeletlib-dev libnodeletlib-tools pluginlib-dev
  ros-message-generation ros-message-runtime libstd-msgs-dev libsensor-msgs-dev libnav-msgs-dev
  libgeometry-msgs-dev libvisualization-msgs-dev libdiagnostic-msgs-dev libdiagnostic-updater-dev libdynamic-reconfigure-config-init-mutex-dev
  python3-dynamic-reconfigure
  libtf2-dev libtf2-ros-dev libtf2-geometry-msgs-dev libtf2-msgs-dev libtf2-eigen-dev libtf2-sensor-msgs-dev
  librosbag-dev python3-rosbag python3-rostest python3-roslaunch python3-rostopic python3-rosnode rosout rosbash
  python3-std-msgs python3-geometry-msgs python3-sensor-msgs python3-nav-msgs python3-visualization-msgs
  python3-tf2-msgs python3-diagnostic-msgs
  libeigen3-dev libgeos-dev libgeographiclib-dev libpugixml-dev libyaml-cpp-dev nlohmann-json3-dev libopencv-dev
  libgtest-dev googletest libbenchmark-dev ccache python3-venv clang-format
  rviz librviz-dev qtbase5-dev xvfb imagemagick xdotool
)
PACKAGES+=("$@")  # extra packages a caller needs (scripts/fuzz.sh: clang and libFuzzer's runtime)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install_deps: all ${#PACKAGES[@]} Debian packages present"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then SUDO="sudo"; else
    echo "install_deps: not root and no sudo; install these packages: ${missing[*]}" >&2
    exit 1
  fi
fi
echo "install_deps: installing ${#missing[@]} package(s): ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
