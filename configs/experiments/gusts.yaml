# Momentary disturbances (thesis ch. 8.5.2): the vehicle is dragged by hand, short and sudden pushes.
name: gusts
description: constant set-point, six pushes by hand
duration_s: 70
trajectory:
  kind: hold
  origin_m: [0, 0, 1]
wind:
  pushes:                   # each: start [s], duration [s], acceleration [m/s^2]
    - {start_s: 8, duration_s: 0.4, accel_m_s2: [0, 1.5, 0]}
    - {start_s: 18, duration_s: 0.3, accel_m_s2: [1.5, 0, 0]}
    - {start_s: 28, duration_s: 0.5, accel_m_s2: [0, -1.2, 0]}
    - {start_s: 38, duration_s: 0.3, accel_m_s2: [-1.5, 1.0, 0]}
    - {start_s: 48, duration_s: 0.4, accel_m_s2: [0, 1.5, 0]}
    - {start_s: 58, duration_s: 0.3, accel_m_s2: [1.0, -1.0, 0]}
