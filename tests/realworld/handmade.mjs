// Hand-written glTF documents for the real-world suite (issue #11), for the structures that no
// exporter at hand writes on demand:
//
//   instancing.glb         EXT_mesh_gpu_instancing: node `Crowd` (child of a scaled, turned
//                          `Stage`) draws one box at 12 instances, TRANSLATION/ROTATION/SCALE
//                          accessors; extensionsUsed lists it
//   two_scenes.gltf        two scenes sharing the root node `Shared` (scene 1 is the default and
//                          also has `OnlyB`); buffer in an external two_scenes.bin
//   no_scenes.gltf         nodes and meshes but no `scenes` and no `scene`; data-URI buffer
//   texture_transform.glb  KHR_texture_transform on a material's base color texture, listed in
//                          extensionsUsed and extensionsRequired; PNG in a buffer view
//   data_uri_png.gltf      a .gltf whose PNG image and buffer are both data URIs
//   made_up.gltf           a valid document that requires the unknown extension EXT_made_up
//                          (the bake must refuse it)
//
//   node handmade.mjs WORK
import fs from 'node:fs';
import path from 'node:path';
import zlib from 'node:zlib';

const work = process.argv[2];
if (!work) throw new Error('usage: node handmade.mjs WORK');

const crcTable = Array.from({ length: 256 }, (_, n) => {
  let c = n;
  for (let k = 0; k < 8; k++) c = c & 1 ? 0xedb88320 ^ (c >>> 1) : c >>> 1;
  return c >>> 0;
});
function crc32(buf) {
  let c = 0xffffffff;
  for (const b of buf) c = crcTable[(c ^ b) & 0xff] ^ (c >>> 8);
  return (c ^ 0xffffffff) >>> 0;
}

/** A tiny valid PNG: 4 x 4 RGBA checkerboard of two colours. */
function tinyPng() {
  const chunk = (type, data) => {
    const len = Buffer.alloc(4); len.writeUInt32BE(data.length);
    const td = Buffer.concat([Buffer.from(type, 'ascii'), data]);
    const crc = Buffer.alloc(4); crc.writeUInt32BE(crc32(td));
    return Buffer.concat([len, td, crc]);
  };
  const w = 4, h = 4;
  const ihdr = Buffer.alloc(13);
  ihdr.writeUInt32BE(w, 0); ihdr.writeUInt32BE(h, 4);
  ihdr[8] = 8; ihdr[9] = 6; ihdr[10] = 0; ihdr[11] = 0; ihdr[12] = 0; // 8-bit RGBA
  const rows = [];
  for (let y = 0; y < h; y++) {
    rows.push(0); // filter: none
    for (let x = 0; x < w; x++) rows.push(...((x + y) % 2 ? [230, 120, 40, 255] : [40, 90, 200, 255]));
  }
  return Buffer.concat([
    Buffer.from([0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a]),
    chunk('IHDR', ihdr), chunk('IDAT', zlib.deflateSync(Buffer.from(rows))), chunk('IEND', Buffer.alloc(0)),
  ]);
}

