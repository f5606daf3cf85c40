# Pseudo-random multiharmonic road at 50 km/h (thesis eq. 5.12, model-notes N18-N20).
# C, n and N are not thesis data: the defaults give a road RMS of 1.88 cm at 50 km/h
# (see RoadParams docstring). Front wheels z0(t), rear wheels z0(t - T), left = right.
road:
  ros__parameters:
    mode: pseudo_random
    speed: 13.888888888888889     # 50 km/h [m/s]
    wheelbase: 4.229              # literal a + b of Appendix D [m] (model-notes 2.5)
    rear_before_arrival: steady
    roughness_c: 3.89e-6          # [m] for n = 2
    roughness_n: 2.0
    harmonic_df: 0.25             # [Hz] (th. 5.12)
    harmonics: 100                # top line at 25 Hz
    seed: 0
    limit_displacement: 0.125     # rig stroke +-125 mm [m]
    limit_frequency: 25.0         # rig bandwidth [Hz]
    enforce_limits: true
