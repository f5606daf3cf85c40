# Measured working spaces (suspension deflections), corner order FL, FR, RL, RR.
std_msgs/Header header
uint64 step              # exchange-step index
float64[4] x             # measured working space x = z_body - z_unsprung, positive in extension [m]
bool[4] valid            # false where the sensor reports no reading (dropout); x is then the last held value
