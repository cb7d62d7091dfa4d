// The real-world glTF suite's checker (issue #11). For every (input, spec) case below and each of
// `--interpolation linear` and `cubic`:
//   1. bake:      `ratmotion bake IN --motion SPEC -o OUT.glb --json`: exit code and summary;
//   2. verify:    `ratmotion verify OUT --motion SPEC --input IN --json`: exit code, max_error
//                 against the tolerance;
//   3. validator: the Khronos glTF-Validator on IN and on OUT: the errors and warnings OUT has
//                 that IN has not (counted per code);
//   4. three.js:  OUT's bake clip (named after the spec's stem) played by AnimationMixer
//                 (reset(), then setTime(t)) at 200 times plus every key, against IN loaded in
//                 three.js and placed at the exact poses of `ratmotion frames --at` (a
//                 whole-model motion wraps the scene's roots in a group at pose(t); a targeted
//                 one sets that node's translation and rotation): world-space box corners of
//                 every mesh (and morphed vertices of morphed meshes), up to 2000 CPU-skinned
//                 vertices of every SkinnedMesh, and the box corners of every instance of every
//                 InstancedMesh; largest distance against the bake's tolerance (relative slack
//                 1e-9);
//   5. preservation: everything IN had is in OUT: every top-level array at least as long;
//                 extensionsUsed/extensionsRequired/extensions kept; meshes, materials,
//                 textures, samplers, cameras, skins, animations, accessors (but for their
//                 bufferView index) and nodes (but for a driven node's translation and
//                 rotation) equal at the same index; images with the same bytes; and the bytes
//                 of every input buffer view (and of every meshopt-compressed view) found in
//                 some output view, since views may be renumbered when buffers are merged.
// A case passes when the bake exits 0, verify exits 0, the validator adds nothing, three.js
// stays within the tolerance and preservation holds. Cases that must be REFUSED pass when the
// bake exits 2 with a one-line message that says what the issue asks (see REFUSALS) and writes
// no file. Prints one row per case and `N passed, N failed`; exits 1 when a case fails.
//
// three.js reads meshopt with its own meshopt_decoder.module.js and Draco through a main-thread
// DRACOLoader on the draco3dgltf package (three_play.mjs), so compressed files are played too.
//
//   node check.mjs --root REPO --work WORK [--only SUBSTRING]   (WORK made by make_inputs.sh;
//   RATMOTION=PATH overrides REPO/target/release/ratmotion)
import { spawnSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import validator from 'gltf-validator';
import { readGltf } from './gltf_bytes.mjs';
import { preservation } from './preserve.mjs';
import { loadGltf, measurables, measure, maxDistance, player, exactPlacer } from './three_play.mjs';

const here = path.dirname(fileURLToPath(import.meta.url));
const args = process.argv.slice(2);
const opt = (name) => { const i = args.indexOf(name); return i >= 0 ? args[i + 1] : undefined; };
const root = path.resolve(opt('--root') ?? path.join(here, '../..'));
const work = path.resolve(opt('--work') ?? '');
const only = opt('--only'); // a substring of the input file name, to run a subset
const bin = process.env.RATMOTION ?? path.join(root, 'target/release/ratmotion');
const SAMPLES = 200;
const SLACK = 1 + 1e-9;

// three.js prints a line for every extension it does not know (EXT_made_up) and every node a
// clip names that a scene lacks; keep them, but once each.
const seenWarnings = new Set();
const warn = console.warn;
console.warn = (...a) => { const s = a.join(' '); if (!seenWarnings.has(s)) { seenWarnings.add(s); warn(`(three.js) ${s}`); } };

// --- the cases ---------------------------------------------------------------------------------
const CASES = [
  { input: 'teapot.glb', kind: 'Blender OBJ->glTF (float)', spec: 'whole' },
  { input: 'teapot_gltfpack.glb', kind: 'gltfpack (KHR_mesh_quantization)', spec: 'whole', bound: ['mesh'] },
  { input: 'teapot_gltfpack_cc.glb', kind: 'gltfpack -cc (EXT_meshopt_compression)', spec: 'whole', bound: ['mesh'] },
  { input: 'teapot_gt_quantize.glb', kind: 'gltf-transform quantize', spec: 'whole' },
  { input: 'teapot_gt_quantize.glb', kind: 'gltf-transform quantize', spec: 'lid' },
  { input: 'teapot_gt_meshopt.glb', kind: 'gltf-transform meshopt', spec: 'whole', bound: ['mesh'] },
  { input: 'teapot_gt_draco.glb', kind: 'gltf-transform draco', spec: 'whole', bound: ['declared bounds'] },
  { input: 'hierarchy.glb', kind: 'fixture (camera, matrix, animation)', spec: 'whole' },
  { input: 'skinned.glb', kind: 'Blender skin (3-bone chain)', spec: 'whole', bound: ['skinned'] },
  { input: 'skinned.glb', kind: 'Blender skin (3-bone chain)', spec: 'skin_bone', bound: ['skinned'] },
  { input: 'skinned.glb', kind: 'Blender skin (3-bone chain)', spec: 'skin_armature', bound: ['skinned'] },
  { input: 'morph.glb', kind: 'Blender shape keys (morph targets)', spec: 'whole', bound: ['morph'] },
  { input: 'instancing.glb', kind: 'EXT_mesh_gpu_instancing (12)', spec: 'whole', bound: ['instanced'] },
  { input: 'instancing.glb', kind: 'EXT_mesh_gpu_instancing (12)', spec: 'instanced', bound: ['instanced'] },
  { input: 'two_scenes.gltf', kind: 'REFUSE: whole model, a root shared by another scene', spec: 'whole', refuse: 'shared_root' },
  { input: 'two_scenes.gltf', kind: 'two scenes, shared root (+.bin)', spec: 'shared_root' },
  { input: 'no_scenes.gltf', kind: 'REFUSE: whole model, no scenes', spec: 'whole', refuse: 'no_scene' },
  { input: 'texture_transform.glb', kind: 'KHR_texture_transform required', spec: 'whole' },
  { input: 'data_uri_png.gltf', kind: 'data-URI PNG (.gltf)', spec: 'whole' },
  { input: 'skinned.glb', kind: 'REFUSE: target is the skinned mesh', spec: 'skin_mesh_node', refuse: 'skinned_node' },
  { input: 'made_up.gltf', kind: 'REFUSE: unknown required extension', spec: 'whole', refuse: 'unknown_extension' },
];
const INTERPOLATIONS = ['linear', 'cubic'];

const escapeRe = (s) => s.replace(/[.*+?^${}()|[\]\\]/g, '\\$&');

/** What each refusal's one-line message must say. */
const REFUSALS = {
  // A motion on the skinned mesh's own node: glTF ignores that node's transform; the message
  // says so and names the skeleton's root joint (what to drive instead).
  skinned_node(msg, c) {
    const j = readGltf(c.inPath).json;
    const target = JSON.parse(fs.readFileSync(c.specPath, 'utf8')).target;
    const node = j.nodes.find((n) => n.name === target);
    const skin = j.skins[node.skin];
    let rootJoint = skin.skeleton;
    if (rootJoint === undefined) {
      const parent = new Map();
      j.nodes.forEach((n, i) => (n.children ?? []).forEach((ch) => parent.set(ch, i)));
      rootJoint = skin.joints.find((jn) => !skin.joints.includes(parent.get(jn)));
    }
    const name = j.nodes[rootJoint].name;
    const miss = [];
    if (!/ignor/i.test(msg) || !/transform/i.test(msg)) miss.push("does not say glTF ignores the node's transform");
    if (!msg.includes(name)) miss.push(`does not name the root joint \`${name}\``);
    return miss;
  },
  // A whole-model motion where a root of the default scene is also a root of a scene that lacks
  // the default scene's other roots: one new root cannot wrap it in both (README, Placement).
  shared_root(msg, c) {
    const j = readGltf(c.inPath).json;
    const def = j.scene ?? 0;
    const other = j.scenes.findIndex((s, i) => i !== def && s.nodes.some((n) => j.scenes[def].nodes.includes(n)));
    const miss = [];
    if (!msg.includes(`scenes[${def}]`) || !msg.includes(`scenes[${other}]`)) miss.push(`does not name scenes[${def}] and scenes[${other}]`);
    if (!/target/.test(msg)) miss.push('does not say to give a `target`');
    return miss;
  },
  // A whole-model motion in a document without scenes: nothing is "the model".
  no_scene(msg) {
    const miss = [];
    if (!/no scene/.test(msg)) miss.push('does not say the file has no scene');
    if (!/target/.test(msg)) miss.push('does not say to give a `target`');
    return miss;
  },
  // An unknown required extension: after the file name, the message starts with its name.
  unknown_extension(msg, c) {
    const ext = readGltf(c.inPath).json.extensionsRequired[0];
    const file = `(?:${escapeRe(c.inPath)}|${escapeRe(c.input)})`;
    return new RegExp(`^ratmotion: error: ${file}: ${escapeRe(ext)}\\b`).test(msg) ? [] : [`does not start, after the file name, with \`${ext}\``];
  },
};

// --- helpers -----------------------------------------------------------------------------------
function run(argv) {
  const r = spawnSync(bin, argv, { encoding: 'utf8', maxBuffer: 1 << 28, timeout: 180_000 });
  if (r.error) return { status: -1, stdout: '', stderr: String(r.error), signal: r.signal };
  return { status: r.status ?? -1, stdout: r.stdout, stderr: r.stderr.trim(), signal: r.signal };
}
const firstLine = (s) => (s.split('\n')[0] ?? '').slice(0, 300);
const exp = (x) => (Number.isFinite(x) ? x.toExponential(2) : String(x));

const validatorCache = new Map();
async function validate(file) {
  if (validatorCache.has(file)) return validatorCache.get(file);
  const report = await validator.validateBytes(new Uint8Array(fs.readFileSync(file)), {
    uri: path.basename(file),
    maxIssues: 0,
    externalResourceFunction: (uri) => Promise.resolve(new Uint8Array(fs.readFileSync(path.join(path.dirname(file), decodeURIComponent(uri))))),
  });
  const counts = new Map();
  for (const m of report.issues.messages) {
    const key = `${m.severity}|${m.code}`;
    counts.set(key, (counts.get(key) ?? 0) + 1);
  }
  const res = { counts, messages: report.issues.messages };
  validatorCache.set(file, res);
  return res;
}

/** Errors and warnings OUT has more of than IN, per code; infos likewise, reported only. */
async function validatorAdded(inFile, outFile) {
  const a = await validate(inFile), b = await validate(outFile);
  const added = [], infos = [];
  for (const [key, n] of b.counts) {
    const extra = n - (a.counts.get(key) ?? 0);
    if (extra <= 0) continue;
    const [sev, code] = key.split('|');
    const where = b.messages.filter((m) => m.code === code).slice(0, 2).map((m) => `${m.pointer ?? ''} ${m.message}`).join('; ');
    (Number(sev) <= 1 ? added : infos).push({ code, extra, severity: ['error', 'warning', 'info', 'hint'][sev], where });
  }
  return { added, infos };
}

function exactFrames(specPath, times, tag) {
  const at = path.join(work, `${tag}.times`);
  fs.writeFileSync(at, times.join('\n'));
  const r = run(['frames', '--motion', specPath, '--at', at, '-o', '-']);
  if (r.status !== 0) throw new Error(`ratmotion frames: ${firstLine(r.stderr)}`);
  return JSON.parse(r.stdout);
}

async function threeCheck(c, outPath, clipName, tag) {
  const played = await loadGltf(outPath);
  const ref = await loadGltf(c.inPath);
  const p = player(played, clipName);
  if (!p.keys.length) throw new Error(`the clip \`${clipName}\` has no keys`);
  const duration = p.keys[p.keys.length - 1];
  const times = [...Array.from({ length: SAMPLES }, (_, j) => (duration * (j + 0.37)) / SAMPLES), ...p.keys];
  const frames = exactFrames(c.specPath, times, tag);
  const place = exactPlacer(ref, frames.motions);
  const pl = measurables(played.scene), rl = measurables(ref.scene);
  const sig = (l) => l.map((x) => `${x.kind} ${x.name}`).join(', ');
  if (sig(pl) !== sig(rl)) throw new Error(`three.js draws other meshes in OUT's default scene [${sig(pl)}] than in IN's [${sig(rl)}]`);
  const worst = { corners: 0, morphed: 0, skinned: 0, instanced: 0 };
  const count = {};
  times.forEach((t, k) => {
    p.play(t);
    place(frames, k);
    const a = measure(pl), b = measure(rl);
    for (const key of Object.keys(worst)) {
      count[key] = a[key].length;
      worst[key] = Math.max(worst[key], maxDistance(a[key], b[key]));
    }
  });
  const kinds = Object.keys(worst).filter((key) => count[key] > 0);
  if (!kinds.length) throw new Error('three.js draws no mesh to measure');
  return { max: Math.max(...kinds.map((key) => worst[key])), worst, kinds, count, samples: times.length };
}

// --- one case ----------------------------------------------------------------------------------
async function runCase(c, interp) {
  const row = { kind: c.kind, input: c.input, spec: c.spec, interp, cells: {}, details: [], ok: false };
  const stem = `${path.basename(c.input).replace(/\.[^.]+$/, '')}__${c.spec}__${interp}`;
  const outPath = path.join(work, 'out', `${stem}.glb`);
  fs.rmSync(outPath, { force: true });
  const bake = run(['bake', c.inPath, '--motion', c.specPath, '-o', outPath, '--json', '--interpolation', interp]);
  row.cells.bake = String(bake.status);
  if (bake.signal) row.cells.bake = `signal ${bake.signal}`;

  if (c.refuse) {
    const lines = bake.stderr.split('\n').filter((l) => l.trim());
    const miss = [];
    if (bake.status !== 2) miss.push(`exit ${bake.status}, expected 2`);
    if (lines.length !== 1) miss.push(`${lines.length} lines on standard error, expected 1`);
    if (fs.existsSync(outPath)) miss.push('an output file was written');
    if (bake.status === 2) miss.push(...REFUSALS[c.refuse](lines[0] ?? '', c));
    row.cells.bake = bake.status === 2 ? '2 (refused)' : `${bake.status} (not refused)`;
    for (const k of ['verify', 'validator', 'three', 'kinds']) row.cells[k] = 'n/a';
    row.cells.preserve = 'n/a';
    row.ok = miss.length === 0;
    row.details.push(`message: ${lines.join(' | ') || '(none)'}`);
    if (miss.length) row.details.push(`refusal: ${miss.join('; ')}`);
    return row;
  }

  let summary = null;
  if (bake.status === 0) {
    try { summary = JSON.parse(bake.stdout); } catch (e) { row.details.push(`bake: --json printed no JSON: ${e}`); }
    if (!fs.existsSync(outPath)) { row.details.push('bake: exit 0 but no output file'); summary = null; }
  } else {
    row.details.push(`bake: ${firstLine(bake.stderr) || '(no message)'}`);
  }
  if (!summary) {
    for (const k of ['verify', 'validator', 'three', 'kinds', 'preserve']) row.cells[k] = '-';
    return row;
  }
  const tol = summary.tolerance;
  const checks = [];
  if (!(summary.certified_error <= tol)) { row.details.push(`bake: certified ${exp(summary.certified_error)} beyond the tolerance`); checks.push(false); }
  row.details.push(`bake: ${summary.interpolation}, tolerance ${exp(tol)}, certified ${exp(summary.certified_error)}; ` +
    summary.channels.map((ch) => `motions[${ch.motion}] -> \`${ch.node_name}\`: ${ch.keys} keys, largest error ${exp(ch.max_error)}`).join('; ') +
    (summary.warnings?.length ? `; warnings: ${summary.warnings.join(' | ')}` : ''));

  // the bound the bake names: what the input carries, read from the data (not conservative)
  if (c.bound) {
    const named = summary.bound ?? [];
    const ok = c.bound.every((b) => named.includes(b)) && !named.some((b) => /conservative/.test(b));
    row.details.push(`bound: ${named.join(', ')}${ok ? '' : ` (expected ${c.bound.join(', ')}, nothing conservative)`}`);
    checks.push(ok);
  }

  // verify
  const ver = run(['verify', outPath, '--motion', c.specPath, '--input', c.inPath, '--json']);
  let vOk = ver.status === 0;
  try {
    const v = JSON.parse(ver.stdout);
    row.cells.verify = `${exp(v.max_error)} (cert ${exp(v.certified_error)})/${exp(v.tolerance)}` + (ver.status ? ` (exit ${ver.status})` : '');
    if (v.problems?.length) row.details.push(`verify problems: ${v.problems.join('; ')}`);
    if (!(v.max_error <= v.tolerance * SLACK)) vOk = false;
    if (v.outcome !== 'within' || !(v.certified_error <= v.tolerance)) {
      row.details.push(`verify: ${v.outcome}, certified ${exp(v.certified_error)}`);
      vOk = false;
    }
  } catch {
    row.cells.verify = `exit ${ver.status}`;
    row.details.push(`verify: ${firstLine(ver.stderr) || '(no message)'}`);
    vOk = false;
  }
  checks.push(vOk);

  // validator
  try {
    const { added, infos } = await validatorAdded(c.inPath, outPath);
    row.cells.validator = added.length ? added.map((x) => `${x.code}${x.extra > 1 ? 'x' + x.extra : ''}`).join(', ') : 'none';
    for (const x of added) row.details.push(`validator ${x.severity} ${x.code} (+${x.extra}): ${x.where}`);
    if (infos.length) row.details.push(`validator infos added (not counted): ${infos.map((x) => x.code).join(', ')}`);
    checks.push(added.length === 0);
  } catch (e) {
    row.cells.validator = 'crashed';
    row.details.push(`validator: ${e}`);
    checks.push(false);
  }

  // three.js
  try {
    const r = await threeCheck(c, outPath, summary.animation, stem);
    row.cells.three = `${exp(r.max)}/${exp(tol)}`;
    const names = { corners: 'corners', morphed: 'morphed', skinned: 'skinned', instanced: 'instances' };
    row.cells.kinds = r.kinds.map((k) => `${names[k]} ${exp(r.worst[k])}`).join(', ');
    const points = { corners: 'box corners', morphed: 'morphed vertices', skinned: 'skinned vertices', instanced: 'instance box corners' };
    row.details.push(`three.js: ${r.samples} times; ` + r.kinds.map((k) => `${r.count[k]} ${points[k]}, worst ${exp(r.worst[k])}`).join('; '));
    // The certified bound holds what three.js draws (skins, instances, morphs included).
    const cert = summary.certified_error;
    if (!(r.max <= cert * SLACK)) row.details.push(`three.js ${exp(r.max)} above the certified bound ${exp(cert)}`);
    checks.push(r.max <= tol * SLACK && r.max <= cert * SLACK);
  } catch (e) {
    row.cells.three = 'error';
    row.cells.kinds = '-';
    row.details.push(`three.js: ${String(e.message ?? e).split('\n')[0]}`);
    checks.push(false);
  }

  // preservation
  try {
    const targets = JSON.parse(fs.readFileSync(c.specPath, 'utf8'));
    const driven = (targets.motions ?? [targets]).map((m) => m.target).filter((t) => t !== undefined);
    const problems = preservation(c.inPath, outPath, driven);
    row.cells.preserve = problems.length ? `FAILED (${problems.length})` : 'ok';
    if (problems.length) row.details.push(`preservation: ${problems.slice(0, 8).join('; ')}${problems.length > 8 ? `; ... (${problems.length} in all)` : ''}`);
    checks.push(problems.length === 0);
  } catch (e) {
    row.cells.preserve = 'error';
    row.details.push(`preservation: ${e}`);
    checks.push(false);
  }

  row.ok = checks.every(Boolean);
  return row;
}

// --- main --------------------------------------------------------------------------------------
if (!fs.existsSync(bin)) { console.error(`check: no ratmotion binary at ${bin}`); process.exit(2); }
fs.mkdirSync(path.join(work, 'out'), { recursive: true });
const rows = [];
const t0 = Date.now();
/** Runs `check(case, interp)` on every case (those `--only` names) in both interpolations. */
async function runAll(cases, check, label) {
  for (const c of cases) {
    if (only && !c.input.includes(only)) continue;
    c.inPath = path.join(work, c.input);
    c.specPath = path.join(here, 'specs', `${c.spec}.json`);
    for (const interp of INTERPOLATIONS) {
      let row;
      try {
        row = await check(c, interp);
      } catch (e) {
        // The harness never dies on a case: whatever went wrong is that case's failure.
        row = { kind: c.kind, input: c.input, spec: c.spec, interp, cells: { bake: '?' }, details: [`harness: ${e.stack ?? e}`], ok: false };
      }
      rows.push(row);
      process.stderr.write(`  ${row.ok ? 'ok    ' : 'FAILED'} ${label}${c.input} ${c.spec} ${interp}\n`);
    }
  }
}
await runAll(CASES, runCase, '');

// --- reduce: re-keying animations of these files -------------------------------------------------
// Each input gets a dense 240 fps bake of its spec (the animation to re-key); `reduce` re-keys it
// (LINEAR and CUBICSPLINE), then `verify --against`, the validator (nothing added to what the
// dense file had) and three.js playing both files (node world transforms, skinned vertices,
// instances, morphed vertices) at the same times must agree within the tolerance.
const REDUCE_CASES = [
  { input: 'teapot_gltfpack.glb', spec: 'whole', kind: 'reduce: gltfpack (quantized)' },
  { input: 'skinned.glb', spec: 'skin_bone', kind: 'reduce: Blender skin, bone' },
  { input: 'instancing.glb', spec: 'instanced', kind: 'reduce: instancing (12)' },
  { input: 'morph.glb', spec: 'whole', kind: 'reduce: Blender shape keys' },
  { input: 'hierarchy.glb', spec: 'whole', kind: 'reduce: fixture (camera, matrix, animation)' },
  // Blender's own sampled export re-keyed as it is (no bake first): held channels at the
  // bones' rest values go, as gltfpack drops them.
  { input: 'rig_sampled.glb', spec: 'own', kind: 'reduce: Blender sampled rig (its own keys)', own: true },
  // Blender's 34-joint walk (make_rigs.sh), sampled at every frame, and gltfpack's and
  // glTF-Transform's outputs of it (issue #24): a deep skeleton's moving channels re-keyed.
  { input: 'walk24.glb', spec: 'own', kind: 'reduce: Blender deep rig, 24 fps', own: true },
  { input: 'walk60.glb', spec: 'own', kind: 'reduce: Blender deep rig, 60 fps', own: true },
  { input: 'walk24_gltfpack.glb', spec: 'own', kind: 'reduce: gltfpack of the deep rig', own: true },
  { input: 'walk24_gltf_transform.glb', spec: 'own', kind: 'reduce: gltf-transform copy of the deep rig', own: true },
  // The dense bake compressed by the tools themselves (EXT_meshopt_compression on the keys:
  // EXPONENTIAL translations, QUATERNION rotations), which reduce decodes; three.js decodes it
  // with its own meshopt decoder. 16-bit rotations take some of the default tolerance, so the
  // re-keying gets a coarser one.
  { input: 'teapot.glb', spec: 'whole', kind: 'reduce: gltfpack -cc keys (meshopt)', compress: 'gltfpack', tolerance: '3e-3' },
  { input: 'skinned.glb', spec: 'skin_bone', kind: 'reduce: gltf-transform meshopt keys', compress: 'gltf-transform', tolerance: '2e-3' },
];

/** The dense bake compressed by `tool`: gltfpack keeping every key and node (16-bit rotations,
 * 24-bit translations), or glTF-Transform's meshopt command. */
function compressed(dense, tool) {
  const out = dense.replace(/\.glb$/, `_${tool}.glb`);
  if (fs.existsSync(out)) return out;
  const exe = path.join(here, 'node_modules', '.bin', tool);
  const argv = tool === 'gltfpack'
    ? ['-i', dense, '-o', out, '-cc', '-af', '0', '-ar', '16', '-at', '24', '-kn', '-km']
    : ['meshopt', dense, out];
  const r = spawnSync(exe, argv, { encoding: 'utf8', timeout: 180_000 });
  if (r.status !== 0) throw new Error(`${tool}: ${firstLine(r.stderr || r.stdout)}`);
  return out;
}

/** `verify OUT --against INPUT` (with `extra`) into the row's cell; whether it says within. */
function verifiedAgainst(row, out, input, extra) {
  const v = run(['verify', out, '--against', input, '--json', ...extra]);
  try {
    const j = JSON.parse(v.stdout);
    row.cells.verify = `${exp(j.max_error)} (cert ${exp(j.certified_error)})/${exp(j.tolerance)}`;
    return v.status === 0 && j.outcome === 'within';
  } catch {
    row.cells.verify = `exit ${v.status}`;
    row.details.push(`verify --against: ${firstLine(v.stderr)}`);
    return false;
  }
}

async function reduceCase(c, interp) {
  const row = { kind: c.kind, input: c.input, spec: c.spec, interp, cells: {}, details: [], ok: false };
  const stem = `${path.basename(c.input).replace(/\.[^.]+$/, '')}_${c.spec}`;
  const dense = path.join(work, 'out', `${stem}_dense240.glb`);
  const out = path.join(work, 'out', `${stem}${c.compress ? `_${c.compress}` : ''}_reduced_${interp}.glb`);
  if (!c.own && !fs.existsSync(dense)) {
    const b = run(['bake', c.inPath, '--motion', c.specPath, '-o', dense, '--dense', '--fps', '240', '--quiet']);
    if (b.status !== 0) { row.details.push(`dense bake: ${firstLine(b.stderr)}`); row.cells.bake = `${b.status}`; return row; }
  }
  const input = c.own ? c.inPath : c.compress ? compressed(dense, c.compress) : dense;
  const given = c.tolerance ? ['--tolerance', c.tolerance] : [];
  const r = run(['reduce', input, '-o', out, '--interpolation', interp, '--json', ...given]);
  row.cells.bake = `${r.status}`;
  if (r.status !== 0) { row.details.push(`reduce: ${firstLine(r.stderr)}`); return row; }
  const rep = JSON.parse(r.stdout);
  const tol = rep.tolerance;
  const checks = [rep.within_tolerance === true];
  row.details.push('reduce: ' + rep.animations.map((a) => `\`${a.name}\` ${a.keys_before} -> ${a.keys_after} keys, ${a.bytes_before} -> ${a.bytes_after} bytes, certified ${exp(a.certified_error)}`).join('; '));
  checks.push(verifiedAgainst(row, out, input, given));
  try {
    const { added } = await validatorAdded(input, out);
    row.cells.validator = added.length ? added.map((x) => x.code).join(', ') : 'none';
    checks.push(added.length === 0);
  } catch (e) {
    row.cells.validator = 'crashed';
    checks.push(false);
  }
  try {
    const A = await loadGltf(input), B = await loadGltf(out);
    const clips = A.animations.map((a) => a.name);
    const worst = { corners: 0, morphed: 0, skinned: 0, instanced: 0 };
    const count = {};
    let samples = 0;
    for (const clip of clips) {
      const pa = player(A, clip), pb = player(B, clip);
      const end = pa.keys[pa.keys.length - 1];
      const times = [...Array.from({ length: SAMPLES }, (_, j) => (end * (j + 0.37)) / SAMPLES), ...pb.keys];
      const la = measurables(A.scene), lb = measurables(B.scene);
      for (const t of times) {
        pa.play(t); pb.play(t);
        const a = measure(la), b = measure(lb);
        for (const key of Object.keys(worst)) {
          count[key] = a[key].length;
          worst[key] = Math.max(worst[key], maxDistance(a[key], b[key]));
        }
      }
      samples += times.length;
    }
    const kinds = Object.keys(worst).filter((key) => count[key] > 0);
    const max = Math.max(...kinds.map((key) => worst[key]));
    row.cells.three = `${exp(max)}/${exp(tol)}`;
    row.cells.kinds = kinds.map((k) => `${k} ${exp(worst[k])}`).join(', ');
    row.details.push(`three.js: ${samples} times, both files played`);
    checks.push(max <= tol * SLACK);
  } catch (e) {
    row.cells.three = 'error';
    row.details.push(`three.js: ${String(e.message ?? e).split('\n')[0]}`);
    checks.push(false);
  }
  row.cells.preserve = 'n/a';
  row.ok = checks.every(Boolean);
  return row;
}

await runAll(REDUCE_CASES, reduceCase, 'reduce ');

// --- reduce --player blender: Blender itself plays the re-keyed file ----------------------------
// Blender's own sampled export of a box spinning twice a second (30 degrees between keys):
// Blender plays those keys by nlerp, 2.4 times the tolerance off their slerp, so `reduce --player
// blender` re-keys the rotation (with more keys than it had). Blender, importing the output with
// its own glTF importer (tests/interop/blender_play.py), must draw the box's corners within the
// tolerance of where three.js draws them playing the input by the glTF rules, at every frame and
// inside every segment of either file; Blender importing the input itself must not (else the
// case would test nothing).
async function blenderReduceCase(c, interp) {
  const row = { kind: c.kind, input: c.input, spec: c.spec, interp, cells: {}, details: [], ok: false };
  const out = path.join(work, 'out', 'spinner_reduced_blender.glb');
  const r = run(['reduce', c.inPath, '-o', out, '--player', 'blender', '--json']);
  row.cells.bake = `${r.status}`;
  if (r.status !== 0) { row.details.push(`reduce: ${firstLine(r.stderr)}`); return row; }
  const rep = JSON.parse(r.stdout);
  const tol = rep.tolerance;
  const checks = [rep.within_tolerance === true];
  row.details.push('reduce: ' + rep.animations.map((a) => `\`${a.name}\` ${a.keys_before} -> ${a.keys_after} keys, certified ${exp(a.certified_error)}; ${a.kept.join('; ')}`).join(' | '));
  checks.push(verifiedAgainst(row, out, c.inPath, ['--player', 'blender']));
  const A = await loadGltf(c.inPath), B = await loadGltf(out);
  const clip = A.animations[0].name;
  const pa = player(A, clip), pb = player(B, clip);
  const end = pa.keys[pa.keys.length - 1];
  const frames = Array.from({ length: Math.floor(end * 24 + 1e-9) + 1 }, (_, k) => k / 24);
  // nlerp meets slerp at a segment's ends and middle, and departs most near a fifth and four
  // fifths of the way: those of every segment of either file.
  const inside = (keys) => keys.slice(1).flatMap((t, i) => [0.21, 0.5, 0.79].map((u) => keys[i] + u * (t - keys[i])));
  const times = [...frames, ...inside(pa.keys), ...inside(pb.keys)];
  const la = measurables(A.scene);
  const reference = times.map((t) => { pa.play(t); return measure(la).corners; });
  const points = {};
  for (const it of la) points[it.name] = it.corners.map((p) => p.toArray());
  const manifest = [out, c.inPath].map((file) => ({ file, clip, times, points }));
  const manifestPath = path.join(work, 'out', 'blender_reduce_manifest.json');
  const played = path.join(work, 'out', 'blender_reduce_played.json');
  fs.writeFileSync(manifestPath, JSON.stringify(manifest));
  const b = spawnSync('blender', ['--background', '--factory-startup', '--python', path.join(root, 'tests/interop/blender_play.py'), '--', manifestPath, played], { encoding: 'utf8', maxBuffer: 1 << 28, timeout: 300_000 });
  if (b.status !== 0 || !fs.existsSync(played)) {
    row.details.push(`blender: exit ${b.status}: ${(b.stderr || '').slice(-500)}`);
    return row;
  }
  const [ofOutput, ofInput] = JSON.parse(fs.readFileSync(played, 'utf8')).map((res) =>
    Math.max(...times.map((_, k) => maxDistance(la.flatMap((it) => res.samples[k][it.name]), reference[k]))));
  row.cells.three = `${exp(ofOutput)}/${exp(tol)}`;
  row.cells.kinds = `Blender plays the input ${exp(ofInput)} off`;
  row.details.push(`Blender (its importer) against three.js playing the input: ${times.length} times (every frame, inside every segment): the output ${exp(ofOutput)}, the input itself ${exp(ofInput)}, tolerance ${exp(tol)}`);
  checks.push(ofOutput <= tol * SLACK, ofInput > tol);
  row.cells.preserve = 'n/a';
  row.ok = checks.every(Boolean);
  return row;
}
const BLENDER_REDUCE_CASES = [
  { input: 'spinner.glb', spec: 'own', kind: 'reduce --player blender: Blender spinner' },
];
if (!only || 'spinner.glb'.includes(only)) {
  for (const c of BLENDER_REDUCE_CASES) {
    c.inPath = path.join(work, c.input);
    let row;
    try {
      row = await blenderReduceCase(c, 'linear');
    } catch (e) {
      row = { kind: c.kind, input: c.input, spec: c.spec, interp: 'linear', cells: { bake: '?' }, details: [`harness: ${e.stack ?? e}`], ok: false };
    }
    rows.push(row);
    process.stderr.write(`  ${row.ok ? 'ok    ' : 'FAILED'} reduce --player blender ${c.input}\n`);
  }
}

const cols = [
  ['input kind', (r) => r.kind, 38],
  ['file', (r) => r.input, 24],
  ['spec', (r) => r.spec, 15],
  ['interp', (r) => r.interp, 7],
  ['bake', (r) => r.cells.bake, 16],
  ['verify err (certified)/tol', (r) => r.cells.verify ?? '-', 36],
  ['validator added', (r) => r.cells.validator ?? '-', 28],
  ['three.js err/tol', (r) => r.cells.three ?? '-', 18],
  ['three.js by kind', (r) => r.cells.kinds ?? '-', 36],
  ['preservation', (r) => r.cells.preserve ?? '-', 13],
  ['result', (r) => (r.ok ? 'ok' : 'FAILED'), 6],
];
const line = (vals) => vals.map((v, i) => String(v).padEnd(cols[i][2])).join(' ').trimEnd();
console.log('\n' + line(cols.map((c) => c[0])));
for (const r of rows) console.log(line(cols.map((c) => c[1](r))));
console.log('\nDetails:');
for (const r of rows) {
  if (!r.details.length) continue;
  console.log(`${r.ok ? 'ok    ' : 'FAILED'} ${r.input} ${r.spec} ${r.interp}`);
  for (const d of r.details) console.log(`    ${d}`);
}
const passed = rows.filter((r) => r.ok).length;
console.log(`\nrealworld: ${rows.length} cases in ${((Date.now() - t0) / 1000).toFixed(1)} s`);
console.log(`${passed} passed, ${rows.length - passed} failed`);
process.exit(rows.length - passed > 0 ? 1 : 0);
