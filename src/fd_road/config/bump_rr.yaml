# Half-sine bump at the rear-right wheel only (th. 7.4, model-notes N21): 5 cm high, 0.5 m
# long, at 20 km/h. literal reading (§5.3, "half a sinusoid having a frequency of 11.11 Hz"):
# Tb = 0.045 s, which the passive bump peaks support; geometric: Tb = 0.5 / 5.556 = 0.09 s.
road:
  ros__parameters:
    mode: bump
    speed: 5.555555555555555      # 20 km/h [m/s]
    bump_height: 0.05             # [m]
    bump_length: 0.5              # [m]
    bump_reading: literal
    bump_start: 1.0               # [s]
    bump_corners: rr
    bump_follow: false
    enforce_limits: true
