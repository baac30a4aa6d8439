// Validate one glTF file with the Khronos glTF validator; print its report as JSON.
// Usage: node gltf_validate.js VALIDATOR_MODULE_DIR FILE
const path = require("path");
const fs = require("fs");
const validator = require(path.join(process.argv[2], "node_modules", "gltf-validator"));
const file = path.resolve(process.argv[3]);
validator.validateBytes(new Uint8Array(fs.readFileSync(file)), {
    uri: path.basename(file),
    maxIssues: 0,
    externalResourceFunction: (uri) => new Promise((resolve, reject) => {
        fs.readFile(path.resolve(path.dirname(file), decodeURIComponent(uri)), (err, data) => {
            if (err) { reject(err.toString()); return; }
            resolve(new Uint8Array(data));
        });
    }),
}).then((report) => {
    console.log(JSON.stringify(report));
}, (error) => {
    console.error(String(error));
    process.exit(2);
});
