// The Khronos glTF validator on one file (its issues as JSON on stdout); tests/io/test_gltf.py runs it
// where node and the gltf-validator package are installed (.ci/run installs it into .ci/node).
const fs = require('fs'); const path = require('path');
const validator = require('gltf-validator');
const file = process.argv[2];
validator.validateBytes(new Uint8Array(fs.readFileSync(file)), {
  uri: path.basename(file),
  externalResourceFunction: (uri) => new Promise((resolve, reject) => {
    fs.readFile(path.resolve(path.dirname(file), decodeURIComponent(uri)), (err, data) => err ? reject(err.toString()) : resolve(new Uint8Array(data)));
  }),
}).then((r) => { console.log(JSON.stringify(r.issues)); }).catch((e) => { console.error(String(e)); process.exit(2); });
