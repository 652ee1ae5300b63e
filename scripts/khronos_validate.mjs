// The Khronos glTF-Validator (npm `gltf-validator`, installed from scripts/package.json) as an oracle
// for tests/test_khronos_oracle.py: one JSON line per file with its numbers of errors and warnings and
// every message (code, severity 0 error .. 3 hint, JSON pointer).
//
//   node scripts/khronos_validate.mjs FILE...     (exit 0 when every file was validated)
//   node scripts/khronos_validate.mjs --probe     (exit 0 when the validator can be imported)
//
// External buffers and images are read from the asset's own folder only (percent-decoded URIs).
import { readFileSync } from "node:fs";
import path from "node:path";

const validator = (await import("gltf-validator")).default;
const files = process.argv.slice(2);
if (files[0] === "--probe") process.exit(0);
for (const file of files) {
  const full = path.resolve(file);
  const folder = path.dirname(full);
  const report = await validator.validateBytes(new Uint8Array(readFileSync(full)), {
    uri: path.basename(full),
    maxIssues: 0,
    externalResourceFunction: (uri) =>
      new Promise((resolve, reject) => {
        const target = path.resolve(folder, decodeURIComponent(uri));
        if (!target.startsWith(folder + path.sep)) return reject("outside the asset's folder");
        try {
          resolve(new Uint8Array(readFileSync(target)));
        } catch (e) {
          reject(e.message);
        }
      }),
  });
  const issues = report.issues;
  const messages = issues.messages.map((m) => ({ code: m.code, severity: m.severity, pointer: m.pointer ?? "" }));
  console.log(JSON.stringify({ file, errors: issues.numErrors, warnings: issues.numWarnings, messages }));
}
