# ROS 2 parameters of scenario quarter_car_random_50 (its fdsim section is quarter_car_random_50.yaml), keyed
# as rcl reads them: /**/drive is every drive, /rr/drive one, so the file works
# as it is with `--ros-args --params-file`.
/road:
  # chapter 5's road (Tables 5.1-5.2, input RMS 1.88 cm): the fd_road defaults, C, n = 1.3 and
  # 21 lines (to 5.25 Hz) calibrated to the thesis's passive quarter-car row
  ros__parameters: {mode: pseudo_random, speed: 13.8889, roughness_c: 4.0666e-5,
                    roughness_n: 1.3, harmonics: 21}
/plant:
  ros__parameters:
    model: quarter_car
    # residual viscous damping at the friction corner: 0.4 x the passive 0.25 (§4.4)
    quarter_car: {zeta: 0.1, corner: 3}
/controller:
  ros__parameters: {law: switched_state_feedback, b: 2.5, z1: 0.0, z2: 0.0, ks: 12000.0,
                    m1: 165.0, corners: [0.0, 0.0, 0.0, 1.0]}