/** A document under construction: one buffer, views appended 4-aligned. */
class Doc {
  constructor() {
    this.json = { asset: { version: '2.0', generator: 'ratmotion tests/realworld/handmade.mjs' }, accessors: [], bufferViews: [], buffers: [] };
    this.chunks = [];
    this.length = 0;
  }
  view(data, target) {
    const bytes = Buffer.from(data.buffer, data.byteOffset, data.byteLength);
    const pad = (4 - (this.length % 4)) % 4;
    if (pad) { this.chunks.push(Buffer.alloc(pad)); this.length += pad; }
    const v = { buffer: 0, byteOffset: this.length, byteLength: bytes.length };
    if (target) v.target = target;
    this.chunks.push(bytes);
    this.length += bytes.length;
    this.json.bufferViews.push(v);
    return this.json.bufferViews.length - 1;
  }
  accessor(array, type, { target, minmax = false, componentType } = {}) {
    const n = { SCALAR: 1, VEC2: 2, VEC3: 3, VEC4: 4 }[type];
    const a = {
      bufferView: this.view(array, target),
      componentType: componentType ?? (array instanceof Float32Array ? 5126 : array instanceof Uint16Array ? 5123 : 5125),
      count: array.length / n,
      type,
    };
    if (minmax) {
      a.min = Array(n).fill(Infinity); a.max = Array(n).fill(-Infinity);
      for (let i = 0; i < array.length; i++) {
        a.min[i % n] = Math.min(a.min[i % n], array[i]);
        a.max[i % n] = Math.max(a.max[i % n], array[i]);
      }
    }
    this.json.accessors.push(a);
    return this.json.accessors.length - 1;
  }
  /** A box mesh of half-extents (hx, hy, hz): POSITION, NORMAL, TEXCOORD_0, indices. */
  box(name, [hx, hy, hz], material) {
    const pos = [], nrm = [], uv = [], idx = [];
    const faces = [
      [[1, 0, 0], [0, 1, 0], [0, 0, 1]], [[-1, 0, 0], [0, 0, 1], [0, 1, 0]],
      [[0, 1, 0], [0, 0, 1], [1, 0, 0]], [[0, -1, 0], [1, 0, 0], [0, 0, 1]],
      [[0, 0, 1], [1, 0, 0], [0, 1, 0]], [[0, 0, -1], [0, 1, 0], [1, 0, 0]],
    ];
    for (const [n, u, v] of faces) {
      const base = pos.length / 3;
      for (const [su, sv] of [[-1, -1], [1, -1], [1, 1], [-1, 1]]) {
        const p = [0, 1, 2].map((k) => (n[k] + su * u[k] + sv * v[k]) * [hx, hy, hz][k]);
        pos.push(...p); nrm.push(...n); uv.push((su + 1) / 2, (sv + 1) / 2);
      }
      idx.push(base, base + 1, base + 2, base, base + 2, base + 3);
    }
    const prim = {
      attributes: {
        POSITION: this.accessor(new Float32Array(pos), 'VEC3', { target: 34962, minmax: true }),
        NORMAL: this.accessor(new Float32Array(nrm), 'VEC3', { target: 34962 }),
        TEXCOORD_0: this.accessor(new Float32Array(uv), 'VEC2', { target: 34962 }),
      },
      indices: this.accessor(new Uint16Array(idx), 'SCALAR', { target: 34963 }),
    };
    if (material !== undefined) prim.material = material;
    (this.json.meshes ??= []).push({ name, primitives: [prim] });
    return this.json.meshes.length - 1;
  }
  bin() {
    const pad = (4 - (this.length % 4)) % 4;
    return Buffer.concat([...this.chunks, Buffer.alloc(pad)]);
  }
  writeGlb(file) {
    const bin = this.bin();
    this.json.buffers = [{ byteLength: bin.length }];
    let js = Buffer.from(JSON.stringify(this.json), 'utf8');
    js = Buffer.concat([js, Buffer.alloc((4 - (js.length % 4)) % 4, 0x20)]);
    const header = Buffer.alloc(12);
    header.writeUInt32LE(0x46546c67, 0); header.writeUInt32LE(2, 4);
    header.writeUInt32LE(12 + 8 + js.length + 8 + bin.length, 8);
    const ch = (len, type) => { const b = Buffer.alloc(8); b.writeUInt32LE(len, 0); b.writeUInt32LE(type, 4); return b; };
    fs.writeFileSync(file, Buffer.concat([header, ch(js.length, 0x4e4f534a), js, ch(bin.length, 0x004e4942), bin]));
  }
  writeGltf(file, { externalBin } = {}) {
    const bin = this.bin();
    if (externalBin) {
      fs.writeFileSync(path.join(path.dirname(file), externalBin), bin);
      this.json.buffers = [{ byteLength: bin.length, uri: externalBin }];
    } else {
      this.json.buffers = [{ byteLength: bin.length, uri: 'data:application/octet-stream;base64,' + bin.toString('base64') }];
    }
    fs.writeFileSync(file, JSON.stringify(this.json, null, 1) + '\n');
  }
}

const quat = (axis, deg) => {
  const l = Math.hypot(...axis), h = (deg * Math.PI) / 360;
  return [...axis.map((a) => (a / l) * Math.sin(h)), Math.cos(h)];
};

// --- instancing.glb ----------------------------------------------------------------------------
{
  const d = new Doc();
  const mesh = d.box('Pawn', [0.1, 0.2, 0.1]);
  const t = [], r = [], s = [];
  for (let k = 0; k < 12; k++) {
    t.push((k % 4) * 0.6 - 0.9, 0.1 * (k % 3), Math.floor(k / 4) * 0.6 - 0.6);
    r.push(...quat([k % 2, 1, (k % 3) - 1], 17 * k));
    const sc = 0.7 + 0.05 * k;
    s.push(sc, sc * 1.1, sc);
  }
  // Instance attributes are not vertex attributes: their views have no target.
  const ext = {
    attributes: {
      TRANSLATION: d.accessor(new Float32Array(t), 'VEC3'),
      ROTATION: d.accessor(new Float32Array(r), 'VEC4'),
      SCALE: d.accessor(new Float32Array(s), 'VEC3'),
    },
  };
  d.json.nodes = [
    { name: 'Stage', children: [1], translation: [0.2, 0, -0.3], rotation: quat([0, 1, 0], 20), scale: [1.5, 1.5, 1.5] },
    { name: 'Crowd', mesh, translation: [0, 0.5, 0], extensions: { EXT_mesh_gpu_instancing: ext } },
  ];
  d.json.scenes = [{ name: 'Scene', nodes: [0] }];
  d.json.scene = 0;
  d.json.extensionsUsed = ['EXT_mesh_gpu_instancing'];
  d.writeGlb(path.join(work, 'instancing.glb'));
}

