// Writes BENCHMARKS.md from what scripts/bench.sh measured: build/bench/machine.json and one
// JSON object per line in build/bench/<name>.jsonl (each benchmark prints those beside its table).
// Run by scripts/bench.sh; the file is regenerated, never edited by hand.
import { readFileSync, writeFileSync, existsSync } from 'node:fs';

const dir = process.argv[2] ?? 'build/bench';
const out = process.argv[3] ?? 'BENCHMARKS.md';
const machine = JSON.parse(readFileSync(`${dir}/machine.json`, 'utf8'));

function lines(name) {
  const path = `${dir}/${name}.jsonl`;
  if (!existsSync(path)) return null;
  return readFileSync(path, 'utf8')
    .split('\n')
    .filter((l) => l.startsWith('{'))
    .map((l) => JSON.parse(l));
}

function table(header, rows) {
  return [
    `| ${header.join(' | ')} |`,
    `|${header.map(() => '---').join('|')}|`,
    ...rows.map((r) => `| ${r.join(' | ')} |`),
  ].join('\n');
}

const sections = [];
const plan = lines('plan');
if (plan) {
  sections.push(`## Planning cost

\`build/bin/bench_plan --vehicles 10,100,500,1000\`: a grid formation (spacing 1.2 m) for N
vehicles hovering on a 1 m grid, planned as \`swarm-gs formation grid --spacing 1.2 --dry-run\`
plans it (\`plan_formation\`: the least-travel assignment, cubic in N, then the separation check of
every 20 ms sample, made safe when the direct paths would come too close), straight ahead and
turned 40 degrees, in a 60 m flight volume. Target: 1,000 vehicles planned in under 2 s.

${table(
    ['vehicles', 'case', 'planned in [s]', 'flight [s]', 'closest [m]', 'how'],
    plan.map((p) => [
      p.vehicles,
      p.case,
      p.seconds.toFixed(3),
      p.error ? '-' : p.flight_s.toFixed(1),
      p.error ? '-' : p.closest_m.toFixed(2),
      (p.error || p.how).replace(/\|/g, '/'),
    ]),
  )}`);
}

const num = (v, digits) => (typeof v === 'number' && v >= 0 ? v.toFixed(digits) : '-');
const swarm = lines('swarm');
if (swarm) {
  const row = (r) => [
    r.vehicles,
    r.processes,
    r.discovery,
    r.error
      ? `error: ${r.error.replace(/\|/g, '/')}`
      : typeof r.discovered_s === 'number'
        ? `${r.discovered_s.toFixed(2)} s`
        : `${r.discovered} of ${r.vehicles} after 30 s`,
    num(r.loop_turns_per_due, 3),
    num(r.deadline_miss_pct, 2),
    num(r.cpu_per_vehicle_pct, 2),
    num(r.rss_per_vehicle_mib, 1),
    num(r.telemetry_per_vehicle_hz, 1),
    `${num(r.latency_p50_ms, 2)} / ${num(r.latency_p99_ms, 2)}`,
    r.arm ? `${num(r.arm.wall_s, 2)} (${r.arm.accepted})` : '-',
    r.takeoff ? `${num(r.takeoff.wall_s, 2)} (${r.takeoff.accepted})` : '-',
    r.arm ? `${num(r.arm.rtt_p50_s * 1000, 1)} / ${num(r.arm.rtt_max_s * 1000, 1)}` : '-',
    num(r.recorded_telemetry_loss_pct, 2),
    r.cpu_bound ? 'yes' : 'no',
  ];
  sections.push(`## The swarm at scale

\`build/bin/bench_swarm_scale --seconds 5 --cases ...\`: V vehicles in P \`swarm-agent run\`
processes (V/P each, 1,000 the most one process may fly: the QoS's instance limit) on UDP loopback,
with simple discovery or as clients of one Discovery Server (\`swarm-gs discovery-server\`), while
\`swarm-gs record\` records every topic and the benchmark watches as a fresh participant.
Processes past 101 on one host take the participant ids their ports were planned for. Columns:

- *discovered*: from the first vehicle process started until the benchmark has every vehicle's
  status (a ground station started with the swarm);
- *turns/due*: the control loops' turns run per turn due in the time they ran (1.000 keeps up),
  and *miss %*, the turns that started more than a period late. The simulation keeps to the wall
  clock whatever the loop does: a late turn runs the control steps it owes at once, so below 1.000
  the steps come in bursts, and telemetry latency grows with them;
- *CPU/veh* (per cent of one core) and *RSS/veh* over the 5 s steady part, the vehicle processes
  only; *telem Hz*: telemetry received per vehicle (20 Hz sent);
- *latency*: telemetry from the vehicle's publish to the benchmark, p50 / p99 (UDP; shared memory
  is off in every profile, see the README);
- *arm*, *takeoff* (once every vehicle was discovered): \`swarm-gs arm --agents all --expect V\`
  as a user runs it, wall time
  (listening until discovery has settled, 1 s at least, included) and vehicles that accepted; *RTT*:
  a vehicle's round trip from the command's first send to its answer, p50 / max;
- *loss*: telemetry the recorder saw lost (sequence gaps);
- *CPU-bound*: the processes wanted more than 85 % of the machine's cores, so the figures of that
  row are the CPU's, not the software's.

${table(
    ['vehicles', 'processes', 'discovery', 'discovered', 'turns/due', 'miss %', 'CPU/veh %',
     'RSS/veh MiB', 'telem Hz', 'latency ms', 'arm s (ok)', 'takeoff s (ok)', 'RTT ms',
     'loss %', 'CPU-bound'],
    swarm.map(row),
  )}

Targets of issue 15: 200 vehicle processes fully discovered within 10 s behind the server,
telemetry at its rate, arm and takeoff of all answered within 5 s.`);
}

