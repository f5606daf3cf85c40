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
    full_car: {c_corner: [0.0, 0.0, 0.0, 0.0]}
controller:
  ros__parameters: {law: multivariable, b_mv: 2.5}
