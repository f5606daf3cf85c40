# 5 cm x 0.5 m half-sine bump under the rear-right wheel only, 20 km/h (thesis §7.4, Table 7.2).
fdsim:
  description: full car, 5 cm bump under the rear-right wheel at 20 km/h (Table 7.2)
  duration: 3.0
  seed: 1
  variants:
    passive:
      plant: {full_car: {c_corner: [400.0, 400.0, 400.0, 400.0]}}
      drive: {friction_enabled: false}
      controller: {law: passive}
road:
  ros__parameters: {mode: bump, speed: 5.5556, bump_height: 0.05, bump_length: 0.5,
                    bump_corners: rr, bump_start: 0.5, bump_follow: false}
plant:
  ros__parameters:
    model: full_car
    full_car: {c_corner: [0.0, 0.0, 0.0, 0.0]}
controller:
  ros__parameters: {law: multivariable, b_mv: 2.5}
