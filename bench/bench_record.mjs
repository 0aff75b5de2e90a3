// bench_record.mjs: a recording of 100,000 samples from a session's ring: `lugre trace ID --out
// FILE.mcap` against `lugre trace ID --out FILE.csv` (the baseline, same run, same ReadTrace
// path): file sizes, write times (the command's wall time, best of three), and the MCAP file
// read back with Foxglove's @mcap/core: every message present and equal to the CSV row.
//
//   node bench/bench_record.mjs [--samples 100000] [--build build/default]
import { execFileSync } from "node:child_process";
import { mkdtempSync, readFileSync, statSync } from "node:fs";
import { tmpdir } from "node:os";
import { dirname, join, resolve } from "node:path";
import { fileURLToPath } from "node:url";

const here = dirname(fileURLToPath(import.meta.url));
const arg = (name, def) => {
  const i = process.argv.indexOf(name);
  return i > 0 ? process.argv[i + 1] : def;
};
const N = Number(arg("--samples", "100000"));
const build = resolve(arg("--build", join(here, "..", "build", "default")));
process.env.LUGRED ||= join(build, "bin", "lugred");
process.env.LUGRE ||= join(build, "bin", "lugre");
const { FIELDS, lugre, sampleType, startLugred, stop } = await import("../tests/viewers/lib.mjs");
const { McapStreamReader } = await import("../tests/viewers/node_modules/@mcap/core/dist/esm/index.js");

const dir = mkdtempSync(join(tmpdir(), "lugre-bench-record-"));
function timed(args) {
  let best = Infinity;
  for (let i = 0; i < 3; i++) {
    const t = process.hrtime.bigint();
    execFileSync(process.env.LUGRE, args);
    best = Math.min(best, Number(process.hrtime.bigint() - t) / 1e6);
  }
  return best;
}

const d = await startLugred();
try {
  const id = lugre(d.rpc, "create", "--dt", "0.001", "--ring", String(N)).trim();
  for (let done = 0; done < N; done += 5000) // short Steps: lugred bounds one by --max-step-ms
    lugre(d.rpc, "step", id, "--count", String(Math.min(5000, N - done)));
  const mcap = join(dir, "r.mcap"), csv = join(dir, "r.csv");
  const base = ["--server", d.rpc, "trace", id, "--out"];
  const csvMs = timed([...base, csv]);
  const mcapMs = timed([...base, mcap]);
  const csvBytes = statSync(csv).size, mcapBytes = statSync(mcap).size;

  const t = process.hrtime.bigint();
  const r = new McapStreamReader({ validateCrcs: true });
  r.append(readFileSync(mcap));
  let type = null, n = 0, bad = 0, footer = false;
  const rows = readFileSync(csv, "utf8").trim().split("\n");
  const head = rows.shift().split(",");
  for (let rec; (rec = r.nextRecord()); ) {
    if (rec.type === "Schema") type = sampleType(rec.data, rec.name);
    else if (rec.type === "Footer") footer = true;
    else if (rec.type === "Message") {
      const s = type.decode(rec.data);
      const row = rows[n++].split(",").map(Number);
      for (const [c, f] of FIELDS) if (!Object.is(row[head.indexOf(c)], s[f] ?? 0)) bad++;
    }
  }
  const readMs = Number(process.hrtime.bigint() - t) / 1e6;
  console.log(`samples=${N}  csv_bytes=${csvBytes}  mcap_bytes=${mcapBytes}  ` +
    `size_ratio_mcap_over_csv=${(mcapBytes / csvBytes).toFixed(3)}  bytes_per_sample_csv=${(csvBytes / N).toFixed(1)}  ` +
    `bytes_per_sample_mcap=${(mcapBytes / N).toFixed(1)}`);
  console.log(`write_ms_csv=${csvMs.toFixed(1)}  write_ms_mcap=${mcapMs.toFixed(1)}  ` +
    `time_ratio_mcap_over_csv=${(mcapMs / csvMs).toFixed(3)}  (lugre trace --out, best of 3, ReadTrace included)`);
  console.log(`read_back: @mcap/core messages=${n} of ${rows.length} csv rows, mismatches=${bad}, ` +
    `footer=${footer}, complete=${r.done() && footer && n === N && rows.length === N && bad === 0}, ` +
    `read+decode+compare_ms=${readMs.toFixed(1)}`);
} finally {
  await stop(d.child);
}
