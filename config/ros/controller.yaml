# pldm_controller parameters (private, ~). The controller's knobs are named as in pldm::control::MpcSettings::params();
# num_samples, horizon, lambda, noise_sigma, replan_every, uncertainty_weight, warm_start, goal_tolerance and
# latent_tolerance (its live knobs, cfg/Controller.cfg) are also dynamic_reconfigure parameters.
rate: 10.0              # control ticks per second (one action per tick)
sim_rate: 10.0          # the simulator's step rate: a planned action (px per step) becomes px * m/px * sim_rate m/s
metres_per_pixel: 0.1   # must equal the simulator's
# The planner knobs num_samples, horizon, lambda, noise_sigma, uncertainty_weight and warm_start are not set here on
# purpose: a checkpoint whose training config names an eval_config (config/two_rooms/train/fast.yaml does) records
# the planner its results were measured with, and the controller plans with it. A knob given as a parameter (or
# launch argument, or changed through dynamic_reconfigure) overrides it. Without a recommended planner the knobs'
# defaults apply: 300 samples, horizon 40, lambda 0.005, noise 5, uncertainty 0, warm start shift.
replan_every: 1         # ticks between re-plans
checkpoint_planner: true  # false: ignore a checkpoint's recommended planner
planner_config: ""      # optional YAML whose planner: section is the base the knobs set override
goal_tolerance: 0.1414  # metres: goal reached when the probe puts the robot this close (sqrt(2) px)
latent_tolerance: 0.05  # without a probe: goal reached below this latent goal cost
stop_when_reached: false  # true: clear the goal once reached; false: keep holding it (as pldm_eval)
observation_timeout: 1.0  # seconds; older observations are not acted on
target_timeout: 1.0     # seconds; a set_avoid_target topic silent this long (once heard) stops control until it speaks
visualize: false        # publish ~rollouts (sampled rollouts through the probe)
visualize_samples: 16   # rollouts decoded per re-plan while visualize is on
threads: 1              # torch threads
render_service: /two_rooms_sim/render_observation
map_frame: map
