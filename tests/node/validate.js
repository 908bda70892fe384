// Validates glTF/GLB files with the Khronos glTF validator and prints one JSON line per file:
// {"file", "errors", "warnings", "infos", "messages": [first few issues]}. Exit code 0 when it ran.
const fs = require('fs');
const path = require('path');
const validator = require('gltf-validator');

async function main() {
  for (const file of process.argv.slice(2)) {
    const data = new Uint8Array(fs.readFileSync(file));
    const report = await validator.validateBytes(data, {
      uri: path.basename(file),
      maxIssues: 50,
      // external buffers resolve beside the file, and nowhere else
      externalResourceFunction: (uri) => {
        const target = path.resolve(path.dirname(file), decodeURIComponent(uri));
        if (path.dirname(target) !== path.resolve(path.dirname(file))) {
          return Promise.reject(new Error(`refusing to read ${uri} outside the file's folder`));
        }
        return Promise.resolve(new Uint8Array(fs.readFileSync(target)));
      },
    });
    const issues = report.issues;
    console.log(JSON.stringify({
      file,
      errors: issues.numErrors,
      warnings: issues.numWarnings,
      infos: issues.numInfos,
      messages: issues.messages.filter((m) => m.severity <= 1).slice(0, 10),
    }));
  }
}

main().catch((e) => {
  console.error(e);
  process.exit(1);
});
