# Quarter car (Appendix D) on the pseudo-random road at 50 km/h, switched state feedback
# b = 2.5, z1 = z2 = 0 (thesis §5.3, Tables 5.1-5.2); variants: the other benchmarks.
fdsim:
  description: quarter car, pseudo-random road 50 km/h, switched state feedback (Tables 5.1-5.2)
  duration: 8.0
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
  # chapter 5's road (Tables 5.1-5.2, input RMS 1.88 cm): the fd_road defaults, C, n = 1.3 and
  # 21 lines (to 5.25 Hz) calibrated to the thesis's passive quarter-car row
  ros__parameters: {mode: pseudo_random, speed: 13.8889, roughness_c: 4.0666e-5,
                    roughness_n: 1.3, harmonics: 21}
plant:
  ros__parameters:
    model: quarter_car
    # residual viscous damping at the friction corner: 0.4 x the passive 0.25 (§4.4)
    quarter_car: {zeta: 0.1, corner: 3}
controller:
  ros__parameters: {law: switched_state_feedback, b: 2.5, z1: 0.0, z2: 0.0, ks: 12000.0,
                    m1: 165.0, corners: [0.0, 0.0, 0.0, 1.0]}
