# Sine trajectory on the forward axis (thesis fig. 8.3, 8.7).
name: sine
description: forward sine, amplitude 0.5 m, period 10 s (peak 0.31 m/s)
duration_s: 60
trajectory:
  kind: sine
  axis: 1                   # 0 x (lateral), 1 y (forward), 2 z
  origin_m: [0, 0, 1]
  start_s: 3                # [s] the sine starts here
  amplitude_m: 0.5
  period_s: 10
