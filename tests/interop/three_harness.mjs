// three.js in plain Node: load a baked file, play its clip by three's own interpolants, and
// place the same scene at the exact poses from `ratmotion frames`.
import fs from 'node:fs';
import path from 'node:path';
import * as THREE from 'three';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';

// three's FileLoader (which reads data URIs through fetch) reports progress with
// ProgressEvent, which Node lacks.
if (typeof globalThis.ProgressEvent === 'undefined') {
  globalThis.ProgressEvent = class ProgressEvent extends Event {
    constructor(type, init = {}) {
      super(type);
      Object.assign(this, { lengthComputable: false, loaded: 0, total: 0 }, init);
    }
  };
}

/** Parses a .glb or .gltf (an external .bin is inlined as a data URI: Node's fetch has no
 * file URLs). Textures are stood in for by empty ones: Node has no image decoder (the browser
 * test loads them for real). */
export function loadGltf(file) {
  let bytes = fs.readFileSync(file);
  if (file.endsWith('.gltf')) {
    const doc = JSON.parse(bytes.toString('utf8'));
    for (const b of doc.buffers ?? []) {
      if (b.uri && !b.uri.startsWith('data:')) {
        const bin = fs.readFileSync(path.join(path.dirname(file), decodeURIComponent(b.uri)));
        b.uri = 'data:application/octet-stream;base64,' + bin.toString('base64');
      }
    }
    bytes = Buffer.from(JSON.stringify(doc));
  }
  const ab = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength);
  const loader = new GLTFLoader();
  loader.register(() => ({ name: 'node_textures', loadTexture: () => Promise.resolve(new THREE.Texture()) }));
  return new Promise((resolve, reject) => loader.parse(ab, '', resolve, reject));
}

/** Mesh objects in traversal order with their local bounding-box corners. */
export function meshes(scene) {
  const out = [];
  scene.traverse((o) => {
    if (o.isMesh) {
      o.geometry.computeBoundingBox();
      const b = o.geometry.boundingBox;
      const corners = [];
      for (const x of [b.min.x, b.max.x]) for (const y of [b.min.y, b.max.y]) for (const z of [b.min.z, b.max.z]) corners.push(new THREE.Vector3(x, y, z));
      out.push({ object: o, corners });
    }
  });
  return out;
}

/** World positions of every mesh's corners, as flat arrays. */
export function cornerPositions(list) {
  return list.map(({ object, corners }) => corners.map((c) => c.clone().applyMatrix4(object.matrixWorld).toArray()));
}

/** A player for the clip named `clipName`: reset, then setTime, as the issue prescribes. */
export function player(gltf, clipName) {
  const clip = gltf.animations.find((a) => a.name === clipName);
  if (!clip) throw new Error(`no clip named ${clipName}`);
  const mixer = new THREE.AnimationMixer(gltf.scene);
  const action = mixer.clipAction(clip);
  action.setLoop(THREE.LoopOnce);
  action.clampWhenFinished = true;
  action.play();
  return (t) => {
    action.reset();
    mixer.setTime(t);
    gltf.scene.updateMatrixWorld(true);
  };
}

/** Places the driven nodes of `scene` at the exact poses of frame `k` of `frames`. */
export function placeExact(scene, frames, nodeNames, k) {
  frames.motions.forEach((m, i) => {
    const node = scene.getObjectByName(THREE.PropertyBinding.sanitizeNodeName(nodeNames[i]));
    if (!node) throw new Error(`no node ${nodeNames[i]}`);
    const f = m.frames[k];
    node.position.fromArray(f.translation);
    node.quaternion.fromArray(f.rotation);
  });
  scene.updateMatrixWorld(true);
}

export function maxDistance(a, b) {
  let worst = 0;
  for (let i = 0; i < a.length; i++) {
    for (let j = 0; j < a[i].length; j++) {
      const [x, y, z] = a[i][j];
      const [u, v, w] = b[i][j];
      const d = Math.hypot(x - u, y - v, z - w);
      worst = Math.max(worst, Number.isNaN(d) ? Infinity : d);
    }
  }
  return worst;
}
