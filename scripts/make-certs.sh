#!/usr/bin/env bash
# Makes the credentials of a secured swarm (DDS Security's built-in plugins: PKI-DH authentication,
# Access-Permissions, AES-GCM-GMAC) with openssl: one CA, a signed governance document, and one
# identity folder per participant role, each self-contained for `--secure DIR`:
#   OUT/ca/             the CA's key and certificate (keep the key off the vehicles)
#   OUT/gs/             the ground station: publishes commands, trajectories and the heartbeat,
#                       reads everything
#   OUT/bridge/         the bridge: speaks for the radio vehicles given with --bridge
#   OUT/vehicles-A-B/   one per --vehicles range: publishes telemetry, status, acks and truth only
#                       in the partitions of its own ids (vehicle/A .. vehicle/B), reads commands and
#                       trajectories only there
# Each identity folder holds ca.pem, governance.p7s, cert.pem, key.pem and permissions.p7s.
#
# usage: scripts/make-certs.sh OUT [--vehicles 1-3,4-6] [--bridge 7-9] [--days N]
#                                  [--not-before YYYYMMDDHHMMSSZ --not-after YYYYMMDDHHMMSSZ]
#                                  [--ca DIR]
# --not-before/--not-after set the identities' validity (an expired set for tests); --ca signs
# with an existing CA (OUT2 of an earlier run) instead of making one.
set -euo pipefail

usage() { echo "usage: $0 OUT [--vehicles RANGES] [--bridge IDS] [--days N] [--not-before T --not-after T] [--ca DIR]" >&2; exit 2; }
[[ $# -ge 1 ]] || usage
out=$1; shift
vehicles="1-3"; bridge=""; days=365; not_before=""; not_after=""; ca_from=""
while [[ $# -gt 0 ]]; do
  case $1 in
    --vehicles) vehicles=${2:?--vehicles needs ranges}; shift 2 ;;
    --bridge) bridge=${2:?--bridge needs ids}; shift 2 ;;
    --days) days=${2:?--days needs a number}; shift 2 ;;
    --not-before) not_before=${2:?}; shift 2 ;;
    --not-after) not_after=${2:?}; shift 2 ;;
    --ca) ca_from=${2:?--ca needs a folder}; shift 2 ;;
    *) echo "$0: unknown option '$1'" >&2; usage ;;
  esac
done
[[ $days =~ ^[1-9][0-9]*$ ]] || { echo "$0: --days '$days' is not a positive number" >&2; exit 2; }
if [[ -n $not_before || -n $not_after ]]; then
  [[ $not_before =~ ^[0-9]{14}Z$ && $not_after =~ ^[0-9]{14}Z$ ]] ||
    { echo "$0: --not-before and --not-after go together, as YYYYMMDDHHMMSSZ" >&2; exit 2; }
fi

# Ids as the programs write them ("1-3,7"): each range is one identity.
declare -a ranges=()
IFS=, read -ra parts <<<"$vehicles"
for r in "${parts[@]}"; do
  [[ $r =~ ^([0-9]+)(-([0-9]+))?$ ]] || { echo "$0: --vehicles: '$r' is not an id or range" >&2; exit 2; }
  lo=${BASH_REMATCH[1]}; hi=${BASH_REMATCH[3]:-$lo}
  (( lo >= 1 && hi <= 65535 && lo <= hi )) || { echo "$0: --vehicles: '$r' is not within 1-65535, low to high" >&2; exit 2; }
  if (( lo == hi )); then ranges+=("$lo"); else ranges+=("$lo-$hi"); fi
done
bridge_ids=()
if [[ -n $bridge ]]; then
  IFS=, read -ra parts <<<"$bridge"
  for r in "${parts[@]}"; do
    [[ $r =~ ^([0-9]+)(-([0-9]+))?$ ]] || { echo "$0: --bridge: '$r' is not an id or range" >&2; exit 2; }
    lo=${BASH_REMATCH[1]}; hi=${BASH_REMATCH[3]:-$lo}
    (( lo >= 1 && hi <= 65535 && lo <= hi )) || { echo "$0: --bridge: '$r' is not within 1-65535, low to high" >&2; exit 2; }
    for ((i = lo; i <= hi; ++i)); do bridge_ids+=("$i"); done
  done
fi

mkdir -p "$out/ca"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# The CA: a self-signed ECDSA P-256 certificate (Fast DDS verifies ecdsa-with-SHA256).
if [[ -n $ca_from ]]; then
  [[ -f $ca_from/ca/ca.pem && -f $ca_from/ca/ca.key ]] || { echo "$0: --ca $ca_from has no ca/ca.pem and ca/ca.key" >&2; exit 2; }
  cp "$ca_from/ca/ca.pem" "$ca_from/ca/ca.key" "$out/ca/"
elif [[ ! -f $out/ca/ca.key ]]; then
  openssl ecparam -name prime256v1 -genkey -noout -out "$out/ca/ca.key"
  openssl req -x509 -new -key "$out/ca/ca.key" -sha256 -days $((days + 1)) -subj "/O=swarm/CN=swarm CA" \
    -out "$out/ca/ca.pem" 2>/dev/null
fi
chmod 600 "$out/ca/ca.key"

