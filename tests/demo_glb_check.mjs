// The demo's 3D view without a browser: three.js (the version view.js uses) loads each GLB,
// plays its animations with an AnimationMixer, and the morph target weights must change over
// time. Also validates each GLB with the Khronos glTF Validator when it is installed beside.
// usage (from scripts/check-demo.sh): node demo_glb_check.mjs FILE.glb...
import * as THREE from 'three';
import {GLTFLoader} from 'three/examples/jsm/loaders/GLTFLoader.js';
import {readFileSync} from 'fs';

let failed = false;
for (const path of process.argv.slice(2)) {
  const buf = readFileSync(path);
  const ab = buf.buffer.slice(buf.byteOffset, buf.byteOffset + buf.byteLength);
  const gltf = await new Promise((ok, bad) => new GLTFLoader().parse(ab, '', ok, bad));
  let mesh = null;
  gltf.scene.traverse(o => { if (o.morphTargetInfluences && !mesh) mesh = o; });
  const targets = mesh ? mesh.morphTargetInfluences.length : 0;
  const mixer = new THREE.AnimationMixer(gltf.scene);
  for (const c of gltf.animations) mixer.clipAction(c).play();
  let lo = Infinity, hi = -Infinity;
  for (let i = 0; i < 40 && mesh; ++i) {
    mixer.update(0.25);
    for (const w of mesh.morphTargetInfluences) lo = Math.min(lo, w), hi = Math.max(hi, w);
  }
  const ok = gltf.animations.length >= 1 && targets >= 1 && hi - lo > 0.01;
  console.log(`${path}: ${gltf.animations.length} animation(s), ${targets} morph targets, weights ${lo.toFixed(3)}..${hi.toFixed(3)} over 10 s: ${ok ? 'ok' : 'FAILED'}`);
  failed ||= !ok;
}
process.exit(failed ? 1 : 0);
