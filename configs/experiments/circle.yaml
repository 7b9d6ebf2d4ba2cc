# Circle (thesis ch. 8.4, fig. 8.9, Table 8.1 "circular trajectory"): amplitude 0.95 m, period 20 s.
name: circle
description: circle of radius 0.95 m, period 20 s (0.30 m/s)
duration_s: 92
trajectory:
  kind: circle
  origin_m: [0, 0, 1]       # centre; the vehicle starts at centre + (0.95, 0, 0)
  start_s: 3                # [s] the circle starts here; the MPC sees it coming 2.3 s ahead
  amplitude_m: 0.95
  period_s: 20
