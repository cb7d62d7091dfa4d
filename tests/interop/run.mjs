// The interop suite's driver: bake the matrix, run every client, compare, print the table.
import { spawnSync } from 'node:child_process';
import fs from 'node:fs';
import http from 'node:http';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import validator from 'gltf-validator';
import { chromium } from 'playwright-core';
import { loadGltf, meshes, cornerPositions, player, placeExact, maxDistance } from './three_harness.mjs';

const here = path.dirname(fileURLToPath(import.meta.url));
const args = process.argv.slice(2);
const opt = (name) => { const i = args.indexOf(name); return i >= 0 ? args[i + 1] : undefined; };
const root = opt('--root');
const work = opt('--work');
const writePicture = args.includes('--write-picture');
const bin = path.join(root, 'target/release/ratmotion');
const fixture = (p) => path.join(root, 'fixtures', p);

const rows = [];
const failures = [];
function record(file, client, samples, error, limit, note = '') {
  const ok = error <= limit;
  rows.push({ file, client, samples, error, limit, ok, note });
  if (!ok) failures.push(`${file} in ${client}: ${error.toExponential(3)} > ${limit.toExponential(3)} ${note}`);
}
function fail(file, client, message) {
  rows.push({ file, client, samples: 0, error: NaN, limit: NaN, ok: false, note: message });
  failures.push(`${file} in ${client}: ${message}`);
}

function ratmotion(argv) {
  const r = spawnSync(bin, argv, { encoding: 'utf8', maxBuffer: 1 << 28 });
  if (r.status !== 0) throw new Error(`ratmotion ${argv.join(' ')}: ${r.stderr}`);
  return r.stdout;
}

// 1. The matrix of baked files.
const modes = {
  linear: [],
  cubic: ['--interpolation', 'cubic'],
  // One key per frame at 480 fps: dense enough to hold the tolerance between keys too, and
  // every 24 fps Blender frame lands on a key.
  dense: ['--dense', '--fps', '480'],
  blender: ['--player', 'blender'],
};
const figures = ['fig1a', 'fig1b', 'fig2a', 'fig2b', 'fig3a', 'fig3b', 'fig4', 'fig5', 'fig6'];
const jobs = [];
for (const fig of figures) jobs.push({ name: `teapot_${fig}`, input: fixture('teapot.obj'), spec: fixture(`paper/${fig}.json`) });
jobs.push({ name: 'hierarchy_targets', input: fixture('hierarchy.gltf'), spec: fixture('hierarchy_targets.json') });
const files = [];
for (const job of jobs) {
  for (const [mode, flags] of Object.entries(modes)) {
    for (const ext of ['glb', 'gltf']) {
      const out = path.join(work, `${job.name}_${mode}.${ext}`);
      const summary = JSON.parse(ratmotion(['bake', job.input, '--motion', job.spec, '-o', out, '--json', ...flags]));
      files.push({ ...job, mode, ext, out, summary, label: path.basename(out) });
    }
  }
}
console.log(`baked ${files.length} files`);

// Exact poses at given times, from `ratmotion frames --at`.
function exactFrames(spec, times, tag) {
  const at = path.join(work, `${tag}.times`);
  fs.writeFileSync(at, times.join('\n'));
  return JSON.parse(ratmotion(['frames', '--motion', spec, '--at', at, '-o', '-']));
}

/** Times that are keys of every track of the clip. */
function sharedKeyTimes(gltf, clipName) {
  const clip = gltf.animations.find((a) => a.name === clipName);
  let shared = null;
  for (const tr of clip.tracks) {
    const s = new Set(tr.times);
    shared = shared === null ? s : new Set([...shared].filter((t) => s.has(t)));
  }
  return [...shared].sort((a, b) => a - b);
}

function keyTimes(gltf, clipName) {
  const clip = gltf.animations.find((a) => a.name === clipName);
  const set = new Set();
  for (const tr of clip.tracks) for (const t of tr.times) set.add(t);
  return [...set].sort((a, b) => a - b);
}

