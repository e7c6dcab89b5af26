// The studio's 3D view (three.js): the character as its glTF gives it (materials, skin, its own
// animation), lit, framed whole, with orbit controls; each frame the runtime's deltas are written
// into the position (and normal) attributes that skinning reads, i.e. onto the bind pose, before
// skinning (docs/integration.md), through studio.json's map from the asset's flattened vertex
// order onto three.js's meshes (docs/characters.md, "Vertex order"). Also the |delta| heat map
// and the breathing pose on the joints (local = animated * delta).
import * as THREE from 'three';
import {GLTFLoader} from 'three/addons/loaders/GLTFLoader.js';
import {OrbitControls} from 'three/addons/controls/OrbitControls.js';

// Heat map colours, 0 (dark blue) to the scale's maximum (red), as the bake report's heat maps.
const RAMP = [[0.05, 0.1, 0.45], [0.1, 0.45, 0.9], [0.15, 0.8, 0.75], [0.55, 0.9, 0.25], [0.98, 0.8, 0.15], [0.9, 0.15, 0.1]];
export function heatColor(x, out, o) {
  const f = Math.min(1, Math.max(0, x)) * (RAMP.length - 1), i = Math.min(RAMP.length - 2, Math.floor(f)), u = f - i;
  for (let c = 0; c < 3; ++c) out[o + c] = RAMP[i][c] + (RAMP[i + 1][c] - RAMP[i][c]) * u;
}

