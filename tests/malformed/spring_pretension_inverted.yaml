# MISTAKE: the pretension zone is wider than the compression range of the spring.
name: spring_pretension_inverted
links:
  - include: ../../variants/modules/links/hsea_load.yaml
actuators:
  - include: ../../variants/modules/actuators/hsea_series_elastic.yaml
    spring:
      pretension: 0.02
      range: 0.015