# openssl ca keeps its books in a folder: there the start and end dates can be given exactly.
mkdir -p "$work/ca/newcerts"
: >"$work/ca/index.txt"
openssl rand -hex 16 >"$work/ca/serial"
cat >"$work/ca.cnf" <<EOF
[ca]
default_ca = swarm
[swarm]
dir = $work/ca
database = \$dir/index.txt
new_certs_dir = \$dir/newcerts
serial = \$dir/serial
certificate = $out/ca/ca.pem
private_key = $out/ca/ca.key
default_md = sha256
policy = anything
unique_subject = no
copy_extensions = none
[anything]
organizationName = supplied
commonName = supplied
EOF

iso() { date -u -d "$(sed -E 's/^(....)(..)(..)(..)(..)(..)Z$/\1-\2-\3 \4:\5:\6/' <<<"$1")" +%Y-%m-%dT%H:%M:%S; }
if [[ -n $not_before ]]; then
  start=$not_before; end=$not_after
else
  start=$(date -u -d '-1 hour' +%Y%m%d%H%M%SZ); end=$(date -u -d "+$days days" +%Y%m%d%H%M%SZ)
fi
valid_from=$(iso "$start"); valid_to=$(iso "$end")

sign() { openssl smime -sign -in "$1" -text -out "$2" -signer "$out/ca/ca.pem" -inkey "$out/ca/ca.key"; }

# Governance: no unauthenticated participant; discovery, liveliness and every topic's data and
# metadata encrypted; reading and writing any topic needs a permission.
cat >"$out/ca/governance.xml" <<'EOF'
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <domain_access_rules>
    <domain_rule>
      <domains><id_range><min>0</min><max>232</max></id_range></domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>NONE</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
EOF
sign "$out/ca/governance.xml" "$out/ca/governance.p7s"

domains='<domains><id_range><min>0</min><max>232</max></id_range></domains>'
topics() { local t; printf '<topics>'; for t in "$@"; do printf '<topic>%s</topic>' "$t"; done; printf '</topics>'; }
partitions() { local p; printf '<partitions>'; for p in "$@"; do printf '<partition>%s</partition>' "$p"; done; printf '</partitions>'; }
# One criterion per rule: Fast DDS checks an endpoint's partitions against every criterion of the
# first rule that names its topic, so a shared rule would let one criterion's partitions widen
# another's.
rule() { printf '      <allow_rule>%s<%s>%s%s</%s></allow_rule>\n' "$domains" "$1" "$2" "$3" "$1"; }

# An identity: key, certificate signed by the CA, and its permissions signed by the CA.
identity() {
  local name=$1 rules=$2 dir=$out/$1
  mkdir -p "$dir"
  openssl ecparam -name prime256v1 -genkey -noout -out "$dir/key.pem"
  chmod 600 "$dir/key.pem"
  openssl req -new -key "$dir/key.pem" -subj "/O=swarm/CN=$name" -out "$work/$name.csr" 2>/dev/null
  openssl ca -batch -config "$work/ca.cnf" -in "$work/$name.csr" -out "$dir/cert.pem" -notext \
    -startdate "$start" -enddate "$end" 2>/dev/null
  cat >"$dir/permissions.xml" <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <permissions>
    <grant name="$name">
      <subject_name>CN=$name,O=swarm</subject_name>
      <validity><not_before>$valid_from</not_before><not_after>$valid_to</not_after></validity>
$rules      <default>DENY</default>
    </grant>
  </permissions>
</dds>
EOF
  sign "$dir/permissions.xml" "$dir/permissions.p7s"
  cp "$out/ca/ca.pem" "$dir/ca.pem"
  cp "$out/ca/governance.p7s" "$dir/governance.p7s"
  echo "$dir"
}

vehicle_topics=(swarm/telemetry swarm/status swarm/command_ack swarm/sim_truth)
# What a vehicle (or the bridge, for its radio vehicles) may do in its own partitions.
speaks_for() {
  local ps=() id
  for id in "$@"; do ps+=("vehicle/$id"); done
  rule publish "$(topics "${vehicle_topics[@]}")" "$(partitions "${ps[@]}")"
  rule subscribe "$(topics swarm/command swarm/trajectory)" "$(partitions "${ps[@]}")"
  # Other vehicles' status (duplicate ids are refused) and the heartbeat, whoever it is from.
  rule subscribe "$(topics swarm/status swarm/heartbeat)" "$(partitions '*')"
}

identity gs "$(rule publish "$(topics 'swarm/*')" "$(partitions '*')"; rule subscribe "$(topics 'swarm/*')" "$(partitions '*')")" >/dev/null
for r in "${ranges[@]}"; do
  ids=()
  for ((i = ${r%-*}; i <= ${r#*-}; ++i)); do ids+=("$i"); done
  identity "vehicles-$r" "$(speaks_for "${ids[@]}")" >/dev/null
done
if [[ ${#bridge_ids[@]} -gt 0 ]]; then
  identity bridge "$(speaks_for "${bridge_ids[@]}"; rule publish "$(topics swarm/link_stats)" "$(partitions '*')")" >/dev/null
fi
echo "credentials in $out (CA $out/ca/ca.pem, valid $valid_from to $valid_to UTC)"