// 2. The Khronos validator.
for (const f of files) {
  const bytes = new Uint8Array(fs.readFileSync(f.out));
  const report = await validator.validateBytes(bytes, {
    uri: f.label,
    maxIssues: 0,
    externalResourceFunction: (uri) => Promise.resolve(new Uint8Array(fs.readFileSync(path.join(path.dirname(f.out), decodeURIComponent(uri))))),
  });
  const { numErrors, numWarnings, numInfos, messages } = report.issues;
  const infos = messages.filter((m) => m.severity === 2).map((m) => `${m.code} ${m.pointer ?? ''}`);
  if (infos.length) console.log(`validator infos for ${f.label}: ${[...new Set(infos)].join('; ')}`);
  const bad = messages.filter((m) => m.severity < 2).map((m) => `${m.code}: ${m.message} ${m.pointer ?? ''}`);
  if (numErrors + numWarnings > 0) fail(f.label, 'validator', bad.slice(0, 5).join(' | '));
  else rows.push({ file: f.label, client: 'validator', samples: numInfos, error: 0, limit: 0, ok: true, note: `${numInfos} infos` });
}

// 3. three.js in Node.
for (const f of files) {
  try {
    const played = await loadGltf(f.out);
    const exact = await loadGltf(f.out);
    const clip = f.summary.animation;
    const keys = keyTimes(played, clip);
    const duration = keys[keys.length - 1];
    const n = 240;
    const between = Array.from({ length: n }, (_, j) => duration * (j + 0.37) / n);
    const times = [...between, ...keys];
    const frames = exactFrames(f.spec, times, `${f.label}.three`);
    const nodes = f.summary.channels.map((c) => c.node_name);
    const play = player(played, clip);
    const pm = meshes(played.scene), em = meshes(exact.scene);
    const tol = f.summary.tolerance;
    let worst = 0;
    times.forEach((t, k) => {
      play(t);
      placeExact(exact.scene, frames, nodes, k);
      worst = Math.max(worst, maxDistance(cornerPositions(pm), cornerPositions(em)));
    });
    record(f.label, 'three.js', times.length, worst, tol);
  } catch (e) {
    fail(f.label, 'three.js', String(e));
  }
}

// 4. Blender: dense files at every frame; --player blender files at every frame and at
// sub-frames between keys; cubic files only at their keys (Blender drops the tangents).
const blenderFiles = files.filter((f) => f.mode !== 'linear');
console.log('Blender plays: dense files at every frame, --player blender files at every frame and between keys, cubic files only at the keys all their channels share (its importer drops CUBICSPLINE tangents, so between keys it plays its own handles); gltf-player linear files are not for Blender (it plays rotations by nlerp: bake those with --player blender).');
const manifest = [];
const blenderMeta = [];
for (const f of blenderFiles) {
  const g = await loadGltf(f.out);
  const keys = keyTimes(g, f.summary.animation);
  const duration = keys[keys.length - 1];
  const fps = 24;
  const everyFrame = Array.from({ length: Math.floor(duration * fps + 1e-9) + 1 }, (_, k) => k / fps);
  let times;
  if (f.mode === 'dense') times = everyFrame;
  else if (f.mode === 'blender') times = [...everyFrame, ...keys.slice(1).map((t, i) => 0.5 * (t + keys[i]))];
  // At a key of one channel another may be between its keys, where Blender's handles (not
  // the dropped tangents) decide: so only the keys all channels share.
  else times = sharedKeyTimes(g, f.summary.animation);
  const points = {};
  for (const { object, corners } of meshes(g.scene)) points[object.name] = corners.map((c) => c.toArray());
  manifest.push({ file: f.out, clip: f.summary.animation, times, points });
  blenderMeta.push({ f, times, g });
}
const manifestPath = path.join(work, 'blender_manifest.json');
const blenderOut = path.join(work, 'blender_out.json');
fs.writeFileSync(manifestPath, JSON.stringify(manifest));
const b = spawnSync('blender', ['--background', '--factory-startup', '--python', path.join(here, 'blender_play.py'), '--', manifestPath, blenderOut], { encoding: 'utf8', maxBuffer: 1 << 28 });
if (b.status !== 0 || !fs.existsSync(blenderOut)) {
  fail('(all)', 'blender', `blender failed (${b.status}): ${(b.stderr || '').slice(-2000)} ${(b.stdout || '').slice(-2000)}`);
} else {
  const results = JSON.parse(fs.readFileSync(blenderOut, 'utf8'));
  results.forEach((r, i) => {
    const { f, times, g } = blenderMeta[i];
    if (r.fps !== 24) fail(f.label, 'blender', `scene fps ${r.fps}, expected 24`);
    const frames = exactFrames(f.spec, times, `${f.label}.blender`);
    const nodes = f.summary.channels.map((c) => c.node_name);
    const em = meshes(g.scene);
    let worst = 0;
    times.forEach((t, k) => {
      placeExact(g.scene, frames, nodes, k);
      const exact = cornerPositions(em);
      const playedPts = em.map(({ object }) => r.samples[k][object.name]);
      worst = Math.max(worst, maxDistance(playedPts, exact));
    });
    const what = { dense: 'every frame', blender: 'frames and between keys', cubic: 'shared keys only' }[f.mode];
    record(f.label, `blender (${what})`, times.length, worst, f.summary.tolerance);
  });
}

