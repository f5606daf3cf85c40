# Road-following sinusoid of 2 cm: front wheels A sin(2 pi f t), rear wheels delayed by
# wheelbase/V; left = right, so no roll (thesis eq 7.9-7.10, figures 7.1-7.4).
fdsim:
  parameters: full_car_road_sine_2cm.params.yaml   # the node sections: an rcl parameter file
  description: full car, road-following sine 2 cm at 1.5 Hz, 50 km/h (figs 7.1-7.4)
  duration: 8.0
  variants:
    passive:
      /plant: {full_car: {c_corner: [400.0, 400.0, 400.0, 400.0]}}
      /**/drive: {friction_enabled: false}
      /controller: {law: passive}
