// node run.mjs TEST.mjs: runs one viewer test, or exits 77 (CTest's SKIP_RETURN_CODE) when
// the viewers' packages are not installed (tests/viewers/setup.sh does `npm ci`).
import { existsSync } from "node:fs";
import { dirname, join } from "node:path";
import { fileURLToPath, pathToFileURL } from "node:url";

const here = dirname(fileURLToPath(import.meta.url));
if (!existsSync(join(here, "node_modules", "@foxglove", "ws-protocol"))) {
  console.log("skipped: tests/viewers/node_modules is missing (run tests/viewers/setup.sh)");
  process.exit(77);
}
const test = process.argv[2];
const timer = setTimeout(() => {
  console.error(`${test}: still running after 240 s`);
  process.exit(1);
}, 240000);
timer.unref();
try {
  await import(pathToFileURL(join(here, test)).href);
} catch (e) {
  console.error(e);
  process.exit(e && e.skip ? 77 : 1);
}
