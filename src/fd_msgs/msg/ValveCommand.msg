# Solenoid drive current of one corner's proportional valve.
std_msgs/Header header
uint64 step              # exchange-step index of the controller sample
float64 current          # solenoid current [A]; positive opens supply to the actuator
float64 normal_force_demand  # normal-force demand behind the current, for analysis [N]
