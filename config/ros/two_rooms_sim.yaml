# two_rooms_sim parameters (private, ~). The map frame is REP-103 (x east, y north, metres); pixel (col, row)
# maps to (col * metres_per_pixel, (64 - row) * metres_per_pixel).
rate: 10.0              # steps per second; one step applies one action
metres_per_pixel: 0.1   # the 65 px world spans 6.4 m between the outermost pixel centres
max_step_px: 2.5        # action bound per step (0.25 m at 0.1 m/px; 2.5 m/s at 10 Hz); larger commands are clamped
command_timeout: 0.5    # watchdog, seconds: no cmd_vel for this long and the robot stops
collision: slide        # slide (the evaluation env) or reject (the data generator)
seed: 0                 # slide-collision jitter
start_x: 1.6            # reset position, metres (pixel 16, 32: the left room's centre)
start_y: 3.2
map_frame: map
odom_frame: odom
base_frame: base_link
publish_rgb: true       # also publish `image` (rgb8) for rviz
