# Outdoor trajectory (thesis ch. 8.6, Table 8.1 "outdoor experiment", 55 s): a 1-minute path under a
# mild steady breeze with gusts; outdoor light makes the optical flow noisier.
name: long
description: waypoint path outdoors, breeze and gusts, 1.5x sensor noise
duration_s: 55
noise_scale: 1.5            # multiplies every sensor noise std
trajectory:
  kind: waypoints
  origin_m: [0, 0, 1]
  start_s: 2
  speed_m_s: 0.3
  points_m: [0, 3, 1,  2, 3, 1,  2, 0, 1,  4, 0, 1,  4, 3, 1]   # x, y, z triples
wind:
  constant_m_s: [0.8, 0.3, 0]   # [m/s] breeze
  turbulence_std_m_s: 0.3       # [m/s] gusts, per axis
  turbulence_time_s: 3          # [s] their correlation time
