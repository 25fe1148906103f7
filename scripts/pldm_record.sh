#!/usr/bin/env bash
# rosbag record into a bag whose folder may not exist yet (roslaunch cannot create folders). Installed as
# `rosrun pldm pldm_record`. Usage: pldm_record OUTPUT.bag TOPIC... ; the ROS arguments roslaunch appends
# (__name:=, __log:=) pass through to the record binary, which is exec'ed so that SIGINT closes the bag.
set -euo pipefail
out="$1"
shift
mkdir -p "$(dirname "$out")"
record="$(catkin_find --first-only rosbag record)"
exec "$record" -O "$out" "$@"
