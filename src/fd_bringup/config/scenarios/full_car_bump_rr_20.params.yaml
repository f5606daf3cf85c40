# ROS 2 parameters of scenario full_car_bump_rr_20 (its fdsim section is full_car_bump_rr_20.yaml), keyed
# as rcl reads them: /**/drive is every drive, /rr/drive one, so the file works
# as it is with `--ros-args --params-file`.
/road:
  # bump_reading literal: half a sine of V/L = 11.11 Hz, 0.045 s (§5.3); chosen by the passive
  # bump peaks (Tables 5.3, 7.2), the alternative is geometric (0.09 s over the 0.5 m)
  ros__parameters: {mode: bump, speed: 5.5556, bump_height: 0.05, bump_length: 0.5,
                    bump_reading: literal, bump_corners: rr, bump_start: 0.5, bump_follow: false}
/plant:
  ros__parameters:
    model: full_car
    # residual viscous damping at the friction corners: 0.4 x the passive 400 N s/m, the
    # ratio of §4.4 (zeta 0.1 against 0.25), one reading for both car models
    full_car: {c_corner: [160.0, 160.0, 160.0, 160.0]}
/controller:
  ros__parameters: {law: multivariable, b_mv: 2.5}
