# point_maze_sim parameters (private, ~). The map frame is MuJoCo's world frame (metres): cell (i, j) of the layout
# is centred at (i + 1, j + 1), and the agent's map position is qpos + 1.2 (d4rl's body offset, docs/envs/point_maze.md).
rate: 25.0              # agent steps per second; 25 is real time (one step = 4 physics steps of 0.01 s)
command_timeout: 0.5    # watchdog, seconds: no cmd_accel for this long and the agent is braked to rest
render_backend: fast    # fast (MuJoCo-rendered sprite + background, microseconds) | mujoco (OSMesa every frame)
layout: ""              # a layout string (6x6 key or compact "OOOO/#O#O/#O#O/OOOO"); empty: layout_set/layout_index
layout_set: eval_40     # a file of config/point_maze/layouts/ (train_5 .. train_40, eval_40)
layout_index: 4         # eval_40 #4, "OOOO/#O#O/#O#O/OOOO" (held out from every training set)
# start_x, start_y: the reset position (map, m); unset = the centre of the layout's first open cell
map_frame: map
odom_frame: odom
base_frame: base_link
