# ROS 2 parameters of scenario car_rr_sine_7mm (its fdsim section is car_rr_sine_7mm.yaml), keyed
# as rcl reads them: /**/drive is every drive, /rr/drive one, so the file works
# as it is with `--ros-args --params-file`.
/road:
  ros__parameters: {mode: sine_sweep, pattern: single, single_corner: rr, amplitude: 0.007,
                    sweep_kind: stepped, sweep_steps: [1.0, 2.0, 3.0, 4.0, 5.0],
                    sweep_dwell: 2.0}
/plant:
  ros__parameters:
    model: full_car
    # the friction damper replaces the RR shock; 160 N s/m = its residual viscous damping
    # (0.4 x 400, the ratio of §4.4)
    full_car: {c_corner: [400.0, 400.0, 400.0, 160.0]}
/**/drive:
  ros__parameters: {friction_enabled: false}
/rr/drive:
  ros__parameters: {friction_enabled: true}
/controller:
  ros__parameters: {law: balance_logic, b: 2.5, ks: 19000.0, m1: 255.0,
                    corners: [0.0, 0.0, 0.0, 1.0]}
