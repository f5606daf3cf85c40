# Friction force of one corner's pad, acting on the body corner (reaction on the wheel).
std_msgs/Header header
uint64 step              # exchange-step index
float64 friction_force   # force on the body corner, positive up [N]; dissipative: friction_force * x_dot <= 0
float64 normal_force     # pad normal force [N], >= 0
