# The car tests of chapter 6: single rear-right wheel sinusoid of 7 mm, stepped 1-5 Hz, supply
# 60 bar, 100 Hz sampling, balance logic b = 2.5 at the instrumented rear-right corner only.
fdsim:
  parameters: car_rr_sine_7mm.params.yaml   # the node sections: an rcl parameter file
  description: car test (ch. 6), rear-right wheel sine 7 mm stepped 1-5 Hz, balance logic
  duration: 10.0
  variants:
    passive:
      /plant: {full_car: {c_corner: [400.0, 400.0, 400.0, 400.0]}}
      /**/drive: {friction_enabled: false}
      /controller: {law: passive}
    lubricated:   # the seal failure of §6.4: mu 0.15 on the pad
      /**/drive: {mu: 0.15}
