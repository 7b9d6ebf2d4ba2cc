# radio: three vehicles whose only link is an XBee radio (as in the 2015 thesis), through the radio
# emulator and the bridge, take off, fly a line and a wedge and land.
#   swarm-gs launch configs/scenarios/radio.yaml
# Keys as documented in three.yaml; every key not written here takes the default given there.

name: radio
description: three radio vehicles through an emulated XBee network and the bridge
speed: 2.0
link: xbee
radio:
  latency_ms: 150
  kbps: 20
  loss: 0.0
vehicles:
  - {id: 1, start_m: [0, 0, 0]}
  - {id: 2, start_m: [1, 0, 0]}
  - {id: 3, start_m: [2, 0, 0]}
mission:
  - {do: arm}
  - {do: takeoff, altitude_m: 1.0}
  - {do: formation, shape: line, spacing_m: 1.2, centre_m: [1.0, 1.0, 1.0], heading_deg: 90}
  - {do: formation, shape: wedge, spacing_m: 1.0, centre_m: [1.0, 0.5, 1.2]}
  - {do: land}
  - {do: disarm}
