# Quarter car, Appendix D values (zeta 0.25 passive; 0.1 = 0.4 x 0.25 at a friction corner,
# the residual viscous damping of §4.4).
# Parameters are <group>.<field>; units in the comments (SI).
plant:
  ros__parameters:
    model: quarter_car
    quarter_car:
      m1: 165.0                         # [kg]
      m2: 20.0                          # [kg]
      ks: 12000.0                       # [N/m]
      kt: 148000.0                      # [N/m]
      zeta: 0.25                        # [1]
      c0: 0.0                           # [N*s/m]
      corner: 3
      tyre_model: linear                # thesis: bilateral tyre; unilateral = lift-off
      substeps: 1
      integrator: exact
    sensor:
      enabled: false
      full_scale: 0.05                  # [m]
      bits: 12
      noise_std: 0.0                    # [m]
      sample_rate: 100.0                # [Hz]
