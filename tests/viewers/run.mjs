// node run.mjs TEST.mjs: runs one viewer test, or exits 77 (CTest's SKIP_RETURN_CODE) when
// the viewers' packages are not installed (tests/viewers/setup.sh does `npm ci`).
import { existsSync } from "node:fs";
import { dirname, join } from "node:path";
import { fileURLToPath, pathToFileURL } from "node:url";

// lib.mjs's skip(), which this cannot import: lib.mjs needs the packages it checks for
function skip(why) {
  const no = process.env.LUGRE_TESTS_NO_SKIP;
  if (no && no !== "0") {
    console.error(`FAILED (LUGRE_TESTS_NO_SKIP is set, so no skip): ${why}`);
    process.exit(1);
  }
  console.log(`skipped: ${why}`);
  process.exit(77);
}

const here = dirname(fileURLToPath(import.meta.url));
if (!existsSync(join(here, "node_modules", "@foxglove", "ws-protocol"))) {
  skip("tests/viewers/node_modules is missing (run tests/viewers/setup.sh)");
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
  if (e && e.skip)
    skip(e.message);
  process.exit(1);
}