// 5. A real page in headless Chromium.
const server = http.createServer((req, res) => {
  const url = new URL(req.url, 'http://127.0.0.1');
  let p = decodeURIComponent(url.pathname);
  const file = p.startsWith('/work/') ? path.join(work, p.slice(6)) : path.join(here, p);
  if (!fs.existsSync(file) || fs.statSync(file).isDirectory()) { res.writeHead(404); res.end(); return; }
  const type = file.endsWith('.html') ? 'text/html' : file.endsWith('.js') || file.endsWith('.mjs') ? 'text/javascript' : 'application/octet-stream';
  res.writeHead(200, { 'content-type': type });
  res.end(fs.readFileSync(file));
});
await new Promise((r) => server.listen(0, '127.0.0.1', r));
const port = server.address().port;
const browser = await chromium.launch({
  executablePath: '/usr/bin/chromium',
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking', '--disable-component-update', '--disable-sync', '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
});
try {
  const page = await browser.newPage({ viewport: { width: 480, height: 360 } });
  const pageErrors = [];
  page.on('pageerror', (e) => pageErrors.push(String(e)));
  for (const f of files.filter((x) => x.mode === 'linear' && x.ext === 'glb' && (x.name === 'teapot_fig5' || x.name === 'hierarchy_targets'))) {
    await page.goto(`http://127.0.0.1:${port}/viewer.html?file=/work/${f.label}&clip=${f.summary.animation}`);
    const duration = await page.evaluate(async () => (await window.api.ready).duration);
    const instants = [0, 0.25, 0.5, 0.75, 1].map((u) => u * duration);
    const frames = exactFrames(f.spec, instants, `${f.label}.page`);
    const exact = await loadGltf(f.out);
    const em = meshes(exact.scene);
    const nodes = f.summary.channels.map((c) => c.node_name);
    let worst = 0, blank = 0;
    const shots = [];
    for (let k = 0; k < instants.length; k++) {
      const r = await page.evaluate(async (t) => (await window.api.ready).renderAt(t), instants[k]);
      placeExact(exact.scene, frames, nodes, k);
      worst = Math.max(worst, maxDistance(r.corners, cornerPositions(em)));
      if (r.changed < 0.005 * r.total) blank++;
      const shot = path.join(work, `${f.name}_${k}.png`);
      await page.locator('canvas').screenshot({ path: shot });
      shots.push(shot);
    }
    if (pageErrors.length) fail(f.label, 'chromium page', pageErrors.join('; '));
    if (blank) fail(f.label, 'chromium page', `${blank} of 5 screenshots are blank`);
    record(f.label, 'chromium page', instants.length, worst, f.summary.tolerance, `${shots.length} screenshots`);
    if (f.name === 'teapot_fig5') {
      // The README's picture: the five instants in one frame.
      const strip = await page.evaluate(async (times) => (await window.api.ready).composite(times), instants);
      const png = Buffer.from(strip.split(',')[1], 'base64');
      fs.writeFileSync(path.join(work, 'teapot_fig5.png'), png);
      if (writePicture) {
        fs.mkdirSync(path.join(root, 'docs'), { recursive: true });
        fs.writeFileSync(path.join(root, 'docs/teapot_fig5.png'), png);
        console.log('wrote docs/teapot_fig5.png');
      }
    }
  }
} finally {
  await browser.close();
  server.close();
}

