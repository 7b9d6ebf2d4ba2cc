# mcu: the flight core on the microcontroller flies in the swarm. Vehicles 1 and 2 are the MCU
# image (build-mcu/bin/swarm-fw.elf) under QEMU, each with its hardware-in-the-loop plant and an
# XBee radio; 3 and 4 are simulated radio vehicles; 5 and 6 simulated vehicles on DDS. Together they
# take off, fly a line and a circle, move as a group (goto: a trajectory for each), and land.
#   swarm-gs launch configs/scenarios/mcu.yaml
# Keys as documented in three.yaml; every key not written here takes the default given there.
# firmware: qemu (per vehicle, or for every vehicle at the top) runs the image in real time, so
# speed stays 1; firmware_image: names another image (default: the mcu build's swarm-fw.elf).

name: mcu
description: two MCU vehicles under QEMU, two radio and two DDS vehicles fly formations together
speed: 1.0
link: dds
radio:
  latency_ms: 150
  kbps: 20
  loss: 0.0
vehicles:
  - {id: 1, start_m: [0, 0, 0], firmware: qemu}
  - {id: 2, start_m: [1, 0, 0], firmware: qemu}
  - {id: 3, start_m: [2, 0, 0], link: xbee}
  - {id: 4, start_m: [3, 0, 0], link: xbee}
  - {id: 5, start_m: [4, 0, 0]}
  - {id: 6, start_m: [5, 0, 0]}
mission:
  - {do: arm}
  - {do: takeoff, altitude_m: 1.0}
  - {do: formation, shape: line, spacing_m: 1.0, centre_m: [2.5, 1.5, 1.0], heading_deg: 90}
  - {do: wait, seconds: 3}
  - {do: formation, shape: circle, radius_m: 2.0, centre_m: [2.5, 1.5, 1.2]}
  - {do: wait, seconds: 3}
  - {do: goto, position_m: [2.5, 2.0, 1.2]}
  - {do: land}
  - {do: disarm}
