// Foxglove's own client (@foxglove/ws-protocol) through lugre bridge, under both subprotocol
// names: serverInfo with the "time" capability, the session advertised with the
// lugre.v1.Sample schema, subscribe, samples decoded with that schema equal to what ReadTrace
// (lugre trace --seq) returns, time messages in simulation time; a session destroyed is
// unadvertised; a session created later is advertised to a client already connected.
import assert from "node:assert/strict";
import { compare, connect, lugre, readTraceCsv, sampleType, startBridge, startLugred, stop,
  waitFor } from "./lib.mjs";

const STEPS = 500;

async function run(subprotocol, d, bridge) {
  const id = Number(lugre(d.rpc, "create", "--stream", "--ring", "10000", "--label", subprotocol).trim());
  const { ws, client } = connect(bridge.port, subprotocol);
  let info = null;
  const channels = new Map();
  const gone = [];
  const samples = [];
  const times = [];
  const statuses = [];
  let type = null;
  client.on("serverInfo", (i) => (info = i));
  client.on("advertise", (chs) => chs.forEach((c) => channels.set(c.id, c)));
  client.on("unadvertise", (ids) => gone.push(...ids));
  client.on("time", (t) => times.push(t.timestamp));
  client.on("status", (s) => statuses.push(s));
  client.on("message", (m) => {
    const bytes = new Uint8Array(m.data.buffer, m.data.byteOffset, m.data.byteLength);
    const s = type.toObject(type.decode(bytes), { longs: Number, enums: String, defaults: true });
    s.logTime = m.timestamp;
    samples.push(s);
  });
  await waitFor(() => info && [...channels.values()].some((c) => c.topic.endsWith(`/${id}`)), 60000,
    `${subprotocol}: serverInfo and the session's channel`);
  assert.equal(ws.protocol, subprotocol);
  assert.ok(info.capabilities.includes("time"));
  const ch = [...channels.values()].find((c) => c.topic === `/lugre/session/${id}`);
  assert.equal(ch.encoding, "protobuf");
  assert.equal(ch.schemaName, "lugre.v1.Sample");
  assert.equal(ch.schemaEncoding, "protobuf");
  type = sampleType(ch.schema, ch.schemaName);
  client.subscribe(ch.id);
  // one step at a time until the subscription is in force (no ack in the protocol)
  let steps = 0;
  for (; samples.length === 0; steps++) {
    assert.ok(steps < 300, "no sample after the subscribe");
    lugre(d.rpc, "step", String(id));
    await new Promise((r) => setTimeout(r, 200));
  }
  lugre(d.rpc, "step", String(id), "--count", String(STEPS));
  steps += STEPS;
  await waitFor(() => samples.length && samples.at(-1).seq === steps - 1, 120000,
    `${subprotocol}: samples up to seq ${steps - 1}`);
  const { rows } = readTraceCsv(lugre(d.rpc, "trace", String(id), "--seq"));
  assert.equal(rows.size, steps);
  assert.deepEqual(compare(samples, rows), []);
  const first = samples[0].seq;
  assert.deepEqual(samples.map((s) => s.seq), [...rows.keys()].filter((q) => q >= first));
  assert.ok(samples.length >= STEPS);
  for (const s of samples) {
    assert.equal(s.session_id, id);
    assert.ok(s.phase === "PHASE_STICK" || s.phase === "PHASE_SLIP");
    assert.equal(s.logTime, BigInt(Math.round(s.timestamp * 1e9)));
  }
  assert.ok(times.length > 0, "time messages");
  assert.ok(times.at(-1) <= samples.at(-1).logTime);
  assert.equal(statuses.filter((s) => s.level > 0).length, 0, JSON.stringify(statuses));
  // a second session appears for this connected client; destroying it unadvertises it
  const id2 = Number(lugre(d.rpc, "create", "--stream").trim());
  await waitFor(() => [...channels.values()].some((c) => c.topic === `/lugre/session/${id2}`), 60000,
    "the new session advertised");
  lugre(d.rpc, "destroy", String(id2));
  await waitFor(() => gone.includes(id2), 60000, "the destroyed session unadvertised");
  client.close();
  console.log(`${subprotocol}: ${samples.length} samples equal to ReadTrace's, ${times.length} time messages`);
}

const d = await startLugred();
const bridge = await startBridge(d.rpc);
try {
  await run("foxglove.websocket.v1", d, bridge);
  await run("foxglove.sdk.v1", d, bridge);
} finally {
  assert.equal(await stop(bridge.child), 0, bridge.stderr());
  await stop(d.child);
}
console.log(bridge.stderr().trim());
