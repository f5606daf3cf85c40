# ROS 2 parameters of scenario full_car_random_50 (its fdsim section is full_car_random_50.yaml), keyed
# as rcl reads them: /**/drive is every drive, /rr/drive one, so the file works
# as it is with `--ros-args --params-file`.
/road:
  # chapter 7's own road level (Table 7.1 input RMS 0.71 cm, not chapter 5's 1.88 cm): C and
  # the 100 lines (to 25 Hz) calibrated to the thesis's passive Table 7.1 row (fd_road params)
  ros__parameters: {mode: pseudo_random, speed: 13.8889, wheelbase: 4.229,
                    roughness_c: 4.8788e-6, roughness_n: 1.3, harmonics: 100}
/plant:
  ros__parameters:
    model: full_car
    # residual viscous damping at the friction corners: 0.4 x the passive 400 N s/m, the
    # ratio of §4.4 (zeta 0.1 against 0.25), one reading for both car models
    full_car: {c_corner: [160.0, 160.0, 160.0, 160.0], wheelbase_for_delay: 4.229}
/**/drive:
  ros__parameters: {mu: 0.4}
/controller:
  ros__parameters:
    law: multivariable
    b_mv: 2.5           # 1/mu: the balance-logic reading of th. 7.5 (model-notes §6.3)
    k_corner: [22000.0, 22000.0, 19000.0, 19000.0]
