// Reading glTF files without any glTF library: the JSON and the bytes of every buffer, buffer
// view and image, so that the suite can compare an input with its baked output byte for byte.
import fs from 'node:fs';
import path from 'node:path';

/** Returns {json, buffers: [Buffer|null]} for a .glb or .gltf (external and data: URIs). */
export function readGltf(file) {
  const bytes = fs.readFileSync(file);
  let json, bin = null;
  if (bytes.length >= 12 && bytes.readUInt32LE(0) === 0x46546c67) {
    let off = 12;
    while (off + 8 <= bytes.length) {
      const len = bytes.readUInt32LE(off), type = bytes.readUInt32LE(off + 4);
      const chunk = bytes.subarray(off + 8, off + 8 + len);
      if (type === 0x4e4f534a) json = JSON.parse(chunk.toString('utf8'));
      else if (type === 0x004e4942 && bin === null) bin = chunk;
      off += 8 + len;
    }
  } else {
    json = JSON.parse(bytes.toString('utf8'));
  }
  const buffers = (json.buffers ?? []).map((b, i) => {
    if (b.uri === undefined) return i === 0 ? bin : null; // GLB chunk, or a meshopt fallback
    return uriBytes(b.uri, file);
  });
  return { json, buffers };
}

export function uriBytes(uri, file) {
  if (uri.startsWith('data:')) {
    const comma = uri.indexOf(',');
    const head = uri.slice(5, comma);
    const body = uri.slice(comma + 1);
    return head.endsWith(';base64') ? Buffer.from(body, 'base64') : Buffer.from(decodeURIComponent(body), 'latin1');
  }
  return fs.readFileSync(path.join(path.dirname(file), decodeURIComponent(uri)));
}

/** The bytes of buffer view `i`, or null when its buffer holds no data (a meshopt fallback). */
export function viewBytes(doc, i) {
  const v = doc.json.bufferViews[i];
  const buf = doc.buffers[v.buffer];
  if (!buf) return null;
  const start = v.byteOffset ?? 0;
  if (start + v.byteLength > buf.length) return null;
  return buf.subarray(start, start + v.byteLength);
}

/** The compressed bytes an EXT_meshopt_compression buffer view points at. */
export function meshoptBytes(doc, i) {
  const e = doc.json.bufferViews[i].extensions?.EXT_meshopt_compression;
  if (!e) return null;
  const buf = doc.buffers[e.buffer];
  if (!buf) return null;
  const start = e.byteOffset ?? 0;
  return buf.subarray(start, start + e.byteLength);
}

/** The bytes of image `i` (buffer view, data URI or file). */
export function imageBytes(doc, i, file) {
  const img = doc.json.images[i];
  if (img.bufferView !== undefined) return viewBytes(doc, img.bufferView);
  if (img.uri !== undefined) return uriBytes(img.uri, file);
  return null;
}
