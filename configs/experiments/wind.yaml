# Persistent wind (thesis ch. 8.5.1): a 40 W fan, like one motor, blows on the vehicle from 20 s to
# 70 s while it holds a constant set-point. The disturbance estimate should settle and remove the
# steady error.
name: wind
description: constant set-point, fan on from 20 s to 70 s
duration_s: 90
trajectory:
  kind: hold
  origin_m: [0, 0, 1]
wind:
  fan:
    start_s: 20             # [s]
    stop_s: 70              # [s]
    wind_m_s: [0, 1.2, 0]   # [m/s] air speed from the fan at the vehicle (forward axis)
