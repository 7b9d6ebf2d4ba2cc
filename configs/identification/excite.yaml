# An identification flight (thesis ch. 3): the vehicle is made to accelerate and brake on every axis,
# like the thesis's manually flown "hovering with small oscillations in all axes", so that the
# least squares of `swarm-gs identify` see the input move the vehicle. Fly it lock-step with
#   swarm-agent experiment configs/identification/excite.yaml --log flight.mcap
# (or fly the same waypoints over DDS with `swarm-agent run --log`), then
#   swarm-gs identify flight.mcap --agent 1
# A pilot flies it by hand, as in the thesis: the inputs answer what the pilot sees, never the
# sensors' noise, so the fit stays unbiased. (A flight under the MPC identifies too, but its
# inputs react to the noise the fit sees: expect its lag several per cent long.)
name: excite
description: flown by hand, zig-zag over 2 x 2 x 0.8 m with random input steps on every axis
duration_s: 150
vehicle: ../vehicles/tricopter-2015.yaml   # the vehicle to identify (its plant: section)
pilot:                       # manual flight by a simulated pilot (every key optional)
  position_gain: [1.0, 1.0, 2.0]   # [1/s^2] commanded acceleration per metre off the waypoints' path
  velocity_gain: [1.5, 1.5, 3.0]   # [1/s] ... per m/s of velocity
  integral_gain: [0.3, 0.3, 0.6]   # [1/s^3] ... per m s of error: the pilot's trim
  excitation: [90, 90, 40]         # [input units] random input steps on top, per axis
  step_min_s: 0.3                  # [s] each step lasts a random time between these
  step_max_s: 1.2
trajectory:                  # where the pilot flies
  kind: waypoints
  origin_m: [0, 0, 1]
  start_s: 3
  speed_m_s: 0.3             # [m/s]
  points_m: [              # [m] x, y, z triples, visited in order
    0.8, 0.0, 1.3,
    0.8, 0.9, 0.9,
    -0.4, 0.5, 1.5,
    -1.0, -0.6, 1.0,
    0.3, -1.0, 1.4,
    1.0, 0.2, 0.8,
    0.0, 1.0, 1.2,
    -0.9, 0.1, 1.6,
    -0.2, -0.8, 0.9,
    0.9, -0.3, 1.3,
    0.2, 0.7, 1.0,
    -0.8, 0.9, 1.5,
    -0.6, -0.9, 0.8,
    0.7, -0.6, 1.2,
    0.0, 0.0, 1.0]
