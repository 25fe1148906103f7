#!/usr/bin/env bash
# Installs every Debian 12 package pldm needs. Idempotent: re-running only installs what is missing.
# Usage: sudo scripts/install_deps.sh [--rviz]   (or as root)
#   --rviz, or PLDM_INSTALL_RVIZ=1: also install rviz (optional, off by default and in CI: nothing builds or tests
#   against it; it is only for watching the sim and the controller, see docs/ros.md).
set -euo pipefail
export DEBIAN_FRONTEND=noninteractive
# ROS 1's Python tools exist only for Debian's interpreter; pyenv shims must not shadow it.
export PATH=/usr/bin:/bin:/usr/sbin:/sbin:$PATH

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi

PKGS=(
  # toolchain
  build-essential cmake pkg-config git ca-certificates
  # ROS 1 (Debian's ros-core, equal to Noetic's ros_comm) and the pieces ros-core-dev leaves out
  ros-core-dev libtf2-ros-dev libtf2-geometry-msgs-dev librosbag-dev python3-rosbag
  python3-rostest librostest-dev tf2-tools rosbash
  libcv-bridge-dev libimage-transport-dev libdynamic-reconfigure-config-init-mutex-dev
  python3-dynamic-reconfigure python3-actionlib python3-tf2-ros
  # Python message modules: rostopic/rosservice on the pldm interfaces and topics (genpy imports their deps)
  python3-nav-msgs python3-sensor-msgs python3-visualization-msgs python3-std-srvs python3-actionlib-msgs
  colcon python3-colcon-ros python3-colcon-bash
  # core libraries
  libtorch-dev libeigen3-dev libopencv-dev libyaml-cpp-dev libzip-dev libcli11-dev
  libfmt-dev libspdlog-dev nlohmann-json3-dev
  libmujoco-dev libqhull-dev libosmesa6-dev
  # data-parallel training: libtorch's c10d Gloo backend needs Gloo's headers and library
  libgloo-dev
  # OpenMP OpenBLAS: without it libtorch runs on the reference BLAS (5-40x slower). Not the pthread
  # build, which ignores at::set_num_threads and oversubscribes cores.
  libopenblas0-openmp
  # tests, benchmarks, plots
  googletest libgtest-dev libbenchmark-dev python3-matplotlib python3-numpy
  # the clang build: libFuzzer harnesses and the cross-compiler draw check (scripts/fuzz.sh)
  clang libclang-rt-14-dev
  # the one-node Slurm cluster of the sweep test (test/slurm/); its daemons run only inside that test
  slurm-wlm munge
)

WITH_RVIZ="${PLDM_INSTALL_RVIZ:-0}"
for arg in "$@"; do
  case "$arg" in
    --rviz) WITH_RVIZ=1 ;;
    *) echo "[install_deps] unknown argument: $arg (usage: install_deps.sh [--rviz])" >&2; exit 2 ;;
  esac
done
if [ "$WITH_RVIZ" = "1" ]; then
  PKGS+=(rviz)
fi

missing=()
for p in "${PKGS[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ "${#missing[@]}" -gt 0 ]; then
  echo "[install_deps] installing ${#missing[@]} packages: ${missing[*]}"
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
else
  echo "[install_deps] all ${#PKGS[@]} packages already installed"
fi

# If the pthread OpenBLAS is also present it has the higher alternatives priority; pin the OpenMP one.
OMP_BLAS=/usr/lib/x86_64-linux-gnu/openblas-openmp/libblas.so.3
if [ -e "$OMP_BLAS" ]; then
  current=$(readlink -f /etc/alternatives/libblas.so.3-x86_64-linux-gnu 2>/dev/null || true)
  if [ "$current" != "$(readlink -f "$OMP_BLAS")" ]; then
    $SUDO update-alternatives --set libblas.so.3-x86_64-linux-gnu "$OMP_BLAS"
  fi
  OMP_LAPACK=/usr/lib/x86_64-linux-gnu/openblas-openmp/liblapack.so.3
  if [ -e "$OMP_LAPACK" ]; then
    current=$(readlink -f /etc/alternatives/liblapack.so.3-x86_64-linux-gnu 2>/dev/null || true)
    if [ "$current" != "$(readlink -f "$OMP_LAPACK")" ]; then
      $SUDO update-alternatives --set liblapack.so.3-x86_64-linux-gnu "$OMP_LAPACK"
    fi
  fi
fi
echo "[install_deps] done"
