# The main job: 7-DOF car on the thesis pseudo-random road at 50 km/h (rear wheels delayed by
# wheelbase/V), multivariable balance logic at all four corners (thesis §7.4, Table 7.1).
fdsim:
  parameters: full_car_random_50.params.yaml   # the node sections: an rcl parameter file
  description: full car, pseudo-random road 50 km/h, multivariable balance logic (Table 7.1)
  duration: 8.0
  seed: 1
  exchange_rate: 500.0
  controller_rate: 100.0
  variants:
    passive:   # the thesis's passive benchmark: c = 400 N s/m at all corners, no friction pads
      /plant: {full_car: {c_corner: [400.0, 400.0, 400.0, 400.0]}}
      /**/drive: {friction_enabled: false}
      /controller: {law: passive}