// --- two_scenes.gltf ---------------------------------------------------------------------------
{
  const d = new Doc();
  const big = d.box('Big', [0.5, 0.3, 0.4]);
  const small = d.box('Small', [0.2, 0.2, 0.2]);
  d.json.nodes = [
    { name: 'Shared', mesh: big, children: [1] },
    { name: 'Child', mesh: small, translation: [1, 0, 0], rotation: quat([0, 0, 1], 30) },
    { name: 'OnlyB', mesh: small, translation: [-2, 0, 0] },
  ];
  d.json.scenes = [{ name: 'A', nodes: [0] }, { name: 'B', nodes: [0, 2] }];
  d.json.scene = 1;
  d.writeGltf(path.join(work, 'two_scenes.gltf'), { externalBin: 'two_scenes.bin' });
}

// --- no_scenes.gltf ----------------------------------------------------------------------------
{
  const d = new Doc();
  const m = d.box('Slab', [0.6, 0.1, 0.3]);
  d.json.nodes = [
    { name: 'Alpha', mesh: m, children: [1], translation: [0, 0.2, 0] },
    { name: 'Beta', mesh: m, translation: [0, 0.5, 0], rotation: quat([1, 0, 0], 45) },
    { name: 'Gamma', mesh: m, translation: [1.5, 0, 0], scale: [0.5, 2, 0.5] },
  ];
  d.writeGltf(path.join(work, 'no_scenes.gltf'));
}

// --- texture_transform.glb ---------------------------------------------------------------------
{
  const d = new Doc();
  const image = d.view(tinyPng());
  d.json.images = [{ name: 'checker', bufferView: image, mimeType: 'image/png' }];
  d.json.samplers = [{ magFilter: 9728, minFilter: 9728, wrapS: 10497, wrapT: 10497 }];
  d.json.textures = [{ sampler: 0, source: 0 }];
  d.json.materials = [{
    name: 'Tiled',
    pbrMetallicRoughness: {
      baseColorTexture: { index: 0, extensions: { KHR_texture_transform: { offset: [0.25, 0.1], rotation: 0.4, scale: [3, 2] } } },
      metallicFactor: 0,
    },
  }];
  const m = d.box('Tile', [0.5, 0.05, 0.5], 0);
  d.json.nodes = [{ name: 'Tile', mesh: m, translation: [0, 0.05, 0] }];
  d.json.scenes = [{ nodes: [0] }];
  d.json.scene = 0;
  d.json.extensionsUsed = ['KHR_texture_transform'];
  d.json.extensionsRequired = ['KHR_texture_transform'];
  d.writeGlb(path.join(work, 'texture_transform.glb'));
}

// --- data_uri_png.gltf -------------------------------------------------------------------------
{
  const d = new Doc();
  d.json.images = [{ name: 'checker', uri: 'data:image/png;base64,' + tinyPng().toString('base64') }];
  d.json.textures = [{ source: 0 }];
  d.json.materials = [{ name: 'Painted', pbrMetallicRoughness: { baseColorTexture: { index: 0 } } }];
  const m = d.box('Crate', [0.4, 0.4, 0.4], 0);
  d.json.nodes = [{ name: 'Crate', mesh: m }];
  d.json.scenes = [{ nodes: [0] }];
  d.json.scene = 0;
  d.writeGltf(path.join(work, 'data_uri_png.gltf'));
}

// --- made_up.gltf ------------------------------------------------------------------------------
{
  const d = new Doc();
  const m = d.box('Thing', [0.3, 0.3, 0.3]);
  d.json.nodes = [{ name: 'Thing', mesh: m }];
  d.json.scenes = [{ nodes: [0] }];
  d.json.scene = 0;
  d.json.extensionsUsed = ['EXT_made_up'];
  d.json.extensionsRequired = ['EXT_made_up'];
  d.writeGltf(path.join(work, 'made_up.gltf'));
}

console.log(`handmade: wrote instancing.glb, two_scenes.gltf (+ .bin), no_scenes.gltf, texture_transform.glb, data_uri_png.gltf, made_up.gltf into ${work}`);
