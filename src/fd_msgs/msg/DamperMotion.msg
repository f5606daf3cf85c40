# True relative motion of one corner's damper (for its drive).
std_msgs/Header header
uint64 step              # exchange-step index
float64 x                # working space, positive in extension [m]
float64 x_dot            # working-space rate [m/s]
