// Preservation for the real-world suite (issue #11): everything the input had is in the baked
// output, byte for byte where bytes are concerned. `preservation(IN, OUT, drivenNodeNames)`
// returns the list of what was lost or changed (empty when all is kept):
//   - every top-level array at least as long (but `buffers`: the README documents that the
//     bake merges them into one);
//   - extensionsUsed and extensionsRequired keep every entry; top-level extensions unchanged;
//   - meshes, materials, textures, samplers, cameras, skins, animations equal at the same index;
//     nodes too, but for a driven node's translation and rotation (and a matrix, which the bake
//     rewrites as TRS; its scale must stay); scenes but for their node lists (a whole-model
//     motion wraps the roots);
//   - images equal but for where their bytes are (uri, bufferView), and the same bytes;
//   - accessors equal but for the bufferView index, and the bytes of the view they read (or of
//     its EXT_meshopt_compression data);
//   - the bytes of every input buffer view, and of every meshopt-compressed view, found in some
//     output view (views may be renumbered when buffers are merged).
// Numbers compare equal when they are the same f64 or the same f32 (the precision of glTF's
// floats).
import crypto from 'node:crypto';
import { readGltf, viewBytes, meshoptBytes, imageBytes } from './gltf_bytes.mjs';

// --- preservation ------------------------------------------------------------------------------
const hash = (b) => crypto.createHash('sha256').update(b).digest('hex');

/** Deep equality where numbers equal as f64 or as f32 (the same glTF float), keys unordered;
 * returns the first differing path or null. */
function diff(a, b, p = '') {
  if (typeof a === 'number' && typeof b === 'number') return a === b || Math.fround(a) === Math.fround(b) ? null : p || '.';
  if (a === null || b === null || typeof a !== 'object' || typeof b !== 'object') return a === b ? null : p || '.';
  if (Array.isArray(a) !== Array.isArray(b)) return p || '.';
  const keys = new Set([...Object.keys(a), ...Object.keys(b)]);
  for (const k of keys) {
    if (!(k in a) || !(k in b)) return `${p}.${k}`;
    const d = diff(a[k], b[k], `${p}.${k}`);
    if (d) return d;
  }
  return null;
}
const without = (o, keys) => Object.fromEntries(Object.entries(o).filter(([k]) => !keys.includes(k)));

export function preservation(inPath, outPath, drivenTargets) {
  const A = readGltf(inPath), B = readGltf(outPath);
  const a = A.json, b = B.json;
  const problems = [];
  // Top-level arrays (buffers are merged into one, as the README documents).
  for (const [k, v] of Object.entries(a)) {
    if (!Array.isArray(v) || ['buffers', 'extensionsUsed', 'extensionsRequired'].includes(k)) continue;
    const n = Array.isArray(b[k]) ? b[k].length : 0;
    if (n < v.length) problems.push(`${k}: ${v.length} in IN, ${n} in OUT`);
  }
  for (const k of ['extensionsUsed', 'extensionsRequired']) {
    for (const e of a[k] ?? []) if (!(b[k] ?? []).includes(e)) problems.push(`${k} lost ${e}`);
  }
  for (const [e, v] of Object.entries(a.extensions ?? {})) if (diff(v, b.extensions?.[e])) problems.push(`extensions.${e} changed`);
  // Objects kept as they were, at the same index.
  for (const k of ['meshes', 'materials', 'textures', 'samplers', 'cameras', 'skins', 'animations']) {
    (a[k] ?? []).forEach((o, i) => {
      const d = b[k]?.[i] === undefined ? '' : diff(o, b[k][i]);
      if (d !== null) problems.push(`${k}[${i}]${d}`);
    });
  }
  (a.nodes ?? []).forEach((n, i) => {
    const out = b.nodes?.[i];
    if (!out) return;
    const driven = n.name !== undefined && drivenTargets.includes(n.name);
    const d = driven ? diff(without(n, ['translation', 'rotation', 'matrix', 'scale']), without(out, ['translation', 'rotation', 'matrix', 'scale'])) : diff(n, out);
    if (d !== null) problems.push(`nodes[${i}]${d}`);
    if (driven && n.scale && diff(n.scale, out.scale ?? [1, 1, 1])) problems.push(`nodes[${i}].scale (driven node's scale not kept)`);
  });
  (a.scenes ?? []).forEach((s, i) => {
    const d = b.scenes?.[i] === undefined ? '' : diff(without(s, ['nodes']), without(b.scenes[i], ['nodes']));
    if (d !== null) problems.push(`scenes[${i}]${d}`);
  });
  (a.images ?? []).forEach((img, i) => {
    const out = b.images?.[i];
    if (!out) return;
    const d = diff(without(img, ['uri', 'bufferView', 'mimeType']), without(out, ['uri', 'bufferView', 'mimeType']));
    if (d !== null) problems.push(`images[${i}]${d}`);
    const x = imageBytes(A, i, inPath), y = out.bufferView !== undefined || out.uri !== undefined ? imageBytes(B, i, outPath) : null;
    if (!x || !y || !x.equals(y)) problems.push(`images[${i}] bytes differ`);
  });
  // Accessors: all but the bufferView index, and the bytes of the view they read.
  const dataOf = (doc, v) => viewBytes(doc, v) ?? meshoptBytes(doc, v);
  (a.accessors ?? []).forEach((acc, i) => {
    const out = b.accessors?.[i];
    if (!out) return;
    const d = diff(without(acc, ['bufferView']), without(out, ['bufferView']));
    if (d !== null) problems.push(`accessors[${i}]${d}`);
    if (acc.bufferView !== undefined) {
      const x = dataOf(A, acc.bufferView), y = out.bufferView === undefined ? null : dataOf(B, out.bufferView);
      if (x && (!y || !x.equals(y))) problems.push(`accessors[${i}] data differ`);
    }
  });
  // Every input view's bytes (and meshopt's compressed bytes) somewhere in the output.
  const have = new Set();
  (b.bufferViews ?? []).forEach((_, i) => {
    for (const x of [viewBytes(B, i), meshoptBytes(B, i)]) if (x) have.add(hash(x));
  });
  (a.bufferViews ?? []).forEach((_, i) => {
    for (const [what, x] of [['bytes', viewBytes(A, i)], ['meshopt bytes', meshoptBytes(A, i)]]) {
      if (x && !have.has(hash(x))) problems.push(`bufferViews[${i}] ${what} not in OUT`);
    }
  });
  return problems;
}
