# Quarter car (Appendix D) over the 5 cm x 0.5 m bump at 20 km/h, switched state feedback
# b = 2.5, z1 = z2 = 0 (thesis §5.3, Table 5.3); variants: the other benchmarks.
fdsim:
  parameters: quarter_car_bump_20.params.yaml   # the node sections: an rcl parameter file
  description: quarter car, bump 5 cm x 0.5 m at 20 km/h, switched state feedback (Table 5.3)
  duration: 3.0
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
