# Example parameters of one friction-damper drive (fd_drive.core.DriveParams).
# Defaults = thesis Appendix D (model-notes §8). SI units; pressures are gauge [Pa].
# The names are the DriveParams fields. kz is derived: kz = underlap / rated_current
# (1e-4 m per 1 A). Per-corner files may override single values, e.g. mu.
/**/drive:
  ros__parameters:
    # Pump delivery Qp (App. D). In a shared supply it is the flow of the one pump [m^3/s]
    pump_flow: 9.0e-5
    # Relief-valve cracking pressure Pc; 60 bar in App. D and the car tests, 64 bar in §6.2, 10
    # bar in the first bench tests [Pa]
    cracking_pressure: 6.0e+6
    # Relief-valve override krv, Ps = Pc + krv*Qrv; App. D "1e4 bar/(m^3/s)" (0.9 bar override at
    # Qp); 1e10 is the alternative reading [Pa*s/m^3]
    relief_gain: 1.0e+9
    # Supply line volume Vhose; App. D exponent doubtful (1e-5 alternative) [m^3]
    hose_volume: 0.001
    # Hold Ps at the cracking pressure Pc: the thesis model's assumption (§4.2.2, the relief
    # valve always open, so eq 4.30 holds with Ps = Pc). false integrates the physical
    # pump/relief/hose circuit (N27-N32) and warns once if the relief valve closes
    ideal_supply: true
    # Actuator chamber volume Vt incl. damper pipe and hose (App. D); 1e-5 alternative, 2e-6 for
    # the valve alone on the bench [m^3]
    actuator_volume: 0.0001
    # Effective bulk modulus: constant (bulk_modulus), entrained_air (eq. 6.1, fixed air fraction)
    # or dissolving_air (isothermal air going into solution as pressure rises)
    bulk_model: constant
    # Effective (air-laden) bulk modulus B for bulk_model=constant (App. D 5e2 bar) [Pa]
    bulk_modulus: 5.0e+7
    # Bulk modulus of air-free oil (§6.2: 1.6e4 bar) [Pa]
    oil_bulk_modulus: 1.6e+9
    # Effective modulus of the hose walls (eq. 6.1: 8e3 bar) [Pa]
    hose_bulk_modulus: 8.0e+8
    # Free-air volume fraction Vair/Vtot for entrained_air (eq. 6.1 prints 2e-?; 2e-2 with 11 bar
    # air gives B = 5e2 bar) [1]
    air_fraction: 0.02
    # Bulk modulus of the free air for entrained_air (not printed in the thesis; isothermal air
    # near 10 bar) [Pa]
    air_bulk_modulus: 1.1e+6
    # Free-air volume fraction at atmospheric pressure for dissolving_air (team choice, tuned to
    # the 4 Hz bench bandwidth at 10 bar) [1]
    air_fraction_atm: 0.2
    # Gauge pressure at which all free air is in solution for dissolving_air (team choice) [Pa]
    air_dissolve_pressure: 5.0e+6
    # Ambient pressure (gauge -> absolute for the air model) [Pa]
    atmospheric_pressure: 101325.0
    # Orifice discharge coefficient Cq (App. D prints a wrong unit) [1]
    discharge_coefficient: 0.62
    # Spool bore D; the metering width is the full perimeter pi*D [m]
    valve_bore: 0.01
    # Valve underlap u (App. D and §6.2 fit, 0.1 mm); spool travel is +-u [m]
    underlap: 0.0001
    # Use the Eryilmaz-Wilson leakage law for the closing land (N33-N34); false: linear openings
    # u+-z that close completely at |z| = u
    leakage: true
    # Leakage coefficient kls (th. 4.20 illegible; §6.2 fit 1.5, range 0.5-2.5) [1]
    leakage_coefficient: 1.5
    # Oil density rho [kg/m^3]
    oil_density: 870.0
    # Tank (return) pressure PT. The ~2 bar back-pressure of §6.1.3 already comes from the leakage
    # law; set 2e5 only with leakage=false, or it is counted twice [Pa]
    tank_pressure: 0.0
    # Pressure drop below which the square-root orifice law is replaced by a smooth odd cubic
    # (finite Jacobian at dP = 0; numerical choice) [Pa]
    laminar_pressure: 1000.0
    # Spool dynamics: second_order (N35) or static (z = kz*i at once)
    spool_model: second_order
    # Spool natural frequency f_v (App. D; §6.1 measured ~80 Hz with flow) [Hz]
    spool_frequency: 105.0
    # Spool damping ratio zeta_v (App. D) [1]
    spool_damping: 0.6
    # Rated drive signal; kz = underlap/rated_current so that +-rated spans +-u (kz is not in the
    # thesis) [A]
    rated_current: 1.0
    # Total effective pad (actuator) area A [m^2]
    pad_area: 0.000628
    # Friction coefficient (Coulomb level); 0.4 nominal dry, 0.15 lubricated (§6.4) [1]
    mu: 0.4
    # Frictional memory tauL (th. 4.3, §5.6) [s]
    tau_l: 0.04
    # Where tauL acts: normal_force (reading (a), eq 4.3 as OCR'd, Fn(t-tauL)*sgn(v(t)),
    # strictly dissipative; the default: it reproduces more of the thesis's stated findings),
    # velocity_sign (reading (b), the lag of the friction force behind the velocity of §2.8.2,
    # §5.6, §6.4: Fn(t) with the velocity memory sign_memory) or both (Fn(t-tauL) and it)
    friction_memory: normal_force
    # Velocity memory of velocity_sign / both: lag (tauL*dw/dt = mu*sgn(v) - w, Fd = -Fn*w; §5.6
    # "behaves approximately as a first order lag"; dissipative on every sinusoid) or delay
    # (transport delay sgn(v(t-tauL)); feeds energy into modes near 1/(2 tauL) = 12.5 Hz)
    sign_memory: lag
    # Friction law: coulomb (N23), stribeck (th. 2.44 scaled by Fn) or seven_parameter (N24-N26
    # scaled by Fn; tauL acts on the Stribeck term only)
    friction_model: coulomb
    # Static (breakaway) friction coefficient for stribeck / seven_parameter (not in the thesis)
    # [1]
    mu_static: 0.5
    # Stribeck velocity v_s (not in the thesis) [m/s]
    stribeck_velocity: 0.01
    # Stribeck exponent delta (stribeck model) [1]
    stribeck_exponent: 2.0
    # Viscous friction k_v for stribeck / seven_parameter [N*s/m]
    viscous_coefficient: 0.0
    # Pre-sliding (tangential) stiffness k_tang of seven_parameter (not in the thesis) [N/m]
    tangential_stiffness: 200000.0
    # Rising-static-friction time constant gamma of seven_parameter [s]
    dwell_time_constant: 0.1
    # Sign smoothing: sgn(v) -> tanh(v/v_eps); 0 = exact sgn with sgn(0) = 0 [m/s]
    v_eps: 0.0
    # Largest internal integration step; advance(dt) uses ceil(dt/max_substep) equal substeps (the
    # pressure step is linearly implicit, so any value is stable) [s]
    max_substep: 0.0001
