# 7-DOF ride model, Appendix D values, literal a/b reading (preset orion_literal).
# For reading A (a to the front axle, 2.5 m wheelbase) set b: 1.475, wheelbase_for_delay: 2.5.
# Parameters are <group>.<field>; units in the comments (SI).
plant:
  ros__parameters:
    model: full_car
    full_car:
      m: 1020.0                         # [kg]
      m1: 14.17                         # [kg]
      m2: 50.0                          # [kg]
      j_alpha: 1859.0                   # [kg*m^2]
      j_beta: 471.0                     # [kg*m^2]
      j_beta_ax: 5.343                  # [kg*m^2]
      k1: 22000.0                       # [N/m]
      k2: 19000.0                       # [N/m]
      k0: 148000.0                      # [N/m]
      # [N*s/m] passive 400; a friction corner keeps 160 (0.4 x 400: orion_literal_controlled)
      c_corner: [400.0, 400.0, 400.0, 400.0]
      c0: 20.0                          # [N*s/m]
      a: 1.025                          # [m]
      b: 3.204                          # [m]
      track_front: 1.462                # [m]
      track_rear: 1.462                 # [m]
      wheelbase_for_delay: 4.229        # [m]
      tyre_model: linear                # thesis: bilateral tyre; unilateral = lift-off
      substeps: 1
      integrator: exact
    sensor:
      enabled: false
      full_scale: 0.05                  # [m]
      bits: 12
      noise_std: 0.0                    # [m]
      sample_rate: 100.0                # [Hz]
