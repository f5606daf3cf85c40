# What the controller decided at one sample, for analysis. Corner order FL, FR, RL, RR.
std_msgs/Header header
uint64 step                  # exchange-step index of the sample
string law                   # active control law
bool[4] active               # structure on (normal force demanded) at each corner
float64[4] surface           # switching function value per corner (law-dependent unit)
float64[4] normal_force_demand  # [N]
float64[4] current           # valve current commanded [A]
float64[4] x                 # working space used [m]
float64[4] x_dot             # working-space rate estimate used [m/s]
bool inputs_stale            # true when working spaces are stale and the demand is zero
