# three: three vehicles in a row arm, take off to 1.2 m, hover, land and disarm.
#   swarm-gs launch configs/scenarios/three.yaml
# This file documents every key a scenario may have: each is optional unless marked required, and
# its default is given in the comment (the value written here may differ from it). Times marked
# "simulated" run on the launch's shared clock, `speed` times faster than the wall clock.

name: three                 # shown in the live view; names the log folder (default: the file name)
description: three vehicles take off, hover and land   # free text for people (default: empty)
vehicle: ../vehicles/tricopter-2015.yaml  # vehicle file of every vehicle, relative to this file
                            # (default: the vehicle-file default of swarm-agent, which is
                            # configs/vehicles/tricopter-2015.yaml)
controller: mpc             # mpc | pid: overrides the vehicle file's controller (default: the file's)
speed: 1.0                  # [x] the shared clock runs this much faster than real time
                            #     (default 1.0; 0.01-100; `--speed` overrides)
duration_s: 0               # [s, simulated] how long the swarm flies once every vehicle has been
                            #     discovered; a mission still running then is a failure. 0: until
                            #     the mission is complete, or until Ctrl-C/SIGTERM if there is no
                            #     mission (default 0; `--duration` overrides)
processes: per-vehicle      # per-vehicle: one swarm-agent process per vehicle; one: a single
                            #     process flies them all on one DDS participant, for large swarms;
                            #     N: N vehicles per process, in id order (a host holds about 100
                            #     DDS participants per domain; default per-vehicle)
# discovery: server         # simple: multicast discovery on one broadcast domain; server: the
                            #     launch starts Fast DDS Discovery Servers, makes every process their
                            #     client, and stops them last (unset: swarm-gs's --discovery, else
                            #     the environment: $SWARM_DISCOVERY_SERVER, $ROS_DISCOVERY_SERVER)
# discovery_server: 127.0.0.1:11811,127.0.0.1:11812
                            #     with discovery: server, where the servers listen (addresses of this
                            #     host; the position is the server id; default 127.0.0.1:11811)
# run_vehicles_with: ip netns exec vehicles
                            #     a command prefix the launch starts the vehicles on DDS through,
                            #     to put them on another host or network namespace (default: here)
# run_radio_with: ip netns exec radio
                            #     the same for the radio side: the emulator, the bridge, the radio
                            #     vehicles and MCU images (default: here)
discovery_timeout_s: 30     # [s, wall clock] every vehicle must be seen on DDS within this long
                            #     (default 30; 1-600)
link: dds                   # dds: each vehicle a DDS participant; xbee: the vehicles' only link is an
                            #     XBee radio: the launch starts the radio emulator (swarm-bridge
                            #     radio-sim), the bridge, and agents with --link xbee (default dds)
# radio:                    # with link: xbee (every key optional)
#   latency_ms: 150         # [ms] mean one-way delay on an idle channel (0-10000)
#   kbps: 20                # [kbit/s] the channel the whole swarm shares (0.1-1000)
#   loss: 0.0               # probability one over-the-air attempt is lost (0-0.9)
#   mac_retries: 3          # the modules' own retries of a lost unicast (ZigBee: 3; 0-10)
#   api_mode: 2             # XBee API mode of every module, 1 or 2
#   radios: ""              # radios file, relative to this file (default configs/radios.yaml)
record: ""                  # MCAP file to record the swarm into while it flies (like swarm-gs record;
                            #     relative to the working directory; the file must not exist yet;
                            #     default "": no recording; `--record` overrides)
secure: ""                  # DDS Security: the folder scripts/make-certs.sh made (relative to the
                            #     working directory); each process gets the identity covering its
                            #     vehicles, the launch and its recorder gs/ (default "": unsecured;
                            #     `swarm-gs --secure FOLDER/gs launch` does the same)
separation_m: 0.5           # [m] formation, trajectory and goto plans keep every pair of vehicles
                            #     at least this far apart (default 0.5; 0.05-100)
separation_margin_m: 0.15   # [m] planned on top of separation_m for estimate drift and tracking
                            #     error (default 0.15; 0-100)

# The vehicles (required, or `grid` instead: see ten.yaml). Per vehicle:
#   id:         1-65535, unique (required)
#   start_m:    [m] ENU start position (default [0, 0, 0]; each coordinate -1000 to 1000; z >= 0);
#               vehicles start at least 0.5 m apart
#   vehicle, controller: as above, for this vehicle only (default: the scenario's)
vehicles:
  - {id: 1, start_m: [0, 0, 0]}
  - {id: 2, start_m: [1, 0, 0]}
  - {id: 3, start_m: [2, 0, 0]}

# Mission steps, run in order once every vehicle is discovered (default: none). Each step:
#   do:        arm | disarm | takeoff | hold | land | emergency | wait (required)
#   agents:    targets: "all" (every vehicle of this scenario) or ids and ranges "1,3-5"
#              (default all; not for wait)
#   timeout_s: [s, wall clock] every target must acknowledge within this long (default 5, with
#              link: xbee 20; 0.1-600;
#              not for wait)
#   takeoff:   altitude_m [m] (default 0: the vehicle's own takeoff altitude; else 0.3-4)
#   takeoff, land, emergency: settle_timeout_s [s, simulated] every target must reach hold
#              (takeoff) or the ground (land, emergency) within this long (default 30; 1-3600)
#   wait:      seconds [s, simulated] (required; 0-1e6)
#   formation, trajectory, goto: plans from where the targets are, sent to all, started together
#     (see formations.yaml): lead_s [s, simulated] between every target being ready and the start
#     (default 2, with link: xbee 6 s of wall clock: 6 x speed; 0.2-600); governed: let the
#     governors slow a too fast plan (default false);
#     allow_partial: start without targets that are not ready, if still safe (default false);
#     settle_timeout_s [s, simulated] after the plan's end for every target to hold (default 30)
#   formation: shape line | column | grid | circle | wedge | custom (required); spacing_m [m]
#              (default 1; 0.1-100); radius_m [m] circle (default 0: from the spacing);
#              heading_deg [deg] the way it faces, counter-clockwise from east (default 0);
#              centre_m [m] x, y, altitude (default: where the targets are); offsets_m [m] custom:
#              x, y, z of each slot in one flat list (required for custom)
#   trajectory: the targets as a rigid group, their centre along kind line | circle | sine |
#              figure8 | waypoints | file | rotate (required). line: to_m [m] (required), speed_m_s
#              (default 0: the limits'); circle: radius_m (default 1), centre_m (default radius_m
#              west of the group), period_s (default 20), cycles (default 1); sine, figure8:
#              amplitude_m (default 0.5), period_s (default 20), cycles (default 1), sine: axis
#              x | y | z (default y); waypoints: waypoints_m x, y, z of each in one flat list
#              (required), speed_m_s; file: file, a CSV t,x,y,z[,yaw] with a header, relative
#              to this file (required); rotate: angle_deg [deg] to turn the group about its
#              centre, counter-clockwise (required)
#   goto:      position_m [m] where the targets' centre goes (required)
# arm, disarm and hold are done once every target has accepted; they wait for nothing else.
# A step fails if a target refuses, does not answer or does not get there in time: the launch
# stops its vehicles and exits 1, naming each.
mission:
  - {do: arm}
  - {do: takeoff, altitude_m: 1.2}
  - {do: wait, seconds: 5}
  - {do: land}
  - {do: disarm}
