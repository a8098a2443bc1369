# MISTAKE: the series elastic actuator's spring has a negative stiffness beyond the pretension zone.
name: spring_negative_stiffness
links:
  - include: ../../variants/modules/links/hsea_load.yaml
actuators:
  - include: ../../variants/modules/actuators/hsea_series_elastic.yaml
    spring:
      k_inner: 1.0e6
      k_outer: -5.0e5
