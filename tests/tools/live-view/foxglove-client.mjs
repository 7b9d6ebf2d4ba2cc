// An independent client of `swarm-gs serve`: the official Foxglove WebSocket client
// (@foxglove/ws-protocol) over `ws`, decoding what it gets with Foxglove's own omgidl/cdr readers
// (the packages Foxglove uses for these schemas). Prints one JSON summary on stdout.
//
//   node foxglove-client.mjs URL [--seconds S] [--stall] [--probe]
//     (default)  subscribe to every channel for S seconds, decode everything
//     --stall    subscribe to every channel, then stop reading (the socket is paused): reports
//                whether the server closed the connection, and with what code
//     --probe    send requests the server must refuse (bad JSON, unknown channel, reused id) and
//                report the status messages it answered with
//     --lag      also measure, for every telemetry sample, how long after the vehicle stamped it
//                (its sample_stamp_ns: the wall clock at speed 1) it was decoded here
import process from "node:process";

import wsProtocol from "@foxglove/ws-protocol";
import { parseIDL } from "@foxglove/omgidl-parser";
import { MessageReader } from "@foxglove/omgidl-serialization";
import WebSocket from "ws";

const { FoxgloveClient } = wsProtocol;

const args = process.argv.slice(2);
const url = args[0];
const seconds = Number(args.includes("--seconds") ? args[args.indexOf("--seconds") + 1] : 3);
const mode = args.includes("--stall") ? "stall" : args.includes("--probe") ? "probe" : "read";
const measureLag = args.includes("--lag");
const lags = [];
const nowNs = () => BigInt(Math.round((performance.timeOrigin + performance.now()) * 1e6));
if (!url || !(seconds > 0)) {
  console.error("usage: foxglove-client.mjs URL [--seconds S] [--stall] [--probe]");
  process.exit(2);
}

const ws = new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
const client = new FoxgloveClient({ ws });
const out = {
  mode,
  subprotocol: null,
  server_info: null,
  channels: [],
  messages: {},          // topic -> count
  decode_errors: {},     // topic -> count
  first_error: null,
  vehicles: {},          // id -> last telemetry: position_m, reference_m, mode, stamp
  scene_entities: [],    // ids in the last SceneUpdate
  scene_positions: {},   // entity id -> sphere position of the last SceneUpdate
  transforms: {},        // child frame -> translation of the last FrameTransforms
  time_messages: 0,
  last_time_ns: null,
  log_times_ordered: true,
  statuses: [],
  closed: null,          // {code, reason} if the server closed the connection
};
const bySubscription = new Map(); // subscription id -> {channel, decode}
let lastLogTime = 0n;

function decoderFor(channel) {
  if (channel.encoding === "json") {
    return (view) => JSON.parse(new TextDecoder().decode(view));
  }
  if (channel.encoding === "cdr" && channel.schemaEncoding === "omgidl") {
    const reader = new MessageReader(channel.schemaName, parseIDL(channel.schema));
    return (view) => reader.readMessage(view);
  }
  return null;
}

const num = (v) => (typeof v === "bigint" ? Number(v) : v);
const xyz = (v) => [v.x, v.y, v.z];

function follow(topic, m) {
  if (topic === "swarm/telemetry") {
    if (measureLag) lags.push(Number(nowNs() - BigInt(m.sample_stamp_ns)) / 1e6);
    out.vehicles[m.vehicle_id] = {
      position_m: xyz(m.position_m),
      reference_m: xyz(m.reference_m),
      mode: m.mode,
      sample_stamp_ns: String(m.sample_stamp_ns),
    };
  } else if (topic === "swarm/scene") {
    out.scene_entities = m.entities.map((e) => e.id);
    out.scene_positions = {};
    for (const e of m.entities) out.scene_positions[e.id] = xyz(e.spheres[0].pose.position);
  } else if (topic === "swarm/transforms") {
    out.transforms = {};
    for (const t of m.transforms) out.transforms[t.child_frame_id] = xyz(t.translation);
  }
}

client.on("open", () => {
  out.subprotocol = ws.protocol;
});
client.on("serverInfo", (info) => {
  out.server_info = { name: info.name, capabilities: info.capabilities };
});
client.on("status", (s) => out.statuses.push({ level: s.level, message: s.message }));
client.on("time", (t) => {
  out.time_messages += 1;
  out.last_time_ns = String(t.timestamp);
});
client.on("advertise", (channels) => {
  for (const c of channels) {
    out.channels.push({
      id: c.id, topic: c.topic, encoding: c.encoding, schemaName: c.schemaName,
      schemaEncoding: c.schemaEncoding,
    });
    if (mode === "probe") continue;
    const sub = client.subscribe(c.id);
    bySubscription.set(sub, { channel: c, decode: decoderFor(c) });
  }
  if (mode === "stall") {
    // Stop reading: the kernel's buffers fill, then the server's queue for this client.
    setTimeout(() => ws._socket.pause(), 200);
  }
  if (mode === "probe") probe(channels);
});
client.on("message", ({ subscriptionId, timestamp, data }) => {
  const s = bySubscription.get(subscriptionId);
  if (!s) return;
  const topic = s.channel.topic;
  out.messages[topic] = (out.messages[topic] ?? 0) + 1;
  if (timestamp < lastLogTime && s.channel.encoding === "cdr") out.log_times_ordered = false;
  if (s.channel.encoding === "cdr") lastLogTime = timestamp;
  if (!s.decode) return;
  try {
    follow(topic, s.decode(data));
  } catch (e) {
    out.decode_errors[topic] = (out.decode_errors[topic] ?? 0) + 1;
    out.first_error ??= `${topic}: ${e.message}`;
  }
});
ws.on("close", (code, reason) => {
  out.closed = { code, reason: reason.toString() };
});
client.on("error", (e) => {
  out.first_error ??= `connection: ${e.message ?? e}`;
});

function probe(channels) {
  const maxId = Math.max(0, ...channels.map((c) => c.id));
  ws.send("this is not JSON");
  ws.send(JSON.stringify({ op: "subscribe", subscriptions: [{ id: 1, channelId: maxId + 100 }] }));
  ws.send(JSON.stringify({ op: "subscribe", subscriptions: [{ id: 2, channelId: channels[0].id }] }));
  ws.send(JSON.stringify({ op: "subscribe", subscriptions: [{ id: 2, channelId: channels[0].id }] }));
  ws.send(JSON.stringify({ op: "unsubscribe", subscriptionIds: [77] }));
  ws.send(JSON.stringify({ op: "getParameters", parameterNames: [] }));
}

function percentile(sorted, p) {
  return sorted.length ? sorted[Math.min(sorted.length - 1, Math.floor(p * sorted.length))] : null;
}

function finish() {
  if (measureLag) {
    const sorted = lags.sort((a, b) => a - b);
    out.lag_ms = { samples: sorted.length, p50: percentile(sorted, 0.5), p99: percentile(sorted, 0.99),
      max: sorted.length ? sorted[sorted.length - 1] : null };
  }
  console.log(JSON.stringify(out));
  ws.terminate();
  process.exit(0);
}

setTimeout(() => {
  if (mode !== "stall") return finish();
  // Read again: what the server did while this client was not reading (closed it, or not) shows
  // once the backlog is read. At most 5 s more.
  ws._socket?.resume();
  if (out.closed) return finish();
  ws.on("close", () => setImmediate(finish));
  setTimeout(finish, 5000);
}, seconds * 1000);
