# Pseudo-random multiharmonic road at 50 km/h (thesis eq. 5.12, model-notes N18-N20).
# C, n and N are not legible in the thesis: they were calibrated to its passive results
# (chapter 5: road RMS 1.88 cm at 50 km/h, see the RoadParams docstring; chapter 7's road is
# C = 4.8788e-6 with 100 lines). Front wheels z0(t), rear wheels z0(t - T), left = right.
road:
  ros__parameters:
    mode: pseudo_random
    speed: 13.888888888888889     # 50 km/h [m/s]
    wheelbase: 4.229              # literal a + b of Appendix D [m] (model-notes 2.5)
    rear_before_arrival: steady
    roughness_c: 4.0666e-5        # [m^(3-n)] RMS 1.88 cm (Tables 5.1-5.2)
    roughness_n: 1.3              # calibrated to the passive quarter car and 7-DOF car
    harmonic_df: 0.25             # [Hz] (th. 5.12)
    harmonics: 21                 # top line at 5.25 Hz (chapter 7: 100, to 25 Hz)
    seed: 0
    limit_displacement: 0.125     # rig stroke +-125 mm [m]
    limit_frequency: 25.0         # rig bandwidth [Hz]
    enforce_limits: true
