// Runs Khronos' reference glTF validator (npm gltf-validator) on GLB files and prints one JSON
// line per file: {"file", "errors", "warnings", "infos", "hints", "messages": [...]}.
// Usage: node validate.mjs FILE.glb...   Exit 0 when every file was read (whatever it holds),
// 1 when a file could not be read or the validator threw.
import { createRequire } from 'node:module';
import { readFileSync } from 'node:fs';

// The packages live in viewer/node_modules (viewer/package.json is the project's only npm root).
const require = createRequire(new URL('../../viewer/package.json', import.meta.url));
const validator = require('gltf-validator');

let failed = false;
for (const file of process.argv.slice(2)) {
  try {
    const bytes = new Uint8Array(readFileSync(file));
    const report = await validator.validateBytes(bytes, {
      uri: file,
      maxIssues: 1000,
      // Everything the file references is inside it; an external fetch is itself a failure.
      externalResourceFunction: (uri) => Promise.reject(new Error(`external resource ${uri}`)),
    });
    const issues = report.issues;
    console.log(JSON.stringify({
      file,
      validator: report.validatorVersion,
      errors: issues.numErrors,
      warnings: issues.numWarnings,
      infos: issues.numInfos,
      hints: issues.numHints,
      messages: issues.messages.map((m) => `${m.severity} ${m.code} ${m.pointer ?? ''} ${m.message}`),
    }));
  } catch (error) {
    console.error(`${file}: ${error.message ?? error}`);
    failed = true;
  }
}
process.exit(failed ? 1 : 0);
