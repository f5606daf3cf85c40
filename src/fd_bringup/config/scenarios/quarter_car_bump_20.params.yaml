# ROS 2 parameters of scenario quarter_car_bump_20 (its fdsim section is quarter_car_bump_20.yaml), keyed
# as rcl reads them: /**/drive is every drive, /rr/drive one, so the file works
# as it is with `--ros-args --params-file`.
/road:
  # bump_reading literal: half a sine of V/L = 11.11 Hz, 0.045 s (§5.3); chosen by the passive
  # bump peaks (Tables 5.3, 7.2), the alternative is geometric (0.09 s over the 0.5 m)
  ros__parameters: {mode: bump, speed: 5.5556, bump_height: 0.05, bump_length: 0.5,
                    bump_reading: literal, bump_corners: rr, bump_start: 0.5}
/plant:
  ros__parameters:
    model: quarter_car
    # residual viscous damping at the friction corner: 0.4 x the passive 0.25 (§4.4)
    quarter_car: {zeta: 0.1, corner: 3}
/controller:
  ros__parameters: {law: switched_state_feedback, b: 2.5, z1: 0.0, z2: 0.0, ks: 12000.0,
                    m1: 165.0, corners: [0.0, 0.0, 0.0, 1.0]}