// 6. The Blender add-on (blender/ratmotion_addon.py), installed and driven headless: its bake
// against `ratmotion frames` at the object's box corners, its preview curve through the
// trajectory, and a zero weight refused with nothing changed (tests/interop/blender_addon.py).
{
  const out = path.join(work, 'blender_addon.json');
  const b = spawnSync('blender', ['--background', '--factory-startup', '--python', path.join(here, 'blender_addon.py'), '--',
    bin, path.join(root, 'blender/ratmotion_addon.py'), work, out], { encoding: 'utf8', maxBuffer: 1 << 28 });
  if (!fs.existsSync(out)) {
    fail('blender add-on', 'blender', `blender failed (${b.status}): ${(b.stdout || '').slice(-2000)} ${(b.stderr || '').slice(-1000)}`);
  } else {
    const r = JSON.parse(fs.readFileSync(out, 'utf8'));
    for (const f of r.failures) fail('blender add-on', 'blender', f);
    if (r.bake_worst !== undefined) {
      record('blender add-on: Bake', 'blender (frames, between keys)', r.bake_samples, r.bake_worst, r.tolerance,
        `${r.keys} keys (ratmotion placed ${r.ratmotion_keys}, ${r.keys_between_frames} between frames)`);
    }
    if (r.preview_off_curve !== undefined) {
      record('blender add-on: Preview path', 'blender (curve vs frames)', r.preview_points, r.preview_off_curve, 1e-3);
    }
    if (r.interpolate_at_empties !== undefined) {
      record('blender add-on: interpolate', 'blender (at the empties)', 4, r.interpolate_at_empties, r.tolerance,
        `${r.interpolate_keys} keys`);
    }
    if (r.parented_at_empties !== undefined) {
      record('blender add-on: parented, 29.97 fps', 'blender (at the empties)', 4, r.parented_at_empties, r.tolerance);
    }
    const refused = (r.zero_weight_message || '').includes('w = 0');
    if (refused) record('blender add-on: zero weight', 'blender (refused, unchanged)', 1, 0, 0, r.zero_weight_message.split(': ').slice(-2).join(': '));
    else fail('blender add-on: zero weight', 'blender', `message: ${r.zero_weight_message}`);
    const svg = path.join(work, 'blender_addon.svg');
    if (writePicture && fs.existsSync(svg)) {
      fs.copyFileSync(svg, path.join(root, 'docs/figures/blender_addon.svg'));
      console.log('wrote docs/figures/blender_addon.svg');
    }
  }
}

// 7. The table.
const pad = (s, n) => String(s).padEnd(n);
console.log('\n' + pad('file', 36) + pad('client', 34) + pad('samples', 9) + pad('largest error', 15) + pad('tolerance', 12) + 'result');
for (const r of rows) {
  const err = r.client === 'validator' ? '0 errors' : Number.isFinite(r.error) ? r.error.toExponential(3) : '-';
  const lim = r.client === 'validator' ? '0 warnings' : Number.isFinite(r.limit) ? r.limit.toExponential(3) : '-';
  console.log(pad(r.file, 36) + pad(r.client, 34) + pad(r.samples, 9) + pad(err, 15) + pad(lim, 12) + (r.ok ? 'ok' : 'FAILED') + (r.note ? `  ${r.note}` : ''));
}
for (const f of failures) console.log(`FAILED: ${f}`);
const passed = rows.filter((r) => r.ok).length;
console.log(`interop: ${passed} passed, ${rows.length - passed} failed`);
process.exit(rows.length - passed > 0 ? 1 : 0);
