# Sourced by the end-to-end experiment launch tests (run_experiment.sh, run_maze_experiment.sh): the steps they share.
# Each test gets an empty output folder and its own master on a random port (never 11311), so it meets neither a
# user's roscore nor a test running beside it.

# Empties the output folder $1 (kept in $out) and points ROS at a private master on a random port (kept in $port).
pldm_test_setup() {
  out="$1"
  rm -rf "$out"
  port=$((20000 + RANDOM % 20000))
  export ROS_MASTER_URI=http://localhost:$port ROS_HOSTNAME=localhost
}

# Runs `roslaunch pldm <launch file> output:=$out <args>` for at most $1 s with its log in $out.log; on a failure
# shows the log's tail and exits 1.
pldm_test_launch() {
  local seconds="$1" launch="$2"
  shift 2
  timeout "$seconds" roslaunch -p "$port" pldm "$launch" output:="$out" "$@" > "$out.log" 2>&1 ||
    { tail -40 "$out.log"; echo "roslaunch failed"; exit 1; }
}

# Exits 1 unless the run trained its checkpoint and drew its report.
pldm_test_check_outputs() {
  test -f "$out/model/checkpoint.pt" || { echo "no trained checkpoint"; exit 1; }
  test -f "$out/report.png" || { echo "no report.png"; exit 1; }
}

# Exits 1 unless $out/experiment.bag recorded every topic given.
pldm_test_check_bag() {
  local info topic
  info="$(rosbag info "$out/experiment.bag")"
  for topic in "$@"; do
    grep -q " $topic " <<< "$info" || { echo "$info"; echo "the bag lacks $topic"; exit 1; }
  done
}
