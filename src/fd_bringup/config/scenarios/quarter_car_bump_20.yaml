# Quarter car (Appendix D) over the 5 cm x 0.5 m bump at 20 km/h, switched state feedback
# b = 2.5, z1 = z2 = 0 (thesis §5.3, Table 5.3); variants: the other benchmarks.
fdsim:
  description: quarter car, bump 5 cm x 0.5 m at 20 km/h, switched state feedback (Table 5.3)
  duration: 3.0
  variants:
    passive:
      plant: {quarter_car: {zeta: 0.25}}
      drive: {friction_enabled: false}
      controller: {law: passive}
    z1:
      controller: {z1: 0.2}
    z2:
      controller: {z2: 0.2}
    z1z2:
      controller: {z1: 0.2, z2: 0.2}
road:
  # bump_reading literal: half a sine of V/L = 11.11 Hz, 0.045 s (§5.3); chosen by the passive
  # bump peaks (Tables 5.3, 7.2), the alternative is geometric (0.09 s over the 0.5 m)
  ros__parameters: {mode: bump, speed: 5.5556, bump_height: 0.05, bump_length: 0.5,
                    bump_reading: literal, bump_corners: rr, bump_start: 0.5}
plant:
  ros__parameters:
    model: quarter_car
    # residual viscous damping at the friction corner: 0.4 x the passive 0.25 (§4.4)
    quarter_car: {zeta: 0.1, corner: 3}
controller:
  ros__parameters: {law: switched_state_feedback, b: 2.5, z1: 0.0, z2: 0.0, ks: 12000.0,
                    m1: 165.0, corners: [0.0, 0.0, 0.0, 1.0]}
