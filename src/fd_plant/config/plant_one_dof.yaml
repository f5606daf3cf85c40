# 1-DOF rig of thesis §4.4 (165 kg, 12000 N/m); pilot rig §5.4: m 33, k 2400, zeta 0.2.
# Parameters are <group>.<field>; units in the comments (SI).
plant:
  ros__parameters:
    model: one_dof
    one_dof:
      m: 165.0                          # [kg]
      k: 12000.0                        # [N/m]
      zeta: 0.25                        # [1]
      corner: 3
      substeps: 1
      integrator: exact
    sensor:
      enabled: false
      full_scale: 0.05                  # [m]
      bits: 12
      noise_std: 0.0                    # [m]
      sample_rate: 100.0                # [Hz]
