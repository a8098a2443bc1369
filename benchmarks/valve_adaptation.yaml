# The valve-coefficient adaptation theta_v (P-II eqs. 18, 42, 45, 48) on the flagship arm: the
# plant's valves pass 0.7x the flow the controller's model expects; the same VDC with its
# nominal coefficients against theta_v adapted (slew, lift, tilt; rho_i Ts about rate 1e4 x
# (half band)^2 x 1 ms). docs/results.md (P-II).
#   vdc-compose simulate variants/hiab033_arm.yaml --scenario benchmarks/valve_adaptation.yaml
name: valve_adaptation
description: slew, lift and tilt out and back (arm_tracking) on a plant whose valves pass 0.7x the variant's flow; theta_v adapted or not
duration_s: 9.0
references:
  joint_waypoints:
    interpolation: quintic
    points:
    - t: 0.0
      q:
        slew: 0.0
        lift: 0.3
        tilt: -1.2
    - t: 1.0
    - t: 4.0
      q:
        slew: 0.4
        lift: 0.7
        tilt: -0.7
    - t: 5.0
    - t: 8.0
      q:
        slew: 0.0
        lift: 0.3
        tilt: -1.2
controllers:
- kind: vdc
  name: nominal_valves
  plant:
    valve_scale: 0.7
- kind: vdc
  name: adapted_valves
  plant:
    valve_scale: 0.7
  params:
    slew_actuator.valve_coefficients_adapt: 1.0
    lift_cylinder.valve_coefficients_adapt: 1.0
    tilt_cylinder.valve_coefficients_adapt: 1.0
    slew_actuator.valve_coefficients_rate_dt:
    - 2.857e-16
    - 2.857e-16
    - 2.857e-16
    - 2.857e-16
    lift_cylinder.valve_coefficients_rate_dt:
    - 3.175e-15
    - 3.175e-15
    - 3.175e-15
    - 3.175e-15
    tilt_cylinder.valve_coefficients_rate_dt:
    - 3.175e-15
    - 3.175e-15
    - 3.175e-15
    - 3.175e-15
metrics:
- rmse_deg
- learned: theta_hat.lift_cylinder
  run: adapted_valves
  label: lift
- learned: theta_hat.slew_actuator
  run: adapted_valves
  label: slew
- learned: theta_hat.tilt_cylinder
  run: adapted_valves
  label: tilt
