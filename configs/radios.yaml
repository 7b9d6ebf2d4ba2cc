# The radio vehicles: each vehicle's XBee module by its 64-bit address
# (SH:SL, printed on the module), the ground coordinator's module, and the key that authenticates
# the commands sent to each vehicle (SipHash-2-4, 32 hex digits).
#
# These keys are PUBLIC test keys for the simulated swarm (swarm-bridge radio-sim uses this file by
# default). For vehicles that fly, make your own (e.g. `openssl rand -hex 16`) and keep the file
# private: whoever has a key can command that vehicle.
coordinator:
  address: "0013A20040A10000"   # the module on the ground station's bridge
vehicles:
  - id: 1
    address: "0013A20040A10001"
    key: "1ce06473b93a9155b9b456c7989f6e11"
  - id: 2
    address: "0013A20040A10002"
    key: "4c88d58f3b943c7fb555f92bd23e016e"
  - id: 3
    address: "0013A20040A10003"
    key: "0f616df60fb2d12597d32a8df386c0f0"
  - id: 4
    address: "0013A20040A10004"
    key: "ea5d39c655ea9f2103584c24325c8dc4"
  - id: 5
    address: "0013A20040A10005"
    key: "e5d2c6e4dbc98d234827ea0860484a7e"
  - id: 6
    address: "0013A20040A10006"
    key: "2c4b3e5774ae2e22537852a12707cbca"
  - id: 7
    address: "0013A20040A10007"
    key: "fbbe69934cc6c99c7f8434ea1c1b70ed"
  - id: 8
    address: "0013A20040A10008"
    key: "640114a165862b9708def4e486c53ae6"
  - id: 9
    address: "0013A20040A10009"
    key: "e3699f5fdc07b332f734481df6300347"
  - id: 10
    address: "0013A20040A1000A"
    key: "cb3644058b2614b46fb2f59ded16e3f0"
