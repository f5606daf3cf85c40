# ROS 2 parameters of scenario full_car_road_sine_2cm (its fdsim section is full_car_road_sine_2cm.yaml), keyed
# as rcl reads them: /**/drive is every drive, /rr/drive one, so the file works
# as it is with `--ros-args --params-file`.
/road:
  ros__parameters: {mode: road_sine, amplitude: 0.02, frequency: 1.5, speed: 13.8889,
                    wheelbase: 4.229}
/plant:
  ros__parameters:
    model: full_car
    # residual viscous damping at the friction corners: 0.4 x the passive 400 N s/m, the
    # ratio of §4.4 (zeta 0.1 against 0.25), one reading for both car models
    full_car: {c_corner: [160.0, 160.0, 160.0, 160.0]}
/controller:
  ros__parameters: {law: multivariable, b_mv: 2.5}
