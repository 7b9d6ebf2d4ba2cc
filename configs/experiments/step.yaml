# Unit step in the forward position without the input governor (thesis fig. 8.1).
name: step
description: 1 m forward step at 5 s, governor off
duration_s: 20
governor: false             # overrides the vehicle's governor.enabled
trajectory:
  kind: step
  origin_m: [0, 0, 1]
  start_s: 5                # [s] time of the step
  step_m: [0, 1, 0]         # [m]
