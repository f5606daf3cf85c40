# Plant state and outputs. Corner order FL, FR, RL, RR.
std_msgs/Header header
uint64 step                  # exchange-step index
string model                 # one_dof | quarter_car | full_car
float64[] q                  # generalised coordinates [m or rad]; full car: z, z5, z6, z_ax, alpha, beta, beta_ax
float64[] q_dot              # their rates [m/s or rad/s]
float64[] q_ddot             # their accelerations [m/s^2 or rad/s^2]
float64[4] working_space     # true working spaces [m] (corners absent in the model are 0)
float64[4] working_space_rate  # [m/s]
float64[4] corner_acc        # body-corner vertical accelerations [m/s^2]
float64[4] unsprung_disp     # unsprung displacements under each corner [m]
float64[4] corner_vel        # absolute vertical body-corner velocities [m/s]
float64[4] unsprung_vel      # absolute vertical unsprung velocities under each corner [m/s]
float64[4] tyre_force        # dynamic tyre forces kt*(z_unsprung - z0) [N]
float64[4] friction_force    # corner friction forces applied over the last step, on the body, positive up [N]
float64[4] road              # road displacement used over the last step [m]
float64 cg_disp              # body displacement at the centre of gravity (heave) [m]
float64 cg_acc               # body acceleration at the centre of gravity [m/s^2]
float64 pitch                # body pitch, positive nose-up [rad] (the thesis's sign: REP 103's
                             # right-hand angle about y-left is -pitch)
float64 roll                 # body roll, positive left side up [rad] (REP 103: about x-forward)
float64 pitch_acc            # [rad/s^2]
float64 roll_acc             # [rad/s^2]
bool[4] friction_stale       # true where that corner's friction input timed out and is taken as 0
