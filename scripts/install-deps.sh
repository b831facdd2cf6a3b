#!/usr/bin/env bash
# Installs every Debian 12 package Linework needs to build, test and run.
# Idempotent: packages already present are skipped by apt-get; `apt-get update`
# runs once per call, and only when something is missing.
# Usage: scripts/install-deps.sh            (as root, or with sudo available)
set -euo pipefail

packages=(
  # toolchain and build
  g++ cmake ninja-build ccache pkg-config git
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev
  # models/: geometry, DB files, kinematics, CAD import
  libeigen3-dev libyaml-cpp-dev liborocos-kdl-dev libassimp-dev
  # calibration/ and vision/: OpenCV primitives, Ceres refinement, ViSP tracker and
  # servo, PCL point clouds
  libopencv-dev libceres-dev libvisp-dev libpcl-dev
  # tests/calibration: ViSP's real circle-grid photographs (ViSP-images/calibration)
  visp-images-data
  # sim/: MuJoCo physics, headless OpenGL through EGL (Mesa llvmpipe without a GPU),
  # AprilTag bitmaps for calibration targets
  libmujoco-dev libegl-dev libegl-mesa0 libgl1-mesa-dri libgl-dev libopengl-dev libapriltag-dev
  libqhull-dev  # mujocoConfig.cmake names /usr/include/libqhull_r
  # agents/: ZeroMQ bus
  cppzmq-dev
  # cameras/: GenICam cameras through Aravis; aravis-tools has arv-fake-gv-camera-0.8, the
  # simulated GigE Vision camera the camera tests run
  libaravis-dev aravis-tools
  # apps/, logging, report plots
  libcli11-dev libspdlog-dev libfmt-dev nlohmann-json3-dev gnuplot-nox
  # apps/: `linework calibrate target` writes PDFs through cairo; its tests rasterise them
  # with pdftoppm and read their page size with pdfinfo (poppler-utils)
  libcairo2-dev poppler-utils
  graphviz  # docs/: scripts/make-architecture.sh renders docs/architecture.dot
  # datasets/: ROS 1 bag import and export (rosbag_storage and the message headers)
  librosbag-dev libsensor-msgs-dev libgeometry-msgs-dev
  libboost-dev  # datasets/: Boost.Math chi-square quantiles (linework eval's NEES band)
  # tests/apps/html_report_browser_test: the report.html pages opened in headless Chromium
  # (fonts-liberation: its default sans-serif, a recommends of chromium that apt skips here)
  chromium fonts-liberation
)

if [ "$(id -u)" -eq 0 ]; then
  SUDO=()
elif command -v sudo >/dev/null 2>&1; then
  SUDO=(sudo)
else
  echo "install-deps: run as root or install sudo" >&2
  exit 1
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages already installed"
  exit 0
fi

echo "install-deps: installing ${#missing[@]} package(s): ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
"${SUDO[@]}" apt-get update -qq
for p in "${missing[@]}"; do
  if ! apt-cache show "$p" >/dev/null 2>&1; then
    echo "install-deps: package '$p' is not known to apt (is this Debian 12 with the main archive enabled?)" >&2
    exit 1
  fi
done
if ! "${SUDO[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"; then
  echo "install-deps: apt-get could not install: ${missing[*]}" >&2
  exit 1
fi
echo "install-deps: done"