const record = lines('record');
if (record) {
  const load = record.find((r) => r.case === 'swarm');
  const flood = record.filter((r) => r.case === 'flood');
  const best = Math.max(0, ...flood.filter((r) => r.lost === 0).map((r) => r.messages_per_s));
  sections.push(`## Recording

\`build/bin/bench_record --seconds 5\`: \`swarm-gs record\` writing every topic into an MCAP file.
${load ? `A 50-vehicle swarm (one process) at its default rates: ${load.messages_per_s.toFixed(0)} messages/s, ${load.lost} lost, the recorder using ${load.recorder_cpu_pct.toFixed(1)} % of one core.` : ''}
Then telemetry for 50 vehicle ids published by the benchmark at rising rates, each sample looked
for in the recording:

${table(
    ['published/s', 'recorded', 'lost', 'recorder CPU %'],
    flood.map((r) => [r.messages_per_s.toFixed(0), r.messages, r.lost, r.recorder_cpu_pct.toFixed(1)]),
  )}

Highest rate recorded with zero loss: ${best.toFixed(0)} messages/s.`);
}

const serve = lines('serve');
if (serve) {
  const ms = (v) => (v === null || v === undefined ? '-' : v.toFixed(1));
  sections.push(`## The live view

\`build/bin/bench_serve --vehicles 100 --seconds 20\`: one swarm-agent process flying the vehicles
(telemetry 20 Hz each), \`swarm-gs serve\`, and three clients at once: the official Foxglove client
subscribed to every channel, the dashboard in Debian's headless Chromium, and a Foxglove client that
stops reading. Lag: from the vehicle's stamp on a telemetry sample (the wall clock at speed 1) to the
client having decoded it; the *DDS reader* is the benchmark's own subscriber to the telemetry, the
lag the vehicles and DDS make before the server sees a sample; the dashboard's state is sampled at 20 Hz, so up to 50 ms of its lag is the
sampling.

${table(
    ['vehicles', 'server CPU %', 'server MiB', 'DDS reader p50 ms', 'p99 ms', 'Foxglove samples', 'Foxglove p50 ms', 'p99 ms', 'dashboard p50 ms', 'p99 ms', 'stalled client dropped'],
    serve.map((r) => [r.vehicles, (100 * r.server_cpu_share).toFixed(1), r.server_rss_mib.toFixed(0),
      ms(r.dds_lag_ms.p50), ms(r.dds_lag_ms.p99),
      r.foxglove_lag_ms.samples, ms(r.foxglove_lag_ms.p50), ms(r.foxglove_lag_ms.p99),
      ms(r.dashboard_lag_ms.p50), ms(r.dashboard_lag_ms.p99), r.stalled_client_closed ? 'yes' : 'no']),
  )}`);
}

const text = `# Benchmarks

Regenerated by \`bash scripts/bench.sh\` (this file is its output: do not edit it by hand). Measured
on ${machine.cpu} (${machine.cores} cores, ${machine.memory_gib} GiB), ${machine.os}, on
${machine.date}, commit ${machine.commit}. Figures from a shared VM vary by a few tens of per cent
between runs; a figure that the CPU bounds says so.

${sections.join('\n\n')}
`;
writeFileSync(out, text);
console.log(`benchmarks: wrote ${out} (${sections.length} section(s))`);
