# Smoke-test set: 5 x 10 episodes x 100 steps = 5k transitions (seconds to generate).
# Reference: pldm_envs/diverse_maze data_generation/generate_data.py (UniformDataGenerator), docs/reference_implementation.md section 5.4.
env: point_maze                 # pldm_generate takes the environment from here
name: maze_5maps_tiny
layouts: ../layouts/train_5.yaml   # layout file, relative to this file
num_layouts: 0               # first N layouts of the file (0 = all)
transitions: 5000               # agent steps in total; must split into whole episodes, the same number per layout
episode_length: 100           # agent steps per episode (101 states), reference episode_length 100
seed: 0
start_jitter: 0.1             # d4rl reset: qpos = open cell index + U(-0.1, 0.1) (0.2 off the true cell centre)
max_start_speed: 5.0          # initial |qvel| ~ U[0, 5], uniform angle (uniform norm, not uniform in the disk)
max_action_norm: 1.0          # every step a fresh action, |a| ~ U[0, 1], uniform angle (resample_every 1)
store_images: false           # frames are re-rendered from the states on load (12.4 GB per 1M set otherwise)
max_image_gib: 2.0            # store_images refuses sets whose frames exceed this
batch_envs: 256               # environments stepped together (does not change the data)
physics:                      # d4rl point maze (maze_model.py), ActionRepeatWrapper(4)
  timestep: 0.01
  damping: 1.0
  gear: 100.0
  agent_radius: 0.1
  max_velocity: 5.0
  action_repeat: 4
  success_distance: 0.5
  max_steps: 200
render:                       # reference camera: 500 px frame, centre crop 346, PIL bilinear -> 64
  backend: fast               # fast (MuJoCo-rendered sprite + background) | mujoco (every frame through OSMesa)
  full_size: 500
  crop: 346
  out: 64
  fovy_deg: 45.0
  lookat_x: 3.5
  lookat_y: 3.5
  distance: 0.0               # 0 = the model's stat.extent (what mujoco_py uses)
  offsamples: 4               # MuJoCo's default MSAA
  sprite_phases: 4            # fast renderer sub-pixel phases per axis
