// three.js in plain Node for the real-world suite (issue #11): loads any input or baked file
// (quantized, meshopt, Draco, instanced, skinned, morphed, with or without scenes), plays a clip
// with AnimationMixer, places the input at exact poses, and measures the points that three.js
// itself would draw:
//   - every plain mesh: the corners of the box around its POSITION attribute, in world space
//     (morphed meshes also their vertices with the morph weights applied, getVertexPosition);
//   - every SkinnedMesh: up to 2000 vertices skinned on the CPU by three.js
//     (skeleton.update(); applyBoneTransform(i, v)), then through matrixWorld;
//   - every InstancedMesh (EXT_mesh_gpu_instancing): each instance's box corners,
//     matrixWorld * instanceMatrix_k * corner.
// Draco: three's DRACOLoader decodes in Web Workers, which Node lacks; NodeDracoLoader below is
// a DRACOLoader that decodes on the main thread with the `draco3dgltf` npm package (the same
// decoder build glTF-Transform uses) and hands the result to DRACOLoader's own geometry
// builder, so GLTFLoader's KHR_draco_mesh_compression path runs unchanged.
import fs from 'node:fs';
import path from 'node:path';
import { createRequire } from 'node:module';
import * as THREE from 'three';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';
import { DRACOLoader } from 'three/examples/jsm/loaders/DRACOLoader.js';
import { MeshoptDecoder } from 'three/examples/jsm/libs/meshopt_decoder.module.js';

const require = createRequire(import.meta.url);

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

let dracoModule = null;
async function draco() {
  if (!dracoModule) dracoModule = await require('draco3dgltf').createDecoderModule({});
  return dracoModule;
}

class NodeDracoLoader extends DRACOLoader {
  preload() { return this; }
  async decodeGeometry(buffer, taskConfig) {
    const d = await draco();
    const decoder = new d.Decoder();
    const array = new Int8Array(buffer);
    const mesh = new d.Mesh();
    try {
      const status = decoder.DecodeArrayToMesh(array, array.byteLength, mesh);
      if (!status.ok() || mesh.ptr === 0) throw new Error(`Draco decoding failed: ${status.error_msg()}`);
      const types = { Float32Array: d.DT_FLOAT32, Int8Array: d.DT_INT8, Int16Array: d.DT_INT16, Int32Array: d.DT_INT32, Uint8Array: d.DT_UINT8, Uint16Array: d.DT_UINT16, Uint32Array: d.DT_UINT32 };
      const geometry = { index: null, attributes: [] };
      for (const name in taskConfig.attributeIDs) {
        const Typed = globalThis[taskConfig.attributeTypes[name]];
        const attribute = decoder.GetAttributeByUniqueId(mesh, taskConfig.attributeIDs[name]);
        const count = mesh.num_points(), itemSize = attribute.num_components();
        const byteLength = count * itemSize * Typed.BYTES_PER_ELEMENT;
        const ptr = d._malloc(byteLength);
        decoder.GetAttributeDataArrayForAllPoints(mesh, attribute, types[taskConfig.attributeTypes[name]], byteLength, ptr);
        const array = new Typed(d.HEAPF32.buffer, ptr, count * itemSize).slice();
        d._free(ptr);
        geometry.attributes.push({ name, count, itemSize, array, stride: itemSize, vertexColorSpace: taskConfig.vertexColorSpace });
      }
      const n = mesh.num_faces() * 3;
      const ptr = d._malloc(n * 4);
      decoder.GetTrianglesUInt32Array(mesh, n * 4, ptr);
      geometry.index = { array: new Uint32Array(d.HEAPF32.buffer, ptr, n).slice(), itemSize: 1 };
      d._free(ptr);
      return this._createGeometry(geometry);
    } finally {
      d.destroy(mesh);
      d.destroy(decoder);
    }
  }
}

/** Parses a .glb or .gltf (external buffers and images are inlined as data URIs: Node's fetch
 * reads no files). Textures are stood in for by empty ones: Node has no image decoder. */
export async function loadGltf(file) {
  let bytes = fs.readFileSync(file);
  if (file.endsWith('.gltf')) {
    const doc = JSON.parse(bytes.toString('utf8'));
    for (const b of [...(doc.buffers ?? []), ...(doc.images ?? [])]) {
      if (b.uri && !b.uri.startsWith('data:')) {
        const bin = fs.readFileSync(path.join(path.dirname(file), decodeURIComponent(b.uri)));
        b.uri = 'data:application/octet-stream;base64,' + bin.toString('base64');
      }
    }
    bytes = Buffer.from(JSON.stringify(doc));
  }
  await MeshoptDecoder.ready;
  const ab = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength);
  const loader = new GLTFLoader();
  loader.setMeshoptDecoder(MeshoptDecoder);
  loader.setDRACOLoader(new NodeDracoLoader());
  loader.register(() => ({ name: 'node_textures', loadTexture: () => Promise.resolve(new THREE.Texture()) }));
  const gltf = await new Promise((resolve, reject) => loader.parse(ab, '', resolve, reject));
  // A document without scenes: three gives no scene; its parentless nodes, in index order,
  // stand in for one (what a viewer that shows every node would draw).
  if (!gltf.scene) {
    const nodes = await gltf.parser.getDependencies('node');
    const root = new THREE.Group();
    root.name = '(no scene)';
    for (const n of nodes) if (n.parent === null) root.add(n);
    gltf.scene = root;
  }
  gltf.scene.updateMatrixWorld(true);
  return gltf;
}

