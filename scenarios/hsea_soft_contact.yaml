# P-VI section VI, Figs. 8-9: the 200 kg load of the 1-DOF hydraulic series elastic actuator
# driven by a quintic 0.10 -> 0.302 m that ends 2 mm past a soft obstacle at 0.30 m (a rubber
# pad, 200 N/mm): the reference reaches the obstacle at about 4.1 s at 12 mm/s
# on the quintic's slow end (P-VI: contact at 4 s; static error 1.5 mm in contact), is held
# there for 7 s, and goes back. Compared, as P-VI Fig. 8, is the contact force the spring
# measures (P-VI eq. 33, the controller's output f_e.load): its peak and its mean while held.
# The force on the obstacle is reported apart (against the 200 N/mm pad it builds over tens of
# milliseconds, so the spring sees about the same peak). Runs: VDC with the impedance law of P-VI
# eq. 37 (P-VI's gains), the same VDC without it (D_d = 0: position control), and the P-V
# linear controller with position-based impedance control. Figures: docs/results.md.
name: hsea_soft_contact
description: HSEA load 2 mm into a soft obstacle (200 N/mm); impedance vs position control vs linear P-V
duration_s: 16.5
references:
  joint_waypoints:
    interpolation: quintic
    points:
      - {t: 0.0, q: {load: 0.10}}
      - {t: 0.5}
      - {t: 4.5, q: {load: 0.302}}   # 2 mm past the obstacle
      - {t: 11.5}
      - {t: 15.5, q: {load: 0.10}}
plant:
  model: hsea
  wall: {position: 0.30, stiffness: 2.0e5, damping: 2.0e3}
  # Heidenhain load encoder and MTS compression sensor: 1 um; 24 Hz filters on the rates
  sensors: {prismatic_resolution: 1.0e-6, filter_hz: 24.0}
controllers:
  - {kind: vdc, name: impedance}
  - {kind: vdc, name: baseline, params: {references.impedance_load: 0.0}}
  - {kind: linear, name: linear}
metrics:
  - {force: spring_estimate, statistic: peak, label: peak_contact_force_n}
  - {force: spring_estimate, statistic: mean, window: [10.0, 11.5], label: hold_contact_force_n}
  - {force: obstacle, statistic: peak, label: impact_force_n}
  - {force: obstacle, statistic: mean, window: [10.0, 11.5], label: hold_obstacle_force_n}
  - {force: estimate_error, statistic: mean, window: [10.0, 11.5], label: force_estimate_error_n}
  - {steady_state_error: load, windows: [[10.0, 11.5]], signed: true, label: static_error_mm}
  - {free_space_error: load, settle_s: 0.5}
  - {ratio: peak_contact_force_n, of: impedance, over: baseline}
  - {ratio: peak_contact_force_n, of: linear, over: baseline}
acceptance:
  # P-VI Fig. 8: the impedance law lowers the contact force the spring measures, at its peak
  # and held; the spring estimates the obstacle's force; free-space tracking within 6 mm.
  # P-VI's peak <= 0.5x holds here (0.49, tests/test_hsea.py); not asserted (strict xfail there):
  # P-VI's free-space errors of 1.4 / 1.8 mm (4.9 / 4.5 here; why: docs/results.md)
  - impedance.peak_contact_force_n < 0.6 * baseline.peak_contact_force_n
  - impedance.hold_contact_force_n < 0.5 * baseline.hold_contact_force_n
  - impedance.force_estimate_error_n < 5.0
  - free_space_error_mm.impedance.positive < 6.0 and free_space_error_mm.impedance.negative < 6.0
notes:
  - "obstacle at 0.3 m (200000 N/m, 2000 N s/m), reference 2 mm past it; held metrics over t in (10.0, 11.5) s; peak_contact_force_n and hold_contact_force_n are the spring's estimate (P-VI eq. 33), impact_force_n the force on the obstacle; free-space errors before the first contact and on the return once the reference is left of the obstacle"
