// lugred SIGKILLed under lugre bridge: the bridge stays up and tells its clients, in the words
// every lugre program uses ("lugred at EP stopped answering"), as an error status; a daemon
// back on the same endpoints is followed again ("answers again") and its sessions advertised.
// The page shows the same: the status line turns red with those words, then changes back.
// The time from the kill to the status is printed as a figure, not asserted.
import assert from "node:assert/strict";
import { spawn } from "node:child_process";
import { existsSync, mkdtempSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { connect, lugre, startBridge, startLugred, stop, waitFor } from "./lib.mjs";

const DEADLINE_MS = 60000; // generous: a state waited on, not a measurement
const CHROMIUM = process.env.CHROMIUM || "/usr/bin/chromium";

// lugred again on the endpoints of d, resolved once it prints its readiness line
function restart(d) {
  return new Promise((resolve, reject) => {
    const child = spawn(process.env.LUGRED, ["--rpc", d.rpc, "--pub", d.pub, "--log-level", "warn"],
      { stdio: ["ignore", "pipe", "inherit"] });
    process.on("exit", () => child.exitCode === null && child.kill("SIGKILL"));
    child.stdout.on("data", (b) => String(b).includes("rpc=") && resolve({ ...d, child }));
    child.on("exit", (code) => reject(new Error(`lugred did not restart (${code})`)));
  });
}

async function page(port) {
  if (!existsSync(CHROMIUM)) return null;
  const { default: puppeteer } = await import("puppeteer-core");
  const browser = await puppeteer.launch({
    executablePath: CHROMIUM, headless: true, timeout: 120000, protocolTimeout: 120000,
    args: ["--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
      `--user-data-dir=${mkdtempSync(join(tmpdir(), "lugre-chromium-"))}`],
  });
  const p = await browser.newPage();
  await p.goto(`http://127.0.0.1:${port}/`, { waitUntil: "load", timeout: 120000 });
  return { browser, p };
}

let d = await startLugred();
const bridge = await startBridge(d.rpc);
let ui = null;
try {
  const id = Number(lugre(d.rpc, "create", "--stream", "--label", "gone").trim());
  const { ws, client } = connect(bridge.port, "foxglove.websocket.v1");
  const statuses = [];
  const channels = new Map();
  client.on("status", (s) => statuses.push(s));
  client.on("advertise", (chs) => chs.forEach((c) => channels.set(c.id, c)));
  client.on("unadvertise", (ids) => ids.forEach((i) => channels.delete(i)));
  await waitFor(() => [...channels.values()].some((c) => c.topic.endsWith(`/${id}`)), DEADLINE_MS,
    "the session's channel");
  // its label and preset come with it, and the page shows them beside the checkbox
  const ch = [...channels.values()].find((c) => c.topic === `/lugre/session/${id}`);
  assert.deepEqual(ch.lugre, { label: "gone", preset: "paper-fig4" });
  ui = await page(bridge.port);
  if (ui) {
    await ui.p.waitForFunction((t) => document.body.innerText.includes(t), { timeout: 120000 },
      `/lugre/session/${id}: gone (paper-fig4)`);
    // the inputs' panels (vp, u): hidden until the header's box is ticked
    const shown = () => ui.p.$$eval(".input-plot", (d) => d.filter((e) => e.offsetParent).length);
    assert.equal(await shown(), 0);
    await ui.p.click("#inputs");
    assert.equal(await shown(), 2, "vp and u shown with the box ticked");
  }
  const words = `lugred at ${d.rpc} stopped answering`;
  d.child.kill("SIGKILL");
  const t0 = Date.now();
  await waitFor(() => statuses.some((s) => s.level === 2 && s.message === words), DEADLINE_MS,
    `an error status "${words}"`);
  console.log(`detection: the bridge's status came ${((Date.now() - t0) / 1000).toFixed(2)} s after the kill`);
  if (ui) {
    await ui.p.waitForFunction((t) => {
      const e = document.querySelector("#status");
      return e.textContent === t && e.className === "down";
    }, { timeout: DEADLINE_MS }, words);
  }
  assert.equal(bridge.child.exitCode, null, "the bridge keeps running");
  console.log("the page shows it; lugred again on the same endpoints");
  d = await restart(d);
  await waitFor(() => statuses.some((s) => s.message === `lugred at ${d.rpc} answers again`),
    DEADLINE_MS, "the status that lugred answers again");
  if (ui) {
    await ui.p.waitForFunction(() => document.querySelector("#status").className === "",
      { timeout: DEADLINE_MS });
  }
  console.log("the bridge follows it again");
  // the new daemon's sessions are followed: one created now is advertised
  const id2 = Number(lugre(d.rpc, "create", "--stream", "--label", "back").trim());
  await waitFor(() => [...channels.values()].some((c) => c.topic.endsWith(`/${id2}`)), DEADLINE_MS,
    "a session of the daemon that came back");
  assert.match(bridge.stderr(), /stopped answering; waiting for it/);
  ws.close();
} finally {
  if (ui) await ui.browser.close();
  await stop(bridge.child);
  await stop(d.child);
}
