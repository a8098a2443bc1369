# Flagship variant: fixed-base 3-DOF Hiab 033-class loader-crane arm in 3-D.
# Slew by a hydraulic rack-and-pinion (P-II), lift and tilt by cylinders through triangle
# mechanisms; NG6 servo valves; supply 20 MPa. Parameters: HYDRAULIC_CRANE_PARAMETERS.md
# and PAPER_RESULTS.md (representative, not a certificate of a particular machine).
name: hiab033_arm
description: Hiab 033-class loader crane arm, slew + lift + tilt, fixed base
base: {include: modules/base/fixed_z_up.yaml}
hydraulics:
  supply_pressure: 20.0e6
  tank_pressure: 0.0
control:
  rate_hz: 1000.0
  force_derivative_filter_hz: 8.0
links:
  - include: modules/links/hiab033_column.yaml
  - include: modules/links/hiab033_lift_boom.yaml
  - include: modules/links/hiab033_tilt_boom.yaml
actuators:
  - include: modules/actuators/hiab033_slew_rack_and_pinion.yaml
  - include: modules/actuators/hiab033_lift_cylinder.yaml
  - include: modules/actuators/hiab033_tilt_cylinder.yaml
