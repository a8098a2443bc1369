# Helper for missing_nested_include.yaml: a slew actuator whose valve file does not exist.
include: ../../../variants/modules/actuators/hiab033_slew_rack_and_pinion.yaml
valve: {include: ../../../variants/modules/valves/ng6_99lpm.yaml}
