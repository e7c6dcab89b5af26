// The WebAssembly runtime's per-frame cost under node: pn_weights + pn_evaluate_sparse, and the
// dense evaluation onto rest positions, on each kernel set of the build (scalar, SIMD128), for one
// asset. Reports the median of 15 runs of 200 calls (wall time, one thread).
//   node bench/wasm_bench.mjs WEB_DIR ASSET.pnb
// (tests' pneuma_wasm_fixtures writes bench_10k.pnb: 10,000 vertices, 20 bases, 35% moving.)
import {readFileSync} from 'fs';
import {join} from 'path';
import {pathToFileURL} from 'url';

const [webDir, assetPath] = process.argv.slice(2);
if (!webDir || !assetPath) { console.error('usage: node bench/wasm_bench.mjs WEB_DIR ASSET.pnb'); process.exit(2); }
const {loadRuntime} = await import(pathToFileURL(join(webDir, 'pneuma.mjs')));
const rt = await loadRuntime({wasmBinary: readFileSync(join(webDir, 'pneuma_runtime.wasm'))});
const a = rt.loadBaked(readFileSync(assetPath), assetPath);
a.setRest(new Float32Array(3 * a.vertexCount).fill(0.5));
const median = f => {
  const runs = [];
  for (let r = 0; r < 15; ++r) {
    const t0 = process.hrtime.bigint();
    for (let i = 0; i < 200; ++i) f(i);
    runs.push(Number(process.hrtime.bigint() - t0) / 200 / 1000);
  }
  return runs.sort((x, y) => x - y)[7];
};
console.log(`${assetPath}: ${a.vertexCount} vertices, ${a.affectedCount} moving, ${a.basisCount} bases, storage ${a.info.storage ? 'int16' : 'float32'}`);
const results = {};
for (const isa of ['scalar', 'wasm_simd128']) {
  if (!rt.isaSupported(isa)) continue;
  rt.setIsa(isa);
  const sparse = median(i => a.evaluateSparse(0.3 + 0.001 * (i % 7), 1.2));
  const dense = median(i => a.evaluate(0.3 + 0.001 * (i % 7), 1.2));
  results[isa] = sparse;
  console.log(`${isa.padEnd(13)} sparse ${sparse.toFixed(1)} µs per call, dense onto rest ${dense.toFixed(1)} µs`);
}
if (results.scalar && results.wasm_simd128) console.log(`SIMD128 / scalar (sparse): ${(results.scalar / results.wasm_simd128).toFixed(2)}x faster`);
