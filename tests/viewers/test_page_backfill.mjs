// The page shows a session's recent trace at once (issue 23): opened after the session ran,
// the page's panel holds the samples from before it opened (the bridge's backfill from
// lugred's ring), then the live ones, each seq once and none missing; a session ticked later
// starts with its trace too. What a panel holds is read from window.lugrePage.seqs(id).
import assert from "node:assert/strict";
import { launchChromium, openPage } from "./browser.mjs";
import { lugre, startBridge, startLugred, stop } from "./lib.mjs";

const range = (a, b) => Array.from({ length: b - a }, (_, i) => a + i); // [a, b)

function create(rpc, label) {
  return Number(lugre(rpc, "create", "--stream", "--ring", "10000", "--dt", "0.001", "--label",
    label).trim());
}

const d = await startLugred();
const id = create(d.rpc, "page-backfill");
lugre(d.rpc, "step", String(id), "--count", "400"); // before the bridge runs
const bridge = await startBridge(d.rpc);
let browser;
try {
  lugre(d.rpc, "step", String(id), "--count", "200"); // the bridge runs, no page is open
  browser = await launchChromium();
  const { page, errors } = await openPage(browser, `http://127.0.0.1:${bridge.port}/`);
  const seqs = (k) => page.evaluate((c) => window.lugrePage.seqs(c), k);
  // a deadline, not a speed bound: the page holds seq `s` of session k (or it never will)
  const upTo = (k, s, what) => page.waitForFunction(
    (c, q) => window.lugrePage.seqs(c).at(-1) >= q, { timeout: 60000 }, k, s)
    .catch(async () => assert.fail(`${what}: the page holds ${(await seqs(k)).length} samples`));
  // the first session is ticked at once: its 600 samples, though none came live since
  await upTo(id, 599, "the page opened on a session that had run");
  assert.deepEqual(await seqs(id), range(0, 600), "the trace from before the page opened");
  lugre(d.rpc, "step", String(id), "--count", "300");
  await upTo(id, 899, "live samples after the backfill");
  assert.deepEqual(await seqs(id), range(0, 900), "the backfill, then live: no gap, no double");

  // a second session, ticked once it has run
  const id2 = create(d.rpc, "ticked-later");
  lugre(d.rpc, "step", String(id2), "--count", "250");
  await page.waitForFunction((t) => document.body.innerText.includes(t), { timeout: 60000 },
    `/lugre/session/${id2}`);
  await page.evaluate((t) => [...document.querySelectorAll("#sessions label")]
    .find((l) => l.textContent.includes(t)).querySelector("input").click(), `/lugre/session/${id2}`);
  await upTo(id2, 249, "a session ticked later");
  assert.deepEqual(await seqs(id2), range(0, 250), "the ticked session's trace");
  assert.deepEqual(errors, []);
  console.log(`session ${id}: seqs 0..899 on the page; session ${id2}: 0..249 when ticked`);
} finally {
  if (browser) await browser.close();
  await stop(bridge.child);
  await stop(d.child);
}
