# Balance logic (th. 5.1, N53) on the quarter car at the rear-right corner (the plant's default
# quarter-car corner, index 3). Thesis benchmark b = 2.5 (b*mu = 1 with mu = 0.4).
# Units in the comments (SI). Unlisted parameters keep their defaults (see README table).
controller:
  ros__parameters:
    law: balance_logic
    corners: [0.0, 0.0, 0.0, 1.0]       # FL, FR, RL, RR: only RR controlled
    b: 2.5                              # [-]
    ks: 12000.0                         # [N/m]  App. D quarter car
    m1: 165.0                           # [kg]
    mu_assumed: 0.4                     # [-]
    rate: 100.0                         # [Hz]   App. C
    velocity_filter: none               # backward difference only, as in the thesis
    filter_cutoff: 20.0                 # [Hz]   used by first_order / butterworth2
    dead_band_x: 0.0                    # [m]    §5.4 pilot rig used 3 % of full scale
    dead_band_v: 0.0                    # [m/s]
    dead_band_logic: and
    dither_amplitude: 0.0               # [A]    off
    current_saturation: 0.0             # [A]    0 = drive rated current
    signal_chain: project              # thesis: ideal velocity (§4.2.3) + linear map (§8.2.2)
    velocity_source: auto              # plant: velocity transducer (§5.4), ideal rate from plant/state
    use_inverse_map: true
