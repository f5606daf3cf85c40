# Pure roll on the four-poster: left +2 cm sin, right -2 cm sin (thesis §7.4, figures 7.5-7.8).
fdsim:
  parameters: full_car_roll_sine_2cm.params.yaml   # the node sections: an rcl parameter file
  description: full car, four-poster roll sine 2 cm at 1.5 Hz (figs 7.5-7.8)
  duration: 8.0
  variants:
    passive:
      /plant: {full_car: {c_corner: [400.0, 400.0, 400.0, 400.0]}}
      /**/drive: {friction_enabled: false}
      /controller: {law: passive}
