// The backfill (issue 23): a client that subscribes to a session after it ran first gets the
// session's recent trace from lugred's ring (the last --backfill samples), then the live
// samples, with no gap and no double between them (by seq), and values equal to what
// ReadTrace (lugre trace --seq) returns. The session steps before the bridge starts, while
// the bridge runs with no client, and after the subscriptions; a second client that
// subscribes when the session is idle gets exactly the last --backfill samples; a client gets
// 8 backfills under way at most.
import assert from "node:assert/strict";
import { compare, connect, lugre, readTraceCsv, sampleType, startBridge, startLugred, stop,
  waitFor } from "./lib.mjs";

const N = 500; // --backfill

// A Foxglove client that subscribes to session id's channel and collects its samples.
async function follower(port, id) {
  const { ws, client } = connect(port, "foxglove.websocket.v1");
  const f = { ws, client, samples: [], statuses: [], ch: null, type: null };
  client.on("advertise", (chs) => {
    const ch = chs.find((c) => c.topic === `/lugre/session/${id}`);
    if (ch) f.ch = ch;
  });
  client.on("status", (s) => f.statuses.push(s));
  client.on("message", (m) => {
    const bytes = new Uint8Array(m.data.buffer, m.data.byteOffset, m.data.byteLength);
    f.samples.push(f.type.toObject(f.type.decode(bytes), { longs: Number, defaults: true }));
  });
  await waitFor(() => f.ch, 60000, `session ${id} advertised`);
  f.type = sampleType(f.ch.schema, f.ch.schemaName);
  return f;
}

const seqs = (f) => f.samples.map((s) => s.seq);
const last = (f) => (f.samples.length ? f.samples.at(-1).seq : -1);
const range = (a, b) => Array.from({ length: b - a }, (_, i) => a + i); // [a, b)

function assertRun(f, from, to, what) {
  assert.deepEqual(seqs(f), range(from, to), `${what}: seqs ${from}..${to - 1}, once each`);
}

const d = await startLugred();
const id = Number(lugre(d.rpc, "create", "--stream", "--ring", "10000", "--dt", "0.001",
  "--label", "backfill").trim());
lugre(d.rpc, "step", String(id), "--count", "400"); // before the bridge runs
const bridge = await startBridge(d.rpc, ["--backfill", String(N), "--max-rate", "0"]);
try {
  // the bridge follows the session (advertised), then it runs on with no client subscribed
  const a = await follower(bridge.port, id);
  lugre(d.rpc, "step", String(id), "--count", "200");
  a.client.subscribe(a.ch.id);
  // the backfill: the samples from before the subscription (no live ones come)
  await waitFor(() => last(a) >= 599, 60000, "the first client: the samples before it subscribed");
  // live samples after it: the run must join up with the backfill
  lugre(d.rpc, "step", String(id), "--count", "300");
  await waitFor(() => last(a) >= 899, 120000, "the first client: samples up to seq 899");
  const first = a.samples[0].seq;
  // the backfill ends where the bridge's subscriber stood (600 at most), so it starts at or
  // before 600 - N
  assert.ok(first <= 600 - N, `the first client's first sample is seq ${first}: no backfill`);
  assertRun(a, first, 900, "the first client");

  // a second client subscribes while the session is idle: exactly the last N samples
  const b = await follower(bridge.port, id);
  b.client.subscribe(b.ch.id);
  await waitFor(() => last(b) >= 899, 60000, "the second client: its backfill");
  lugre(d.rpc, "step", String(id), "--count", "100");
  await waitFor(() => last(a) >= 999 && last(b) >= 999, 120000, "both clients: seq 999");
  assertRun(a, first, 1000, "the first client, then live");
  assertRun(b, 900 - N, 1000, "the second client: the last --backfill samples, then live");

  const { rows } = readTraceCsv(lugre(d.rpc, "trace", String(id), "--seq"));
  assert.equal(rows.size, 1000);
  assert.deepEqual(compare(a.samples, rows), []);
  assert.deepEqual(compare(b.samples, rows), []);
  for (const f of [a, b])
    assert.equal(f.statuses.filter((s) => s.level > 0).length, 0, JSON.stringify(f.statuses));

  // a client that subscribes 12 times at once: 8 backfills under way per connection at most,
  // the other 4 subscriptions start live and are told
  const c = await follower(bridge.port, id);
  const bySub = new Map();
  c.client.on("message", (m) => bySub.set(m.subscriptionId, (bySub.get(m.subscriptionId) || 0) + 1));
  c.ws.send(JSON.stringify({ op: "subscribe",
    subscriptions: range(100, 112).map((k) => ({ id: k, channelId: c.ch.id })) }));
  await waitFor(() => bySub.size === 8 && [...bySub.values()].every((n) => n === N) &&
    c.statuses.length === 4, 60000, "8 backfills and 4 statuses");
  for (const s of c.statuses) assert.match(s.message, /no recent trace \(too many at once\)/);
  a.client.close();
  b.client.close();
  c.client.close();
  console.log(`first client: seqs ${first}..999 (${a.samples.length}); second: ` +
    `${900 - N}..999 (${b.samples.length})`);
} finally {
  assert.equal(await stop(bridge.child), 0, bridge.stderr());
  await stop(d.child);
}
console.log(bridge.stderr().trim());
