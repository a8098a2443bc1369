# P-III: the arm on a moving platform. Roll 3 deg at 0.3 Hz, pitch 2 deg at 0.2 Hz, heave 5 cm
# at 0.5 Hz; the TCP is held where it starts, in the inertial frame. The composed VDC is given
# the platform's motion (IMU) against the same controller told the base is still.
name: floating_base_waves
description: platform roll, pitch and heave, TCP held in the inertial frame; base motion measured vs ignored
duration_s: 10.0
initial_q: {slew: 0.0, lift: 0.3, tilt: -1.2}
references:
  tcp_waypoints:
    relative: true            # offsets from the TCP at the start pose: a hold
    points:
      - {t: 0.0}
plant:
  model: platform
  platform_motion: {roll_deg: 3.0, roll_hz: 0.3, pitch_deg: 2.0, pitch_hz: 0.2, heave_m: 0.05, heave_hz: 0.5}
controllers:
  - {kind: vdc, name: compensated}
  - {kind: vdc, name: baseline, base_motion: ignored}
metrics:
  - tcp_error_rms_mm
  - tcp_error_max_mm
  - {ratio: tcp_error_rms_mm, of: compensated, over: baseline}
acceptance:
  - ratio.compensated_over_baseline < 0.2
