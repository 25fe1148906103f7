# Sourced by the pldm scripts: environment every build, run and test needs.
# ROS 1's Python tools exist only for Debian's /usr/bin/python3; pyenv shims must not come first.
export PATH=/usr/bin:/bin:/usr/sbin:/sbin:$PATH
export ROS_HOSTNAME=localhost
export ROS_MASTER_URI=http://localhost:11311
PLDM_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
PLDM_BUILD_DIR="${PLDM_BUILD_DIR:-$PLDM_ROOT/build}"
pldm_sudo() { if [ "$(id -u)" -eq 0 ]; then "$@"; else sudo "$@"; fi; }
# Sources the catkin devel space (it breaks under `set -u`).
# An in-repo build/ keeps its devel space at <repo>/devel (rosrun skips <package>/build/); others inside the build dir.
pldm_devel_dir() { if [ "$PLDM_BUILD_DIR" = "$PLDM_ROOT/build" ]; then echo "$PLDM_ROOT/devel"; else echo "$PLDM_BUILD_DIR/devel"; fi; }
pldm_source_devel() { set +u; source "$(pldm_devel_dir)/setup.bash"; set -u; }
