// The bridge's page in a real browser: Debian's Chromium, headless, driven by puppeteer-core
// (browser.mjs). A real-time session streams; the page must list it, plot it and show a growing
// count in #samples, with no page errors. The screenshot is kept in the build tree
// (viewers/bridge-page.png).
import assert from "node:assert/strict";
import { mkdirSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { launchChromium, openPage } from "./browser.mjs";
import { lugre, startBridge, startLugred, stop } from "./lib.mjs";

const outDir = join(process.env.LUGRE_BUILD_DIR || tmpdir(), "viewers");
mkdirSync(outDir, { recursive: true });

const d = await startLugred();
const bridge = await startBridge(d.rpc);
let browser;
try {
  const id = lugre(d.rpc, "create", "--stream", "--realtime", "1", "--dt", "0.001", "--label",
    "page").trim();
  browser = await launchChromium();
  const { page, errors } = await openPage(browser, `http://127.0.0.1:${bridge.port}/`);
  await page.waitForFunction((t) => document.body.innerText.includes(t), { timeout: 120000 },
    `/lugre/session/${id}`);
  const count = async () => Number(await page.$eval("#samples", (e) => e.textContent));
  // waits on the page's count, not on fixed sleeps: a loaded machine may take a while to
  // subscribe and draw (a deadline, not a speed bound)
  const above = (n) => page.waitForFunction(
    (k) => Number(document.querySelector("#samples").textContent) > k, { timeout: 120000 }, n);
  // enough of the trace to be worth a screenshot
  await above(200).catch(() => assert.fail("samples arrived: #samples stayed at or below 200"));
  const first = await count();
  await above(first).catch(() => assert.fail(`the count grows: #samples stayed at ${first}`));
  const second = await count();
  const shot = join(outDir, "bridge-page.png");
  await page.screenshot({ path: shot });
  console.log(`#samples ${first} then ${second}; screenshot ${shot}`);
  assert.deepEqual(errors, []);
  assert.equal(await page.$$eval("canvas", (c) => c.length) >= 4, true, "four plots");
} finally {
  if (browser) await browser.close();
  await stop(bridge.child);
  await stop(d.child);
}
