# 5 cm x 0.5 m half-sine bump under the rear-right wheel only, 20 km/h (thesis §7.4, Table 7.2).
fdsim:
  parameters: full_car_bump_rr_20.params.yaml   # the node sections: an rcl parameter file
  description: full car, 5 cm bump under the rear-right wheel at 20 km/h (Table 7.2)
  duration: 3.0
  seed: 1
  variants:
    passive:
      /plant: {full_car: {c_corner: [400.0, 400.0, 400.0, 400.0]}}
      /**/drive: {friction_enabled: false}
      /controller: {law: passive}
