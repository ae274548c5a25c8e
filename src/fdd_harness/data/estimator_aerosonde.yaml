# The estimator's own onboard model of the aircraft: Beard and McLain, "Small Unmanned
# Aircraft" (2012), Aerosonde column (method's aircraft-notes.md, column M), per radian.
# Never read from the JSBSim aircraft; the differences are deliberate (docs/estimator.md).
mass_kg: 13.5
jx_kgm2: 0.8244
jy_kgm2: 1.135
jz_kgm2: 1.759
jxz_kgm2: 0.1204
wing_area_m2: 0.55
span_m: 2.8956
chord_m: 0.18994
# Constant density: ISA at the 300 m operating altitude (Beard's 1.2682 would put a 6.6 %
# lift error on the model at any altitude).
rho_kgm3: 1.1901
gravity_mps2: 9.80665
CL0: 0.23
CLalpha: 5.61
CLq: 7.95
CLde: 0.13
CDp: 0.043
CDde: 0.0135
oswald_e: 0.9
CY0: 0.0
CYbeta: -0.98
CYp: 0.0
CYr: 0.0
CYda: 0.075
CYdr: 0.19
Cl0: 0.0
Clbeta: -0.13
Clp: -0.51
Clr: 0.25
Clda: 0.17
Cldr: 0.0024
Cm0: 0.135       # AeroSim's value: Beard's 0.0135 does not trim near the AeroSim elevator
Cmalpha: -2.74
Cmq: -38.21
Cmde: -0.99
Cn0: 0.0
Cnbeta: 0.073
Cnp: -0.069      # Beard lists +0.069, most likely a slip; the usual sign is negative
Cnr: -0.095
Cnda: -0.011
Cndr: -0.069
# Thrust from throttle and airspeed: T = eta * throttle * P_max / max(Va, Va_min).
max_power_w: 6000.0
propulsive_efficiency: 0.70
thrust_min_airspeed_mps: 10.0
