// What the bridge drops on purpose and what it loses. A 10 kHz session (dt 0.1 ms) reaches a
// Foxglove client decimated to --max-rate 1000 samples per simulated second, with no loss
// reported; a bridge stopped (SIGSTOP) while a session with a 64-sample ring steps far ahead,
// on a lugred whose PUB drops (--pub-hwm 1), loses samples: the client gets a status warning
// naming them, and the bridge's summary counts them.
import assert from "node:assert/strict";
import { connect, lugre, sampleType, sleep, startBridge, startLugred, stop, waitFor } from "./lib.mjs";

function follow(port, topic) {
  const { client } = connect(port, "foxglove.websocket.v1");
  const st = { samples: [], statuses: [], type: null };
  client.on("advertise", (chs) => {
    for (const ch of chs) if (ch.topic === topic && !st.type) {
      st.type = sampleType(ch.schema);
      client.subscribe(ch.id);
    }
  });
  client.on("status", (s) => st.statuses.push(s));
  client.on("message", (m) => st.samples.push(st.type.toObject(
    st.type.decode(new Uint8Array(m.data.buffer, m.data.byteOffset, m.data.byteLength)),
    { longs: Number, defaults: true })));
  return { client, st };
}

// decimation
{
  const d = await startLugred();
  const bridge = await startBridge(d.rpc, ["--max-rate", "1000"]);
  try {
    const id = lugre(d.rpc, "create", "--stream", "--dt", "0.0001", "--ring", "100000").trim();
    const { client, st } = follow(bridge.port, `/lugre/session/${id}`);
    let steps = 0;
    for (; !st.samples.length; steps++) {
      assert.ok(steps < 300, "nothing arrived");
      lugre(d.rpc, "step", id);
      await sleep(200);
    }
    const t0 = st.samples[0].timestamp;
    for (let i = 0; i < 4; i++) lugre(d.rpc, "step", id, "--count", "5000"); // 2 simulated s
    steps += 20000;
    const tEnd = (steps - 1) * 1e-4;
    await waitFor(() => st.samples.length && st.samples.at(-1).timestamp >= tEnd - 1e-3 - 1e-9,
      120000, "the decimated samples");
    await sleep(500);
    const span = st.samples.at(-1).timestamp - t0;
    const rate = (st.samples.length - 1) / span;
    console.log(`decimated: ${st.samples.length} samples over ${span.toFixed(4)} simulated s = ${rate.toFixed(1)}/s`);
    assert.ok(rate > 990 && rate <= 1000.5, `rate ${rate}`);
    for (let i = 1; i < st.samples.length; i++)
      assert.ok(st.samples[i].timestamp - st.samples[i - 1].timestamp >= 1e-3 - 1e-9);
    assert.equal(st.statuses.filter((s) => s.level > 0).length, 0);
    client.close();
  } finally {
    assert.equal(await stop(bridge.child), 0);
    await stop(d.child);
  }
  assert.match(bridge.stderr(), / 0 lost /);
  assert.doesNotMatch(bridge.stderr(), / 0 decimated /);
}

// loss
{
  const d = await startLugred(["--pub-hwm", "1"]);
  const bridge = await startBridge(d.rpc);
  try {
    const id = lugre(d.rpc, "create", "--stream", "--ring", "64").trim();
    const { client, st } = follow(bridge.port, `/lugre/session/${id}`);
    for (let steps = 0; !st.samples.length; steps++) {
      assert.ok(steps < 300, "nothing arrived");
      lugre(d.rpc, "step", id);
      await sleep(200);
    }
    process.kill(bridge.child.pid, "SIGSTOP");
    for (let i = 0; i < 20; i++) lugre(d.rpc, "step", id, "--count", "1000");
    process.kill(bridge.child.pid, "SIGCONT");
    lugre(d.rpc, "step", id, "--count", "10"); // a batch after the gap reveals it
    await waitFor(() => st.statuses.some((s) => s.level === 1 && /lost/.test(s.message)), 120000,
      "a status warning about lost samples");
    const warn = st.statuses.find((s) => /lost/.test(s.message));
    console.log(`lost: status "${warn.message}"`);
    assert.match(warn.message, new RegExp(`session ${id}: \\d+ samples lost`));
    client.close();
  } finally {
    assert.equal(await stop(bridge.child), 0);
    await stop(d.child);
  }
  const lost = Number(bridge.stderr().match(/(\d+) lost/)[1]);
  assert.ok(lost > 0, bridge.stderr());
}
