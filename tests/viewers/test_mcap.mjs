// Foxglove's own MCAP reader (@mcap/core) on lugre's recordings: `lugre monitor --record
// FILE.mcap` and `lugre monitor --record FILE.csv` follow the same run, and every MCAP message
// decodes (with the file's own schema) to the CSV row of the same sample; `lugre trace ID
// --out FILE.mcap` equals `lugre trace ID --seq`. The stream reader walks every record to the
// closing magic; the indexed reader reads the summary (schema, channel metadata, statistics).
import assert from "node:assert/strict";
import { spawn } from "node:child_process";
import { mkdtempSync, readFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { FIELDS, LUGRE, lugre, readTraceCsv, sampleType, startLugred, stop } from "./lib.mjs";

const STEPS = 3000;
const dir = mkdtempSync(join(tmpdir(), "lugre-mcap-"));

function readAll(path) {
  const r = new McapStreamReader({ validateCrcs: true });
  r.append(readFileSync(path));
  const recs = [];
  for (let rec; (rec = r.nextRecord()); ) recs.push(rec);
  assert.ok(r.done(), `${path}: the stream reader reached the end`);
  return recs;
}

async function summary(path) {
  const buf = readFileSync(path);
  const readable = {
    size: async () => BigInt(buf.length),
    read: async (off, len) => buf.subarray(Number(off), Number(off + len)),
  };
  return McapIndexedReader.Initialize({ readable });
}

function decodeMessages(recs) {
  const schemas = new Map(), channels = new Map(), out = [];
  for (const r of recs) {
    if (r.type === "Schema") schemas.set(r.id, sampleType(r.data, r.name));
    else if (r.type === "Channel") channels.set(r.id, r);
    else if (r.type === "Message") {
      const ch = channels.get(r.channelId);
      const s = schemas.get(ch.schemaId).toObject(schemas.get(ch.schemaId).decode(r.data),
        { longs: Number, enums: String, defaults: true });
      out.push({ ...s, logTime: r.logTime, sequence: r.sequence, channel: ch });
    }
  }
  return out;
}

function check(msgs, rows, what) {
  assert.equal(msgs.length, rows.length, `${what}: message count`);
  msgs.forEach((m, i) => {
    for (const [c, f] of FIELDS) assert.ok(Object.is(rows[i][c], m[f]), `${what} #${i} ${f}: ${m[f]} != ${rows[i][c]}`);
    assert.equal(m.logTime, BigInt(Math.round(m.timestamp * 1e9)), `${what} #${i}: log time`);
    assert.equal(m.sequence, m.seq % 2 ** 32);
  });
}

function monitor(rpc, id, file) {
  return new Promise((resolve, reject) => {
    const c = spawn(LUGRE, ["--server", rpc, "monitor", String(id), "--no-tty", "--record", file,
      "--until-idle", "1500"], { stdio: ["ignore", "ignore", "pipe"] });
    let err = "";
    c.stderr.on("data", (d) => (err += d));
    c.on("exit", (code) => (code === 0 ? resolve(err) : reject(new Error(`monitor ${file}: ${code} ${err}`))));
  });
}

const d = await startLugred();
try {
  const id = Number(lugre(d.rpc, "create", "--stream", "--ring", "10000", "--label", "mcap",
    "--dt", "0.001").trim());
  const csvPath = join(dir, "run.csv"), mcapPath = join(dir, "run.mcap");
  const mons = [monitor(d.rpc, id, csvPath), monitor(d.rpc, id, mcapPath)];
  await new Promise((r) => setTimeout(r, 1000));
  for (let i = 0; i < 3; i++) lugre(d.rpc, "step", String(id), "--count", String(STEPS / 3));
  await Promise.all(mons);

  // the monitor's two recordings of one run
  const csv = readFileSync(csvPath, "utf8").trim().split("\n");
  const head = csv.shift().split(",");
  const rows = csv.map((l) => Object.fromEntries(l.split(",").map((v, i) => [head[i], Number(v)])));
  const recs = readAll(mcapPath);
  assert.equal(recs[0].type, "Header");
  assert.equal(recs.at(-1).type, "Footer");
  const msgs = decodeMessages(recs);
  check(msgs, rows, "monitor");
  assert.equal(rows.length, STEPS);
  const sum = await summary(mcapPath);
  assert.equal(sum.statistics.messageCount, BigInt(STEPS));
  const ch = [...sum.channelsById.values()][0];
  assert.equal(ch.topic, `/lugre/session/${id}`);
  assert.equal(ch.messageEncoding, "protobuf");
  assert.equal(ch.metadata.get("preset"), "paper-fig4");
  assert.equal(ch.metadata.get("config_version"), "1");
  assert.ok(JSON.parse(ch.metadata.get("params")).Fs > 0, "params in the channel metadata");
  assert.equal([...sum.schemasById.values()][0].name, "lugre.v1.Sample");

  // lugre trace --out FILE.mcap against lugre trace --seq
  const tPath = join(dir, "trace.mcap");
  lugre(d.rpc, "trace", String(id), "--out", tPath);
  const trows = [...readTraceCsv(lugre(d.rpc, "trace", String(id), "--seq")).rows.values()];
  const tmsgs = decodeMessages(readAll(tPath));
  check(tmsgs, trows, "trace");
  assert.deepEqual(tmsgs.map((m) => m.seq), trows.map((r) => r.seq));
  console.log(`monitor: ${msgs.length} MCAP messages equal to the CSV rows; trace: ${tmsgs.length}`);
} finally {
  await stop(d.child);
}
