// node validate_glb.mjs FILE.glb -> prints the Khronos glTF-Validator report summary as JSON;
// exits 1 when the report has errors.
import { readFileSync } from 'node:fs';
import validator from 'gltf-validator';

const bytes = new Uint8Array(readFileSync(process.argv[2]));
const report = await validator.validateBytes(bytes, { maxIssues: 0, writeTimestamp: false });
const out = {
  validatorVersion: report.validatorVersion,
  errors: report.issues.numErrors,
  warnings: report.issues.numWarnings,
  infos: report.issues.numInfos,
  hints: report.issues.numHints,
  messages: report.issues.messages.slice(0, 20).map((m) => `${m.severity} ${m.code} ${m.pointer ?? ''}: ${m.message}`),
  info: report.info,
};
console.log(JSON.stringify(out));
process.exit(out.errors ? 1 : 0);
