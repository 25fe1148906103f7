# Every section fuzz_config reads, each at its defaults or close to them.
env: two_rooms
seed: 3
episode_length: 17
loader: {window: 4, batch_size: 2, shuffle: false, drop_last: true, seed: 1, normalize: false}
geometry: {img_size: 65, border_wall_loc: 5, wall_x: 32, wall_width: 3, door_y: 10, door_space: 4, dot_std: 1.3}
actions: {step_mean: 1.0, step_std: 0.4, step_min: 0.2, step_max: 1.8}
wall_crossing_rate: 0.5
render: {backend: fast, full_size: 500, crop: 346, out: 64}
generator: {interior: 4, open_probability: 0.5, max_path_len: 8}
trials: {candidates: 10, min_dmin: 1, max_dmin: 2}
costs: [{type: goal}]