const MAX_VERTICES = 2000;

/** Corners of the box around the POSITION attribute alone (three's computeBoundingBox also
 * spans every morph target at weight 1, which no vertex need reach: morphed meshes are
 * measured at their drawn, morphed vertices as well). */
function boxCorners(geometry) {
  const b = new THREE.Box3().setFromBufferAttribute(geometry.attributes.position);
  const out = [];
  for (const x of [b.min.x, b.max.x]) for (const y of [b.min.y, b.max.y]) for (const z of [b.min.z, b.max.z]) out.push(new THREE.Vector3(x, y, z));
  return out;
}

function sample(count) {
  const step = Math.max(1, Math.ceil(count / MAX_VERTICES));
  const out = [];
  for (let i = 0; i < count; i += step) out.push(i);
  return out;
}

/** What will be measured in `root`, in traversal order. */
export function measurables(root) {
  const list = [];
  root.traverse((o) => {
    if (!o.isMesh) return;
    const kind = o.isInstancedMesh ? 'instanced' : o.isSkinnedMesh ? 'skinned' : 'mesh';
    const item = { object: o, kind, name: o.name };
    if (kind === 'skinned') item.vertices = sample(o.geometry.attributes.position.count);
    else item.corners = boxCorners(o.geometry);
    if (kind === 'mesh' && o.geometry.morphAttributes.position?.length) item.morphVertices = sample(o.geometry.attributes.position.count);
    list.push(item);
  });
  return list;
}

/** World-space points per category: {corners, morphed, skinned, instanced}: arrays of [x,y,z]. */
export function measure(list) {
  const out = { corners: [], morphed: [], skinned: [], instanced: [] };
  const v = new THREE.Vector3(), m = new THREE.Matrix4(), w = new THREE.Matrix4();
  for (const it of list) {
    const o = it.object;
    if (it.kind === 'skinned') {
      o.skeleton.update();
      const pos = o.geometry.attributes.position;
      for (const i of it.vertices) {
        v.fromBufferAttribute(pos, i);
        o.applyBoneTransform(i, v);
        out.skinned.push(v.applyMatrix4(o.matrixWorld).toArray());
      }
    } else if (it.kind === 'instanced') {
      for (let k = 0; k < o.count; k++) {
        o.getMatrixAt(k, m);
        w.multiplyMatrices(o.matrixWorld, m);
        for (const c of it.corners) out.instanced.push(c.clone().applyMatrix4(w).toArray());
      }
    } else {
      for (const c of it.corners) out.corners.push(c.clone().applyMatrix4(o.matrixWorld).toArray());
      for (const i of it.morphVertices ?? []) out.morphed.push(o.getVertexPosition(i, v).applyMatrix4(o.matrixWorld).toArray());
    }
  }
  return out;
}

/** Largest distance between paired points (Infinity for NaN or a count mismatch). */
export function maxDistance(a, b) {
  if (a.length !== b.length) return Infinity;
  let worst = 0;
  for (let i = 0; i < a.length; i++) {
    const d = Math.hypot(a[i][0] - b[i][0], a[i][1] - b[i][1], a[i][2] - b[i][2]);
    worst = Math.max(worst, Number.isNaN(d) ? Infinity : d);
  }
  return worst;
}

/** A player for the clip named `clipName` on gltf.scene: reset(), then setTime(t). */
export function player(gltf, clipName) {
  const clip = gltf.animations.find((a) => a.name === clipName);
  if (!clip) throw new Error(`no animation named \`${clipName}\` (there are: ${gltf.animations.map((a) => a.name).join(', ') || 'none'})`);
  const mixer = new THREE.AnimationMixer(gltf.scene);
  const action = mixer.clipAction(clip);
  action.setLoop(THREE.LoopOnce);
  action.clampWhenFinished = true;
  action.play();
  const keys = new Set();
  for (const tr of clip.tracks) for (const t of tr.times) keys.add(t);
  return {
    keys: [...keys].sort((x, y) => x - y),
    tracks: clip.tracks.length,
    play(t) {
      action.reset();
      mixer.setTime(t);
      gltf.scene.updateMatrixWorld(true);
    },
  };
}

/** The input, set up to be placed at exact poses: a whole-model motion (no target) gets a new
 * group wrapping the scene's roots (so every object is at pose(t) times its original world
 * transform); a targeted one sets that node's translation and rotation, keeping its scale. */
export function exactPlacer(gltf, motions) {
  const scene = gltf.scene;
  const nodes = motions.map((m) => {
    if (m.target === null || m.target === undefined) {
      const wrap = new THREE.Group();
      wrap.name = '(exact whole-model root)';
      for (const child of [...scene.children]) wrap.add(child);
      scene.add(wrap);
      return wrap;
    }
    const node = scene.getObjectByName(THREE.PropertyBinding.sanitizeNodeName(m.target));
    if (!node) throw new Error(`the input's scene has no node \`${m.target}\``);
    return node;
  });
  return (frames, k) => {
    frames.motions.forEach((m, i) => {
      const f = m.frames[k];
      nodes[i].position.fromArray(f.translation);
      nodes[i].quaternion.fromArray(f.rotation);
    });
    scene.updateMatrixWorld(true);
  };
}