export class CharacterView {
  constructor(container) {
    this.container = container;
    this.renderer = new THREE.WebGLRenderer({antialias: true, preserveDrawingBuffer: true});
    this.renderer.setPixelRatio(Math.min(2, window.devicePixelRatio || 1));
    this.renderer.toneMapping = THREE.ACESFilmicToneMapping;
    container.appendChild(this.renderer.domElement);
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(0xdfe3ea);
    // Lights only, no environment map: a prefiltered environment (PMREM) takes seconds to render
    // on a software GL (headless CI), and the hemisphere light already fills the shadows.
    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x6a5a4a, 1.1));
    this.key = new THREE.DirectionalLight(0xfff4e8, 2.8);
    this.fill = new THREE.DirectionalLight(0xd8e4ff, 0.7);
    this.scene.add(this.key, this.fill);
    this.camera = new THREE.PerspectiveCamera(32, 1, 0.01, 100);
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.enableDamping = true;
    this.mixer = null;
    this.walking = true;
    this.heat = false;
    new ResizeObserver(() => this.resize()).observe(container);
  }
  resize() {
    const w = this.container.clientWidth, h = this.container.clientHeight;
    if (!w || !h) return;
    this.renderer.setSize(w, h, false);
    this.renderer.domElement.style.width = '100%';
    this.renderer.domElement.style.height = '100%';
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
  }

  // Loads the glTF and builds the map from affected slots onto its meshes. manifest: studio.json;
  // maps: Float32Array, 18 floats per affected slot; affected: the asset's affected vertex indices.
  async load(url, manifest, maps, affected, withNormals) {
    const gltf = await new GLTFLoader().loadAsync(url);
    this.gltf = gltf;
    this.scene.add(gltf.scene);
    const assoc = gltf.parser.associations;
    const byKey = new Map(), nodes = new Map();
    gltf.scene.traverse(o => {
      const a = assoc.get(o);
      if (!a) return;
      if (a.nodes !== undefined) nodes.set(a.nodes, o);
      if (a.primitives === undefined || !o.isMesh) return;
      const node = a.nodes !== undefined ? a.nodes : (assoc.get(o.parent) || {}).nodes;
      byKey.set(`${node}/${a.meshes}/${a.primitives}`, o);
    });
    // One entry per manifest primitive (flattened order), with its own position array.
    const seen = new Set();
    this.prims = manifest.primitives.map(p => {
      const mesh = byKey.get(`${p.node}/${p.mesh}/${p.primitive}`);
      if (!mesh) throw new Error(`studio: primitive ${p.name} (node ${p.node}) is not in the three.js scene`);
      if (seen.has(mesh.geometry)) mesh.geometry = mesh.geometry.clone();  // a mesh instanced twice moves per instance
      seen.add(mesh.geometry);
      const g = mesh.geometry, src = g.attributes.position;
      if (src.count !== p.vertex_count)
        throw new Error(`studio: ${p.name}: three.js has ${src.count} vertices, the asset's character ${p.vertex_count}`);
      // Plain float copies (the file's may be interleaved or quantized): bind pose, and the
      // attribute written each frame.
      const prim = {mesh, first: p.first_vertex, count: p.vertex_count, bind: new Float32Array(3 * src.count),
                    bindNormal: null, position: null, normal: null, color: null, dirty: false, original: mesh.material};
      for (let i = 0; i < src.count; ++i) { prim.bind[3 * i] = src.getX(i); prim.bind[3 * i + 1] = src.getY(i); prim.bind[3 * i + 2] = src.getZ(i); }
      prim.position = new THREE.BufferAttribute(prim.bind.slice(), 3).setUsage(THREE.DynamicDrawUsage);
      g.setAttribute('position', prim.position);
      const n = g.attributes.normal;
      if (withNormals && n) {
        prim.bindNormal = new Float32Array(3 * n.count);
        for (let i = 0; i < n.count; ++i) { prim.bindNormal[3 * i] = n.getX(i); prim.bindNormal[3 * i + 1] = n.getY(i); prim.bindNormal[3 * i + 2] = n.getZ(i); }
        prim.normal = new THREE.BufferAttribute(prim.bindNormal.slice(), 3).setUsage(THREE.DynamicDrawUsage);
        g.setAttribute('normal', prim.normal);
      }
      prim.color = new THREE.BufferAttribute(new Float32Array(3 * src.count), 3).setUsage(THREE.DynamicDrawUsage);
      for (let i = 0; i < src.count; ++i) heatColor(0, prim.color.array, 3 * i);
      g.setAttribute('color', prim.color);
      prim.heatMaterial = new THREE.MeshStandardMaterial({vertexColors: true, roughness: 0.75, metalness: 0});
      mesh.frustumCulled = false;  // the walk moves the skinned vertices away from the bind pose's bounds
      return prim;
    });
    // Affected slot -> (primitive, vertex inside it).
    this.maps = maps;
    this.slotPrim = new Uint16Array(affected.length);
    this.slotIndex = new Uint32Array(affected.length);
    affected.forEach((v, j) => {
      const p = this.prims.findIndex(q => v >= q.first && v < q.first + q.count);
      if (p < 0) throw new Error(`studio: affected vertex ${v} is in no primitive`);
      this.slotPrim[j] = p;
      this.slotIndex[j] = v - this.prims[p].first;
    });
    // The file's rest pose (every node's TRS as loaded), which the bake measured the deltas on.
    this.rest = [];
    gltf.scene.traverse(o => this.rest.push({o, p: o.position.clone(), q: o.quaternion.clone(), s: o.scale.clone()}));
    this.frameInfo = manifest.frame;
    // The character's own animation, without morph-weight tracks (breathing comes from the runtime).
    this.mixer = new THREE.AnimationMixer(gltf.scene);
    this.animations = [];
    for (const clip of gltf.animations) {
      const tracks = clip.tracks.filter(t => !t.name.endsWith('.morphTargetInfluences'));
      if (!tracks.length) continue;
      this.animations.push(clip.name || 'animation');
      this.mixer.clipAction(new THREE.AnimationClip(clip.name, clip.duration, tracks)).play();
    }
    gltf.scene.traverse(o => { if (o.morphTargetInfluences) o.morphTargetInfluences.fill(0); });
    // Breathing-pose joints (asset joint order) -> three.js objects, with their rest rotation.
    this.joints = manifest.joints.map(j => {
      const o = nodes.get(j.node);
      return o ? {object: o, rest: o.quaternion.clone()} : null;
    });
    this.bones = [];
    gltf.scene.traverse(o => { if (o.isBone) this.bones.push(o); });
    this.mixer.update(0);
    this.frame(manifest.frame);
  }

  // Runs fn with every node in the file's rest pose, then puts the current pose back.
  withRestPose(fn) {
    const now = this.rest.map(r => ({p: r.o.position.clone(), q: r.o.quaternion.clone(), s: r.o.scale.clone()}));
    for (const r of this.rest) { r.o.position.copy(r.p); r.o.quaternion.copy(r.q); r.o.scale.copy(r.s); }
    this.gltf.scene.updateMatrixWorld(true);
    try { return fn(); } finally {
      this.rest.forEach((r, k) => { r.o.position.copy(now[k].p); r.o.quaternion.copy(now[k].q); r.o.scale.copy(now[k].s); });
      this.gltf.scene.updateMatrixWorld(true);
    }
  }
  // World positions (skinned) of every vertex of every primitive, in the current pose.
  worldPositions() {
    const out = [], v = new THREE.Vector3();
    for (const p of this.prims)
      for (let i = 0; i < p.count; ++i) out.push(p.mesh.getVertexPosition(i, v).applyMatrix4(p.mesh.matrixWorld).clone());
    return out;
  }
  // The character's front, seen from its rest pose: studio.json's forward (the import's, from the
  // skeleton or the format's convention), unless the shape says otherwise: a standing body is
  // wider from left to right than from front to back, and its toes point forward of its shins.
  facing(points, up, forward) {
    const right = new THREE.Vector3().crossVectors(up, forward).normalize();
    const ext = dir => { let lo = Infinity, hi = -Infinity; for (const p of points) { const x = p.dot(dir); lo = Math.min(lo, x); hi = Math.max(hi, x); } return hi - lo; };
    const along = ext(forward) > 1.15 * ext(right) ? right : forward;  // the depth axis
    let lo = Infinity, hi = -Infinity;
    for (const p of points) { lo = Math.min(lo, p.dot(up)); hi = Math.max(hi, p.dot(up)); }
    const h = hi - lo;
    let feet = 0, nf = 0, shins = 0, ns = 0;
    for (const p of points) {
      const y = p.dot(up) - lo;
      if (y < 0.03 * h) feet += p.dot(along), ++nf;
      else if (y > 0.1 * h && y < 0.2 * h) shins += p.dot(along), ++ns;
    }
    const toes = nf && ns ? feet / nf - shins / ns : 0;
    return along.clone().multiplyScalar(toes < -0.005 * h ? -1 : 1);
  }

  // The whole body in view, from the front and a little to the side, feet on a floor.
  frame(f) {
    const up = new THREE.Vector3(...(f.up_world || [0, 1, 0])).normalize();
    const points = this.withRestPose(() => this.worldPositions());
    const forward = this.facing(points, up, new THREE.Vector3(...(f.forward_world || [0, 0, 1])).normalize());
    this.gltf.scene.updateMatrixWorld(true);
    const box = new THREE.Box3().setFromObject(this.gltf.scene, true);
    const size = box.getSize(new THREE.Vector3()), center = box.getCenter(new THREE.Vector3());
    const side = new THREE.Vector3().crossVectors(up, forward).normalize();
    let feet = Infinity, top = -Infinity;
    for (const p of points) { feet = Math.min(feet, p.dot(up)); top = Math.max(top, p.dot(up)); }
    const height = top - feet || size.length();
    this.up = up;
    this.feet = feet;
    this.height = height;
    // Distance for the height (plus margins) in the vertical field of view, or the width in the horizontal one.
    const vfov = THREE.MathUtils.degToRad(this.camera.fov), aspect = Math.max(0.5, this.camera.aspect);
    const width = Math.max(Math.abs(size.dot(side)), 0.5 * height);
    const dist = Math.max(0.6 * height / Math.tan(vfov / 2), 0.6 * width / (Math.tan(vfov / 2) * aspect)) + 0.5 * Math.abs(size.dot(forward));
    this.camera.up.copy(up);
    const eye = forward.clone().multiplyScalar(Math.cos(0.5)).addScaledVector(side, Math.sin(0.5)).addScaledVector(up, 0.15).normalize();
    const target = center.clone().addScaledVector(up, feet + 0.5 * height - center.dot(up));
    this.camera.position.copy(target).addScaledVector(eye, dist);
    this.camera.near = dist / 100;
    this.camera.far = dist * 20;
    this.camera.updateProjectionMatrix();
    this.controls.target.copy(target);
    this.controls.update();
    this.key.position.copy(target).addScaledVector(forward, height).addScaledVector(side, height * 0.7).addScaledVector(up, height * 1.2);
    this.fill.position.copy(target).addScaledVector(forward, -height).addScaledVector(side, -height).addScaledVector(up, height * 0.4);
    const floor = new THREE.Mesh(new THREE.CircleGeometry(height * 0.3, 64),
                                 new THREE.MeshStandardMaterial({color: 0xc4c8d0, roughness: 0.95}));
    floor.quaternion.setFromUnitVectors(new THREE.Vector3(0, 0, 1), up);
    floor.position.copy(target).addScaledVector(up, feet - target.dot(up) - height * 0.002);
    this.scene.add(floor);
  }

  // Writes bind + M_j d_j for every affected slot j (deltas: affected x 3, the asset's frame;
  // M_j: the slot's 3x3 map into its mesh space), and the normals likewise. heatScale: metres
  // for the heat map's red end. No allocation.
  apply(deltas, normals, heatScale) {
    const M = this.maps, P = this.prims, n = this.slotPrim.length;
    for (let j = 0; j < n; ++j) {
      const p = P[this.slotPrim[j]], i = 3 * this.slotIndex[j], m = 18 * j, d = 3 * j;
      const x = deltas[d], y = deltas[d + 1], z = deltas[d + 2];
      const pos = p.position.array, b = p.bind;
      pos[i] = b[i] + M[m] * x + M[m + 3] * y + M[m + 6] * z;
      pos[i + 1] = b[i + 1] + M[m + 1] * x + M[m + 4] * y + M[m + 7] * z;
      pos[i + 2] = b[i + 2] + M[m + 2] * x + M[m + 5] * y + M[m + 8] * z;
      if (normals && p.normal) {
        const nx = normals[d], ny = normals[d + 1], nz = normals[d + 2], nn = p.normal.array, bn = p.bindNormal;
        nn[i] = bn[i] + M[m + 9] * nx + M[m + 12] * ny + M[m + 15] * nz;
        nn[i + 1] = bn[i + 1] + M[m + 10] * nx + M[m + 13] * ny + M[m + 16] * nz;
        nn[i + 2] = bn[i + 2] + M[m + 11] * nx + M[m + 14] * ny + M[m + 17] * nz;
      }
      if (this.heat) heatColor(Math.sqrt(x * x + y * y + z * z) / heatScale, p.color.array, i);
    }
    for (const p of P) {
      p.position.needsUpdate = true;
      if (p.normal) p.normal.needsUpdate = true;
      if (this.heat) p.color.needsUpdate = true;
    }
  }
  setHeat(on) {
    this.heat = on;
    for (const p of this.prims) p.mesh.material = on ? p.heatMaterial : p.original;
  }
  // Advances the character's animation by dt (when walking) and applies the breathing pose
  // (quaternions x, y, z, w per asset joint) on top: local = animated * delta.
  animate(dt, pose) {
    for (const j of this.joints) if (j) j.object.quaternion.copy(j.rest);
    if (this.mixer) this.mixer.update(this.walking ? dt : 0);
    if (!pose) return;
    this.joints.forEach((j, k) => {
      if (!j) return;
      this._q = this._q || new THREE.Quaternion();
      j.object.quaternion.multiply(this._q.set(pose[4 * k], pose[4 * k + 1], pose[4 * k + 2], pose[4 * k + 3]));
    });
  }
  render() {
    this.controls.update();
    this.renderer.render(this.scene, this.camera);
  }

  // For tests: per affected slot, the displacement written (mesh-space length) and, in the
  // file's rest pose, the vertex's height above the character's lowest point as a share of its
  // height (0 feet, 1 top of the head).
  probe() {
    const n = this.slotPrim.length, displacement = new Array(n), height = new Array(n);
    const v = new THREE.Vector3();
    this.withRestPose(() => {
      for (let j = 0; j < n; ++j) {
        const p = this.prims[this.slotPrim[j]], i = this.slotIndex[j], a = p.position.array, b = p.bind;
        displacement[j] = Math.hypot(a[3 * i] - b[3 * i], a[3 * i + 1] - b[3 * i + 1], a[3 * i + 2] - b[3 * i + 2]);
        height[j] = (p.mesh.getVertexPosition(i, v).applyMatrix4(p.mesh.matrixWorld).dot(this.up) - this.feet) / this.height;
      }
    });
    return {displacement, height};
  }
  // For tests: with every node in the file's rest pose, three.js's own skinning of the written
  // positions against the bind positions, per affected slot, compared with the runtime's delta
  // (normalised frame) taken into the glTF scene's frame: world = R^T d / scale (studio.json's frame,
  // R^T = [up x forward, up, forward]). Independent of the baker's per-vertex maps.
  frameCheck(deltas) {
    return this.withRestPose(() => {
      const f = this.frameInfo, up = new THREE.Vector3(...f.up_world), fwd = new THREE.Vector3(...f.forward_world);
      const right = new THREE.Vector3().crossVectors(up, fwd);
      const a = new THREE.Vector3(), b = new THREE.Vector3(), want = new THREE.Vector3();
      let maxError = 0, maxDelta = 0;
      for (let j = 0; j < this.slotPrim.length; ++j) {
        const p = this.prims[this.slotPrim[j]], i = this.slotIndex[j], arr = p.position.array;
        p.mesh.getVertexPosition(i, a).applyMatrix4(p.mesh.matrixWorld);
        const keep = [arr[3 * i], arr[3 * i + 1], arr[3 * i + 2]];
        arr[3 * i] = p.bind[3 * i]; arr[3 * i + 1] = p.bind[3 * i + 1]; arr[3 * i + 2] = p.bind[3 * i + 2];
        p.mesh.getVertexPosition(i, b).applyMatrix4(p.mesh.matrixWorld);
        [arr[3 * i], arr[3 * i + 1], arr[3 * i + 2]] = keep;
        want.set(0, 0, 0).addScaledVector(right, deltas[3 * j]).addScaledVector(up, deltas[3 * j + 1])
            .addScaledVector(fwd, deltas[3 * j + 2]).multiplyScalar(1 / f.scale);
        maxError = Math.max(maxError, a.sub(b).distanceTo(want));
        maxDelta = Math.max(maxDelta, want.length());
      }
      return {maxError, maxDelta, count: this.slotPrim.length};
    });
  }
  // For tests: every bone's local rotation and translation.
  boneState() {
    const out = [];
    for (const b of this.bones) out.push(...b.quaternion.toArray(), ...b.position.toArray());
    return out;
  }
}
