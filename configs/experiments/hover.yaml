# Constant set-point (thesis ch. 8.2, Table 8.1 "constant trajectory", 184 s), indoors, no wind.
name: hover
description: hold a constant set-point at 1 m
duration_s: 184             # [s]
vehicle: ../vehicles/tricopter-2015.yaml   # relative to this file
trajectory:
  kind: hold
  origin_m: [0, 0, 1]
