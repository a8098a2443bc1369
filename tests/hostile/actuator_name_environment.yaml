# expect-exit: 2
# expect-message: actuators[0].name: 'load_environment' is the name of the hsea_environment node that this actuator adds
# A series elastic actuator adds the environment node <load>_environment at its load link.
include: ../../variants/hsea_1dof.yaml
name: hostile_environment
actuators:
  - {include: ../../variants/modules/actuators/hsea_series_elastic.yaml, name: load_environment}
