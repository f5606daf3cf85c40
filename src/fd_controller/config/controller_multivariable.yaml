# Multivariable per-corner law (th. 7.5, N62) on the 7-DOF car, simulated case b = g = 0:
# Fn_j = b_mv*k_j*|x_j| when x_j*x_j_dot < 0. b_mv = 1 is the literal reading (friction
# cancels mu = 40 % of each spring force); set b_mv: 2.5 (= 1/mu) for the balance-logic reading.
# Units in the comments (SI).
controller:
  ros__parameters:
    law: multivariable
    corners: [1.0, 1.0, 1.0, 1.0]       # all four corners controlled
    b_mv: 1.0                           # [-]
    k_corner: [22000.0, 22000.0, 19000.0, 19000.0]  # [N/m] k1, k1, k2, k2 (App. D)
    ks: 20500.0                         # [N/m]  mean corner stiffness (scalar laws only)
    m1: 255.0                           # [kg]   quarter of the body mass (scalar laws only)
    mu_assumed: 0.4                     # [-]
    rate: 100.0                         # [Hz]
    velocity_filter: none
    filter_cutoff: 20.0                 # [Hz]
    signal_chain: project              # thesis: ideal velocity (§4.2.3) + linear map (§8.2.2)
    velocity_source: auto              # plant: velocity transducer (§5.4), ideal rate from plant/state
    use_inverse_map: true
