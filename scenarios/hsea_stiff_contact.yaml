# P-VI Figs. 5-9: the 200 kg load of the 1-DOF hydraulic series elastic actuator driven by a
# quintic 0.10 -> 0.32 m into a stiff obstacle at 0.30 m (a steel stop on a frame, 20 000 N/mm),
# held, and back. VDC with the impedance law of P-VI eq. 37, the same VDC without it (D_d = 0:
# position control), and the P-V linear controller with position-based impedance control.
name: hsea_stiff_contact
description: HSEA load into a stiff obstacle (20 000 N/mm); impedance vs no impedance vs linear P-V
duration_s: 13.0
references:
  joint_waypoints:
    interpolation: quintic
    points:
      - {t: 0.0, q: {load: 0.10}}
      - {t: 0.5}
      - {t: 4.5, q: {load: 0.32}}    # 2 cm past the wall
      - {t: 8.0}
      - {t: 12.0, q: {load: 0.10}}
plant:
  model: hsea
  wall: {position: 0.30, stiffness: 2.0e7, damping: 2.0e4}
  # Heidenhain load encoder and MTS compression sensor: 1 um; 24 Hz filters on the rates
  sensors: {prismatic_resolution: 1.0e-6, filter_hz: 24.0}
controllers:
  - {kind: vdc, name: impedance}
  - {kind: vdc, name: baseline, params: {references.impedance_load: 0.0}}
  - {kind: linear, name: linear}
metrics:
  - {force: obstacle, statistic: peak, label: peak_contact_force_n}
  - {force: obstacle, statistic: mean, window: [7.0, 8.0], label: static_contact_force_n}
  - {force: estimate_error, statistic: mean, window: [7.0, 8.0], label: force_estimate_error_n}
  - {steady_state_error: load, windows: [[7.0, 8.0]], signed: true, label: static_error_mm}
  - {free_space_error: load, settle_s: 0.5}
  - {ratio: peak_contact_force_n, of: impedance, over: baseline}
  - {ratio: peak_contact_force_n, of: linear, over: baseline}
acceptance:
  # held against the obstacle the impedance law lowers the force (1 / (1 + K_O D_d) = 0.63 in the
  # ideal cascade); the spring estimates the contact force; free-space tracking stays within 1 cm
  - impedance.static_contact_force_n < 0.6 * baseline.static_contact_force_n
  - impedance.force_estimate_error_n < 5.0
  - free_space_error_mm.impedance.positive < 10.0
  # not asserted: the peak force with impedance is not <= 0.5 x the baseline's (P-VI's claim); the
  # peak is the impact of the 200 kg load, which reaches the wall at the same speed under every
  # controller (docs/simulation.md)
notes:
  - "obstacle at 0.3 m (2e+07 N/m, 20000 N s/m); static metrics over t in (7.0, 8.0) s; free-space errors before the first contact and on the return once the reference is left of the obstacle"
