# NOT malformed: the two-DOF skeleton (slew + lift) the malformed fixtures are built from.
# A control case: it must load and decompose cleanly, so each fixture fails for its own
# mistake only.
name: baseline_ok
links:
  - include: ../../../variants/modules/links/hiab033_column.yaml
  - include: ../../../variants/modules/links/hiab033_lift_boom.yaml
actuators:
  - include: ../../../variants/modules/actuators/hiab033_slew_rack_and_pinion.yaml
  - include: ../../../variants/modules/actuators/hiab033_lift_cylinder.yaml
