// A character's own animation and the breathing, played together in three.js (the studio's and
// the demo page's engine), on the glTF output of `pneuma-bake bake --gltf`:
//   separate mode (FILE_separate.glb): every animation but `breathing` gets one AnimationAction
//     and `breathing` another, on one AnimationMixer;
//   merge mode (FILE_merge.glb): one action per animation, no `breathing` animation.
// Over 4 s of updates the skeleton must move (a bone's rotation or position changes) and the
// morph target weights must change, at the same time; and in separate mode the bones must follow
// the walk exactly as without the breathing action (the two touch different properties).
// usage (from scripts/check-gltf-animation.sh): node gltf_animation_check.mjs FILE_separate.glb|FILE_merge.glb...
import * as THREE from 'three';
import {GLTFLoader} from 'three/examples/jsm/loaders/GLTFLoader.js';
import {readFileSync} from 'fs';

async function load(path) {
  const buf = readFileSync(path);
  const ab = buf.buffer.slice(buf.byteOffset, buf.byteOffset + buf.byteLength);
  // Textures are not needed here and cannot be decoded in node (no Image): a blank one each.
  const loader = new GLTFLoader().register(() => ({name: 'blank_textures', loadTexture: () => Promise.resolve(new THREE.Texture())}));
  return new Promise((ok, bad) => loader.parse(ab, '', ok, bad));
}

// Plays `clips` on a fresh copy of the file's scene; returns per step the bones' transforms and
// the morph weights.
function play(gltf, clips, steps, dt) {
  const mixer = new THREE.AnimationMixer(gltf.scene);
  for (const c of clips) mixer.clipAction(c).play();
  let mesh = null;
  const bones = [];
  gltf.scene.traverse(o => {
    if (o.morphTargetInfluences && !mesh) mesh = o;
    if (o.isBone) bones.push(o);
  });
  const frames = [];
  for (let i = 0; i < steps; ++i) {
    mixer.update(dt);
    frames.push({
      bones: bones.flatMap(b => [...b.quaternion.toArray(), ...b.position.toArray()]),
      weights: mesh ? [...mesh.morphTargetInfluences] : [],
    });
  }
  mixer.stopAllAction();
  mixer.setTime(0);
  return {frames, bones: bones.length, targets: mesh ? mesh.morphTargetInfluences.length : 0};
}

function spread(frames, key) {
  let worst = 0;
  for (const f of frames)
    for (let k = 0; k < f[key].length; ++k) worst = Math.max(worst, Math.abs(f[key][k] - frames[0][key][k]));
  return worst;
}

let failed = false;
for (const path of process.argv.slice(2)) {
  const gltf = await load(path);
  const merged = path.endsWith('_merge.glb');
  const own = gltf.animations.filter(c => c.name !== 'breathing');
  const breathing = gltf.animations.filter(c => c.name === 'breathing');
  const problems = [];
  if (own.length === 0) problems.push('no animation of the character');
  if (merged && breathing.length !== 0) problems.push('merge mode has a separate breathing animation');
  if (!merged && breathing.length !== 1) problems.push('separate mode has no breathing animation');
  const both = play(gltf, [...own, ...breathing], 40, 0.1);
  const boneMotion = spread(both.frames, 'bones'), weightMotion = spread(both.frames, 'weights');
  if (!(boneMotion > 1e-3)) problems.push(`the skeleton does not move (${boneMotion})`);
  if (!(weightMotion > 0.01)) problems.push(`the morph weights do not change (${weightMotion})`);
  let same = 0;
  if (!merged) {
    const walkOnly = play(gltf, own, 40, 0.1);
    for (let i = 0; i < both.frames.length; ++i)
      for (let k = 0; k < both.frames[i].bones.length; ++k)
        same = Math.max(same, Math.abs(both.frames[i].bones[k] - walkOnly.frames[i].bones[k]));
    if (same > 1e-6) problems.push(`the breathing action changes the bones by ${same}`);
  }
  console.log(`${path}: ${own.length} own + ${breathing.length} breathing animation(s), ${both.bones} bones, ` +
              `${both.targets} morph targets; over 4 s bones move ${boneMotion.toFixed(3)}, weights ${weightMotion.toFixed(3)}` +
              (merged ? '' : `, bones vs walk alone ${same}`) + `: ${problems.length ? 'FAILED: ' + problems.join('; ') : 'ok'}`);
  failed ||= problems.length > 0;
}
process.exit(failed ? 1 : 0);
