# Unit step in the forward position through the input governor (thesis fig. 8.2, 8.8).
name: step-governed
description: 1 m forward step at 5 s, governor limits the speed to 0.35 m/s
duration_s: 20
governor: true
trajectory:
  kind: step
  origin_m: [0, 0, 1]
  start_s: 5
  step_m: [0, 1, 0]
