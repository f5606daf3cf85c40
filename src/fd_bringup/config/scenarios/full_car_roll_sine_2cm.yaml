# Pure roll on the four-poster: left +2 cm sin, right -2 cm sin (thesis §7.4, figures 7.5-7.8).
fdsim:
  description: full car, four-poster roll sine 2 cm at 1.5 Hz (figs 7.5-7.8)
  duration: 8.0
  variants:
    passive:
      plant: {full_car: {c_corner: [400.0, 400.0, 400.0, 400.0]}}
      drive: {friction_enabled: false}
      controller: {law: passive}
road:
  ros__parameters: {mode: four_poster, pattern: roll, amplitude: 0.02, frequency: 1.5}
plant:
  ros__parameters:
    model: full_car
    # residual viscous damping at the friction corners: 0.4 x the passive 400 N s/m, the
    # ratio of §4.4 (zeta 0.1 against 0.25), one reading for both car models
    full_car: {c_corner: [160.0, 160.0, 160.0, 160.0]}
controller:
  ros__parameters: {law: multivariable, b_mv: 2.5}
