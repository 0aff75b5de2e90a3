// bench_bridge.mjs: lugre bridge on a session streaming at 1 kHz in real time (dt 1 ms, factor
// 1). Prints, for one Foxglove client and then ten at once: samples per second delivered to
// each client, the end-to-end lag (arrival at the client minus the sample's wall time, i.e.
// the session's created_ms + its simulation time) median and p99, the bridge's CPU share
// (utime + stime from /proc/PID/stat over the phase), and the lost counts (gaps in seq at the
// clients, samples the bridge reported lost). The baseline, measured in the same run, is a
// direct subscriber of lugred's stream (`lugre watch`, CSV lines timestamped on arrival).
//
//   node bench/bench_bridge.mjs [--seconds 10] [--build build/default]
// (needs tests/viewers/setup.sh: the packages of tests/viewers)
import { spawn } from "node:child_process";
import { readFileSync } from "node:fs";
import { createInterface } from "node:readline";
import { dirname, join, resolve } from "node:path";
import { fileURLToPath } from "node:url";

const here = dirname(fileURLToPath(import.meta.url));
const arg = (name, def) => {
  const i = process.argv.indexOf(name);
  return i > 0 ? process.argv[i + 1] : def;
};
const SECONDS = Number(arg("--seconds", "10"));
const build = resolve(arg("--build", join(here, "..", "build", "default")));
process.env.LUGRED ||= join(build, "bin", "lugred");
process.env.LUGRE ||= join(build, "bin", "lugre");
const { connect, lugre, sampleType, sleep, startBridge, startLugred, stop, waitFor } =
  await import("../tests/viewers/lib.mjs");

const TICK = 100 / 1; // clock ticks per second (sysconf(_SC_CLK_TCK) on Linux is 100)
function cpuTicks(pid) {
  const f = readFileSync(`/proc/${pid}/stat`, "utf8").split(") ")[1].split(" ");
  return Number(f[11]) + Number(f[12]); // utime, stime (fields 14, 15)
}

function quantile(v, q) {
  if (!v.length) return NaN;
  const s = Float64Array.from(v).sort();
  return s[Math.min(s.length - 1, Math.floor(q * s.length))];
}

// One Foxglove client subscribed to the session's channel.
async function client(port, chTopic) {
  const { client: c } = connect(port, "foxglove.websocket.v1");
  const st = { n: 0, lags: [], lastSeq: -1, gaps: 0, lostStatus: 0, type: null, ch: null, on: false };
  c.on("advertise", (chs) => {
    for (const ch of chs) if (ch.topic === chTopic && !st.ch) {
      st.ch = ch;
      st.type = sampleType(ch.schema);
      c.subscribe(ch.id);
    }
  });
  c.on("status", (s) => /lost/.test(s.message) && st.lostStatus++);
  c.on("message", (m) => {
    const now = Date.now();
    const s = st.type.decode(new Uint8Array(m.data.buffer, m.data.byteOffset, m.data.byteLength));
    const seq = Number(s.seq);
    if (st.lastSeq >= 0 && seq !== st.lastSeq + 1) st.gaps += seq - st.lastSeq - 1;
    st.lastSeq = seq;
    if (st.on) {
      st.n++;
      st.lags.push(now - (st.t0 + s.timestamp * 1000));
    }
  });
  await waitFor(() => st.ch, 10000, "the channel");
  return { c, st };
}

async function phase(name, clients, bridgePid, t0) {
  await sleep(1000); // settle
  clients.forEach(({ st }) => { st.t0 = t0; st.n = 0; st.lags = []; st.on = true; });
  const c0 = cpuTicks(bridgePid), w0 = Date.now();
  await sleep(SECONDS * 1000);
  const c1 = cpuTicks(bridgePid), w1 = Date.now();
  clients.forEach(({ st }) => (st.on = false));
  const wall = (w1 - w0) / 1000;
  const lags = clients.flatMap(({ st }) => st.lags);
  const rates = clients.map(({ st }) => st.n / wall);
  const out = {
    phase: name, clients: clients.length,
    samples_per_s_per_client_min: Math.min(...rates), samples_per_s_per_client_max: Math.max(...rates),
    samples_per_s_total: rates.reduce((a, b) => a + b, 0),
    lag_ms_median: quantile(lags, 0.5), lag_ms_p99: quantile(lags, 0.99),
    bridge_cpu_percent: (100 * (c1 - c0)) / TICK / wall,
    lost_seq_gaps: clients.reduce((a, { st }) => a + st.gaps, 0),
    lost_status: clients.reduce((a, { st }) => a + st.lostStatus, 0),
  };
  return out;
}

// The baseline: lugre watch on lugred's stream directly.
async function baseline(rpc, id, t0) {
  const w = spawn(process.env.LUGRE, ["--server", rpc, "watch", String(id)], { stdio: ["ignore", "pipe", "ignore"] });
  const lags = [];
  let on = false, n = 0;
  createInterface({ input: w.stdout }).on("line", (l) => {
    const t = Number(l.split(",")[0]);
    if (on && Number.isFinite(t)) { lags.push(Date.now() - (t0 + t * 1000)); n++; }
  });
  await sleep(1000);
  on = true;
  const w0 = Date.now();
  await sleep(SECONDS * 1000);
  on = false;
  const wall = (Date.now() - w0) / 1000;
  await stop(w);
  return { phase: "baseline: lugre watch (direct SUB of lugred)", clients: 1,
    samples_per_s_total: n / wall, lag_ms_median: quantile(lags, 0.5), lag_ms_p99: quantile(lags, 0.99) };
}

const d = await startLugred();
const bridge = await startBridge(d.rpc);
const results = [];
try {
  const info = JSON.parse(lugre(d.rpc, "create", "--realtime", "1", "--dt", "0.001", "--stream",
    "--ring", "100000", "--json"));
  const topic = `/lugre/session/${info.id}`;
  const t0 = info.created_ms;
  results.push(await baseline(d.rpc, info.id, t0));
  const one = [await client(bridge.port, topic)];
  results.push(await phase("bridge, 1 Foxglove client", one, bridge.child.pid, t0));
  const ten = [...one];
  while (ten.length < 10) ten.push(await client(bridge.port, topic));
  results.push(await phase("bridge, 10 Foxglove clients at once", ten, bridge.child.pid, t0));
  ten.forEach(({ c }) => c.close());
} finally {
  await stop(bridge.child);
  await stop(d.child);
}
const fmt = (v) => (typeof v === "number" ? (Number.isInteger(v) ? String(v) : v.toFixed(2)) : v);
for (const r of results) console.log(Object.entries(r).map(([k, v]) => `${k}=${fmt(v)}`).join("  "));
const base = results[0];
for (const r of results.slice(1))
  console.log(`${r.phase}: lag median ${fmt(r.lag_ms_median)} ms vs ${fmt(base.lag_ms_median)} ms direct ` +
    `(ratio ${fmt(r.lag_ms_median / base.lag_ms_median)}), p99 ${fmt(r.lag_ms_p99)} vs ${fmt(base.lag_ms_p99)} ms`);
console.log(`bridge summary: ${bridge.stderr().trim()}`);
