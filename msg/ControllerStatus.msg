# pldm_controller status, published every control tick.
std_msgs/Header header
uint8 MODE_IDLE=0
uint8 MODE_GOAL=1
uint8 MODE_AVOID=2
uint8 mode
string mode_name
bool model_loaded
string checkpoint
# the checkpoint's method: pldm (planned through with MPPI) or a policy (gcbc, gciql, hiql, crl, hilp)
string method
# true once the goal is reached: the probe puts the robot within goal_tolerance of the goal (or, without a probe,
# the latent goal cost is below latent_tolerance)
bool goal_reached
# mean squared latent error between the current and the target observation's latents (NaN when idle)
float64 latent_distance
# distance in metres between the probe's decoded position and the target (NaN without a probe or target pose)
float64 probe_distance
# encode + plan time of the last re-plan, milliseconds
float64 replan_ms
int32 samples
int32 horizon
# control ticks since the target was set
int64 steps
# why the last tick did not control (empty when it did)
string last_error
# a problem that does not stop control by itself, e.g. two publishers on observation (empty when there is none)
string warning
