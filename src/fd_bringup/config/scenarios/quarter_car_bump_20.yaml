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
  ros__parameters: {mode: bump, speed: 5.5556, bump_height: 0.05, bump_length: 0.5,
                    bump_corners: rr, bump_start: 0.5}
plant:
  ros__parameters:
    model: quarter_car
    quarter_car: {zeta: 0.1, corner: 3}   # residual viscous damping when controlled (§4.4)
controller:
  ros__parameters: {law: switched_state_feedback, b: 2.5, z1: 0.0, z2: 0.0, ks: 12000.0,
                    m1: 165.0, corners: [0.0, 0.0, 0.0, 1.0]}
