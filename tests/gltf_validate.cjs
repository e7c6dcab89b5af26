// Runs the Khronos glTF Validator (npm gltf-validator) on each file given; prints a summary per
// file and exits 1 when any file has an error. Used by scripts/validate-gltf.sh.
const fs = require('fs');
const path = require('path');
const validator = require('gltf-validator');

async function main() {
  let failed = 0;
  for (const file of process.argv.slice(2)) {
    const bytes = new Uint8Array(fs.readFileSync(file));
    const report = await validator.validateBytes(bytes, {
      uri: path.basename(file),
      externalResourceFunction: (uri) => Promise.reject(new Error('external resource ' + uri)),
    });
    const i = report.issues;
    console.log(`${file}: ${i.numErrors} errors, ${i.numWarnings} warnings, ${i.numInfos} infos`);
    for (const m of i.messages) {
      if (m.severity <= 1) console.log(`  ${m.severity === 0 ? 'error' : 'warning'} ${m.code} ${m.pointer || ''}: ${m.message}`);
    }
    if (i.numErrors > 0) failed = 1;
  }
  process.exit(failed);
}
main().catch((e) => { console.error(e); process.exit(1); });
