# The car tests of chapter 6: single rear-right wheel sinusoid of 7 mm, stepped 1-5 Hz, supply
# 60 bar, 100 Hz sampling, balance logic b = 2.5 at the instrumented rear-right corner only.
fdsim:
  description: car test (ch. 6), rear-right wheel sine 7 mm stepped 1-5 Hz, balance logic
  duration: 10.0
  variants:
    passive:
      plant: {full_car: {c_corner: [400.0, 400.0, 400.0, 400.0]}}
      drive: {friction_enabled: false}
      controller: {law: passive}
    lubricated:   # the seal failure of §6.4: mu 0.15 on the pad
      drive: {mu: 0.15}
road:
  ros__parameters: {mode: sine_sweep, pattern: single, single_corner: rr, amplitude: 0.007,
                    sweep_kind: stepped, sweep_steps: [1.0, 2.0, 3.0, 4.0, 5.0],
                    sweep_dwell: 2.0}
plant:
  ros__parameters:
    model: full_car
    # the friction damper replaces the RR shock; 160 N s/m = its residual viscous damping
    # (0.4 x 400, the ratio of §4.4)
    full_car: {c_corner: [400.0, 400.0, 400.0, 160.0]}
drive:
  ros__parameters: {friction_enabled: false}
/rr/drive:
  ros__parameters: {friction_enabled: true}
controller:
  ros__parameters: {law: balance_logic, b: 2.5, ks: 19000.0, m1: 255.0,
                    corners: [0.0, 0.0, 0.0, 1.0]}
