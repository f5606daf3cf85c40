# Road displacement under each tyre, corner order FL, FR, RL, RR.
std_msgs/Header header   # stamp = time the profile applies to (sim or wall time)
uint64 step              # exchange-step index (lockstep barrier key); 0 in realtime mode start
float64[4] z0            # road displacement, positive up [m]
float64[4] z0_dot        # road vertical velocity [m/s]
