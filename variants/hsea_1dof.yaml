# The 1-DOF hydraulic series elastic actuator rig of P-V and P-VI: a 200 kg load on a
# horizontal rail pushed by a phi 32/18-400 cylinder through a spring with a pretension
# zone; VDC inner loop (load object, spring, piston, cylinder) with the impedance law of
# P-VI eq. 37 as the load's required velocity. The load's environment cut is a passive
# contact, an assumption of the certificate. variants/linear/hsea_1dof_linear.yaml is the
# same rig with the P-V linear controller.
name: hsea_1dof
description: 1-DOF hydraulic series elastic actuator, 200 kg load, VDC + impedance (P-VI)
base: {include: modules/base/fixed_z_up.yaml}
hydraulics:
  supply_pressure: 20.0e6
  tank_pressure: 0.0
control:
  rate_hz: 1000.0
  force_derivative_filter_hz: 8.0
links:
  - include: modules/links/hsea_load.yaml
actuators:
  - include: modules/actuators/hsea_series_elastic.yaml
controller: vdc
