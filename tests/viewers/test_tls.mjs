// lugre bridge with --tls-cert/--tls-key (libwebsockets with OpenSSL): Foxglove's client over
// wss:// gets serverInfo and the session's channel, and the page comes over https://, on a
// self-signed certificate made here with openssl (skipped without the openssl program).
import assert from "node:assert/strict";
import { execFileSync } from "node:child_process";
import { mkdtempSync } from "node:fs";
import https from "node:https";
import { tmpdir } from "node:os";
import { join } from "node:path";
import wsProtocol from "@foxglove/ws-protocol";
import WebSocket from "ws";
import { lugre, skip, startBridge, startLugred, stop, waitFor } from "./lib.mjs";

const dir = mkdtempSync(join(tmpdir(), "lugre-tls-"));
const cert = join(dir, "cert.pem"), key = join(dir, "key.pem");
try {
  execFileSync("openssl", ["req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout", key, "-out",
    cert, "-days", "2", "-subj", "/CN=127.0.0.1"], { stdio: "ignore" });
} catch {
  skip("no openssl program to make a certificate");
}
const d = await startLugred();
const bridge = await startBridge(d.rpc, ["--tls-cert", cert, "--tls-key", key]);
try {
  const id = Number(lugre(d.rpc, "create", "--stream").trim());
  const ws = new WebSocket(`wss://127.0.0.1:${bridge.port}`, ["foxglove.sdk.v1"],
    { rejectUnauthorized: false });
  const client = new wsProtocol.FoxgloveClient({ ws });
  let info = null;
  const topics = [];
  client.on("serverInfo", (i) => (info = i));
  client.on("advertise", (chs) => topics.push(...chs.map((c) => c.topic)));
  await waitFor(() => info && topics.includes(`/lugre/session/${id}`), 60000, "serverInfo over wss");
  client.close();
  const page = await new Promise((resolve, reject) =>
    https.get(`https://127.0.0.1:${bridge.port}/`, { rejectUnauthorized: false }, (res) => {
      let body = "";
      res.on("data", (c) => (body += c));
      res.on("end", () => resolve({ status: res.statusCode, body }));
    }).on("error", reject));
  assert.equal(page.status, 200, `https status ${page.status}`); // the page is built by the test run
  assert.ok(page.body.includes("lugre bridge"));
  console.log(`wss:// and https:// served (page status ${page.status})`);
} finally {
  assert.equal(await stop(bridge.child), 0, bridge.stderr());
  await stop(d.child);
}
