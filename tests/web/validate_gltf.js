// Validates a glTF/GLB file with the Khronos glTF validator (npm "gltf-validator").
//   NODE_PATH=<build>/npm/node_modules node validate_gltf.js FILE
// Prints one JSON line {numErrors, numWarnings, numInfos, messages}; exit 0 when the
// file has no errors, 1 when it has, 2 when the validator could not run.
"use strict";
const fs = require("fs");
const path = require("path");
let validator;
try {
  validator = require("gltf-validator");
} catch (e) {
  console.error("gltf-validator not found: " + e.message);
  process.exit(2);
}
const file = process.argv[2];
const data = new Uint8Array(fs.readFileSync(file));
validator
  .validateBytes(data, {
    uri: path.basename(file),
    maxIssues: 200,
    externalResourceFunction: (uri) =>
      new Promise((resolve, reject) => {
        try {
          resolve(new Uint8Array(fs.readFileSync(path.resolve(path.dirname(file), decodeURIComponent(uri)))));
        } catch (e) {
          reject(e.toString());
        }
      }),
  })
  .then((report) => {
    const i = report.issues;
    console.log(JSON.stringify({ numErrors: i.numErrors, numWarnings: i.numWarnings, numInfos: i.numInfos,
                                 messages: i.messages.slice(0, 30) }));
    process.exit(i.numErrors > 0 ? 1 : 0);
  })
  .catch((e) => {
    console.error("validator failed: " + e);
    process.exit(2);
  });
