# Hydraulic state of one corner's drive.
std_msgs/Header header
uint64 step                  # exchange-step index
float64 supply_pressure      # supply-line pressure Ps [Pa]
float64 actuator_pressure    # actuator chamber pressure PA [Pa]
float64 spool_position       # valve spool position z, positive opens supply to actuator [m]
float64 current              # solenoid current applied [A] (-rated current in the safe state)
float64 flow_supply          # Q1, supply -> actuator through the valve [m^3/s]
float64 flow_tank            # Q3, actuator -> tank through the valve [m^3/s]
float64 flow_relief          # Qrv, through the relief valve [m^3/s]
float64 hydraulic_power      # pump flow x supply pressure [W]
bool safe_state              # true when the drive vents (valve at -rated current: the chamber
                             # drains, no normal force) after a stale command or a fault
