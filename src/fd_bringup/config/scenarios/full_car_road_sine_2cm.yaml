# Road-following sinusoid of 2 cm: front wheels A sin(2 pi f t), rear wheels delayed by
# wheelbase/V; left = right, so no roll (thesis eq 7.9-7.10, figures 7.1-7.4).
fdsim:
  description: full car, road-following sine 2 cm at 1.5 Hz, 50 km/h (figs 7.1-7.4)
  duration: 8.0
  variants:
    passive:
      plant: {full_car: {c_corner: [400.0, 400.0, 400.0, 400.0]}}
      drive: {friction_enabled: false}
      controller: {law: passive}
road:
  ros__parameters: {mode: road_sine, amplitude: 0.02, frequency: 1.5, speed: 13.8889,
                    wheelbase: 4.229}
plant:
  ros__parameters:
    model: full_car
    # residual viscous damping at the friction corners: 0.4 x the passive 400 N s/m, the
    # ratio of §4.4 (zeta 0.1 against 0.25), one reading for both car models
    full_car: {c_corner: [160.0, 160.0, 160.0, 160.0]}
controller:
  ros__parameters: {law: multivariable, b_mv: 2.5}
