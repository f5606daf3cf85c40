# Four-poster bounce test: all four posts in phase (th. 3.6.3), 7 mm at 2 Hz,
# with a 2 s cosine fade-in.
road:
  ros__parameters:
    mode: four_poster
    pattern: bounce
    amplitude: 0.007              # [m]
    frequency: 2.0                # [Hz]
    phase: 0.0                    # [rad]
    ramp_time: 2.0                # [s]
    limit_displacement: 0.125     # [m]
    limit_frequency: 25.0         # [Hz]
    enforce_limits: true
