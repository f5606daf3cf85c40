# Quarter car (Appendix D) on the pseudo-random road at 50 km/h, switched state feedback
# b = 2.5, z1 = z2 = 0 (thesis §5.3, Tables 5.1-5.2); variants: the other benchmarks.
fdsim:
  parameters: quarter_car_random_50.params.yaml   # the node sections: an rcl parameter file
  description: quarter car, pseudo-random road 50 km/h, switched state feedback (Tables 5.1-5.2)
  duration: 8.0
  variants:
    passive:
      /plant: {quarter_car: {zeta: 0.25}}
      /**/drive: {friction_enabled: false}
      /controller: {law: passive}
    z1:
      /controller: {z1: 0.2}
    z2:
      /controller: {z2: 0.2}
    z1z2:
      /controller: {z1: 0.2, z2: 0.2}
