// Helpers of the viewer tests: lugred and lugre bridge as child processes on free loopback
// ports, `lugre` commands, the Foxglove client over `ws`, lugre.v1.Sample decoded from the
// schema the bridge advertises (protobufjs, as Foxglove does), CSV traces.
import { spawn, execFileSync } from "node:child_process";
import { readFileSync } from "node:fs";
import { createInterface } from "node:readline";
import wsProtocol from "@foxglove/ws-protocol";
import protobuf from "protobufjs";
import descriptor from "protobufjs/ext/descriptor/index.js";
import WebSocket from "ws";

const { FoxgloveClient } = wsProtocol;

export const LUGRED = process.env.LUGRED;
export const LUGRE = process.env.LUGRE;

const children = [];
process.on("exit", () => children.forEach((c) => c.exitCode === null && c.kill("SIGKILL")));

// Starts cmd and resolves with the first stdout line that matches re (and the child).
function startUntil(cmd, args, re, what) {
  return new Promise((resolve, reject) => {
    const child = spawn(cmd, args, { stdio: ["ignore", "pipe", "pipe"] });
    children.push(child);
    let err = "";
    child.stderr.on("data", (d) => (err += d));
    const timer = setTimeout(() => reject(new Error(`${what} did not start: ${err}`)), 120000);
    const rl = createInterface({ input: child.stdout });
    rl.on("line", (line) => {
      const m = line.match(re);
      if (m) {
        clearTimeout(timer);
        resolve({ child, m, stderr: () => err });
      }
    });
    child.on("exit", (code) => reject(new Error(`${what} exited (${code}): ${err}`)));
  });
}

export async function startLugred(extra = []) {
  const { child, m } = await startUntil(
    LUGRED,
    ["--rpc", "tcp://127.0.0.1:*", "--pub", "tcp://127.0.0.1:*", "--log-level", "warn", ...extra],
    /rpc=(\S+) pub=(\S+)/,
    "lugred",
  );
  return { child, rpc: m[1], pub: m[2] };
}

// lugre --server rpc bridge --listen 127.0.0.1:0 ...: resolves with its port.
export async function startBridge(rpc, extra = []) {
  const r = await startUntil(
    LUGRE,
    ["--server", rpc, "bridge", "--listen", "127.0.0.1:0", "--list-every", "0.1", ...extra],
    /wss?:\/\/127\.0\.0\.1:(\d+)/,
    "lugre bridge",
  );
  return { child: r.child, port: Number(r.m[1]), stderr: r.stderr };
}

// Stops a child with SIGTERM and resolves with its exit code.
export function stop(child) {
  return new Promise((resolve) => {
    if (child.exitCode !== null) return resolve(child.exitCode);
    child.once("exit", (code) => resolve(code));
    child.kill("SIGTERM");
  });
}

export function lugre(rpc, ...args) {
  return execFileSync(LUGRE, ["--server", rpc, ...args], { encoding: "utf8" });
}

// The trace CSV of `lugre trace ID --seq`: Map seq -> row of numbers.
export function readTraceCsv(text) {
  const lines = text.trim().split("\n");
  const head = lines.shift().split(",");
  const rows = new Map();
  for (const l of lines) {
    const v = l.split(",").map(Number);
    const o = {};
    head.forEach((h, i) => (o[h] = v[i]));
    rows.set(o.seq, o);
  }
  return { head, rows };
}

// The message type named schemaName from a base64 (or binary) FileDescriptorSet.
export function sampleType(schema, schemaName = "lugre.v1.Sample") {
  const bytes = typeof schema === "string" ? Buffer.from(schema, "base64") : schema;
  const set = descriptor.FileDescriptorSet.decode(bytes);
  return protobuf.Root.fromDescriptor(set).lookupType(schemaName);
}

export function connect(port, subprotocol) {
  const ws = new WebSocket(`ws://127.0.0.1:${port}`, [subprotocol]);
  return { ws, client: new FoxgloveClient({ ws }) };
}

export function sleep(ms) {
  return new Promise((r) => setTimeout(r, ms));
}

export async function waitFor(pred, ms, what) {
  const t0 = Date.now();
  while (!pred()) {
    if (Date.now() - t0 > ms) throw new Error(`timed out waiting for ${what}`);
    await sleep(50);
  }
}

// The fields a Sample shares with a trace CSV row.
export const FIELDS = [
  ["t", "timestamp"],
  ["x", "x"],
  ["v", "v"],
  ["z", "z"],
  ["l", "l"],
  ["F", "friction"],
  ["vp", "vp"],
  ["u", "u"],
];

// Compares decoded samples (objects with Long-free numbers) to CSV rows; returns mismatches.
export function compare(samples, rows) {
  const bad = [];
  for (const s of samples) {
    const r = rows.get(Number(s.seq));
    if (!r) {
      bad.push(`seq ${s.seq}: not in the trace`);
      continue;
    }
    for (const [c, f] of FIELDS)
      if (!Object.is(r[c], s[f] ?? 0)) bad.push(`seq ${s.seq} ${f}: ${s[f]} != ${r[c]}`);
  }
  return bad;
}

export function readText(p) {
  return readFileSync(p, "utf8");
}

// Exit code that CTest counts as skipped (SKIP_RETURN_CODE).
export const SKIP = 77;

// A test that cannot run here: says why and exits SKIP, or 1 with LUGRE_TESTS_NO_SKIP set
// (CI, where everything it needs is installed: a broken set-up must not pass for a skip).
export function skip(why) {
  const no = process.env.LUGRE_TESTS_NO_SKIP;
  if (no && no !== "0") {
    console.error(`FAILED (LUGRE_TESTS_NO_SKIP is set, so no skip): ${why}`);
    process.exit(1);
  }
  console.log(`skipped: ${why}`);
  process.exit(SKIP);
}
