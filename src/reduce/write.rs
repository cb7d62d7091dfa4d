//! Writing re-keyed channels: their accessors, packed into one buffer view per re-keying,
//! each key-times accessor written once (channels whose keys fall at the same f32 times share
//! it, with each other and with the input's own accessors that stay), then each channel
//! pointed at its new sampler and the samplers that nothing uses any more dropped.

use std::collections::HashMap;

use serde_json::{json, Value};

use super::channels::idx;
use super::SamplerCounts;
use crate::bake::{rotation_values, translation_values, Interpolation, Rotations, StoredKey};
use crate::io::{min_max, Document, GltfView};

/// New keys to write.
#[derive(Clone, Debug, PartialEq)]
pub(super) enum Data {
    /// A LINEAR sampler for channel `channel`: `values` (`kind` wide) at `times`.
    Linear {
        channel: usize,
        times: Vec<f64>,
        values: Vec<f64>,
        kind: &'static str,
    },
    /// No channel: channel `channel` goes, the node resting at its own value; `rest` is two
    /// keys of that value at the channel's ends (`times`, `values`, `kind`, as for
    /// [`Data::Linear`]), written in its place where the animation needs it (its first or last
    /// time, or a channel at all).
    Dropped {
        channel: usize,
        rest: (Vec<f64>, Vec<f64>, &'static str),
    },
    /// Placed keys for the translation and rotation channels given, on one times accessor
    /// (`times`, an accessor of the input that holds the keys' times, or a new one), the
    /// rotations stored as `rotations`, played by `interpolation`.
    Placed {
        keys: Vec<StoredKey>,
        times: Option<usize>,
        translation: Option<usize>,
        rotation: Option<usize>,
        rotations: Rotations,
        interpolation: Interpolation,
    },
}

/// What becomes of a channel.
pub(super) enum Sampler {
    /// It plays this sampler.
    To(Value),
    /// It goes; where it cannot, it plays this one (two keys of the node's own value).
    Goes(Value),
}

fn f32s(v: &[f64]) -> Vec<f32> {
    #[allow(clippy::cast_possible_truncation)]
    v.iter().map(|&x| x as f32).collect()
}

/// The bits of f32 key times: equal keys, equal bits.
fn times_key(times: &[f32]) -> Vec<u32> {
    times.iter().map(|t| t.to_bits()).collect()
}

/// The accessors of a re-keying, their bytes gathered into one buffer view.
pub(super) struct Writer {
    view: usize,
    bytes: Vec<u8>,
    /// Times accessors by their f32 times: the input's (as they stay, where channels still
    /// read them) and the ones written.
    times: HashMap<Vec<u32>, usize>,
}

impl Writer {
    /// A writer into `doc`, reusing the key-times accessors of `view`'s channels where new
    /// keys fall at the same times.
    pub(super) fn new(doc: &mut Document, view: &GltfView) -> Writer {
        let mut times = HashMap::new();
        for (a, anim) in view.animations.iter().enumerate() {
            for (c, info) in anim.channels.iter().enumerate() {
                if let Ok(data) = view.channel_data(&doc.bin, a, c) {
                    times
                        .entry(times_key(&f32s(&data.times)))
                        .or_insert(info.input);
                }
            }
        }
        let at = doc.bin.len().next_multiple_of(4);
        let v = doc.push(
            "bufferViews",
            json!({"buffer": 0, "byteOffset": at, "byteLength": 0}),
        );
        Writer {
            view: v,
            bytes: Vec::new(),
            times,
        }
    }

    fn push(&mut self, doc: &mut Document, data: &[u8], mut accessor: Value) -> usize {
        while !self.bytes.len().is_multiple_of(4) {
            self.bytes.push(0);
        }
        accessor["bufferView"] = json!(self.view);
        accessor["byteOffset"] = json!(self.bytes.len());
        self.bytes.extend_from_slice(data);
        doc.push("accessors", accessor)
    }

    /// A key-times accessor (with its `min` and `max`), or the one that holds these times.
    pub(super) fn times(&mut self, doc: &mut Document, times: &[f64]) -> usize {
        let t = f32s(times);
        if let Some(&a) = self.times.get(&times_key(&t)) {
            return a;
        }
        let (min, max) = min_max(&t, 1);
        let acc = json!({"componentType": 5126, "count": t.len(), "type": "SCALAR",
                         "min": min, "max": max});
        let a = self.push(doc, bytemuck::cast_slice(&t), acc);
        self.times.insert(times_key(&t), a);
        a
    }

    /// An accessor of `f32` values of type `kind`.
    pub(super) fn floats(&mut self, doc: &mut Document, values: &[f32], kind: &str) -> usize {
        let width = if kind == "VEC4" { 4 } else { 3 };
        let acc = json!({"componentType": 5126, "count": values.len() / width, "type": kind});
        self.push(doc, bytemuck::cast_slice(values), acc)
    }

    /// An accessor of normalized signed 16-bit VEC4 values (each `round(x * 32767)`).
    pub(super) fn shorts(&mut self, doc: &mut Document, values: &[f64]) -> usize {
        #[allow(clippy::cast_possible_truncation)]
        let ints: Vec<i16> = values
            .iter()
            .map(|&x| (x * 32767.0).round().clamp(-32767.0, 32767.0) as i16)
            .collect();
        let acc = json!({"componentType": 5122, "normalized": true, "count": ints.len() / 4,
                         "type": "VEC4"});
        self.push(doc, bytemuck::cast_slice(&ints), acc)
    }

    /// Puts the gathered bytes in the buffer, as the writer's view.
    pub(super) fn finish(self, doc: &mut Document) {
        while !doc.bin.len().is_multiple_of(4) {
            doc.bin.push(0);
        }
        let at = doc.bin.len();
        doc.bin.extend_from_slice(&self.bytes);
        let view = &mut doc.array_mut("bufferViews")[self.view];
        view["byteOffset"] = json!(at);
        view["byteLength"] = json!(self.bytes.len());
    }

    /// A LINEAR sampler of `values` (`kind` wide) at `times`.
    fn linear(&mut self, doc: &mut Document, times: &[f64], values: &[f64], kind: &str) -> Value {
        let input = self.times(doc, times);
        let output = self.floats(doc, &f32s(values), kind);
        json!({"input": input, "output": output, "interpolation": "LINEAR"})
    }

    /// Writes `data`'s accessors; returns each channel's new sampler (channel index, sampler).
    pub(super) fn write(&mut self, doc: &mut Document, data: Data) -> Vec<(usize, Sampler)> {
        match data {
            Data::Dropped {
                channel,
                rest: (times, values, kind),
            } => vec![(
                channel,
                Sampler::Goes(self.linear(doc, &times, &values, kind)),
            )],
            Data::Linear {
                channel,
                times,
                values,
                kind,
            } => vec![(
                channel,
                Sampler::To(self.linear(doc, &times, &values, kind)),
            )],
            Data::Placed {
                keys,
                times,
                translation,
                rotation,
                rotations,
                interpolation,
            } => {
                let interp = match interpolation {
                    Interpolation::Linear => "LINEAR",
                    Interpolation::Cubic => "CUBICSPLINE",
                };
                let input = times.unwrap_or_else(|| {
                    let t: Vec<f64> = keys.iter().map(|k| k.time).collect();
                    self.times(doc, &t)
                });
                let mut out = Vec::new();
                let sampler = |o| json!({"input": input, "output": o, "interpolation": interp});
                if let Some(c) = translation {
                    let o = self.floats(doc, &translation_values(&keys, interpolation), "VEC3");
                    out.push((c, Sampler::To(sampler(o))));
                }
                if let Some(c) = rotation {
                    let o = if rotations == Rotations::Short {
                        let v: Vec<f64> = rotation_values(&keys, interpolation)
                            .into_iter()
                            .map(f64::from)
                            .collect();
                        self.shorts(doc, &v)
                    } else {
                        self.floats(doc, &rotation_values(&keys, interpolation), "VEC4")
                    };
                    out.push((c, Sampler::To(sampler(o))));
                }
                out
            }
        }
    }
}

/// The first and last time of a sampler's input (its accessor's `min` and `max`, which the
/// specification requires).
fn input_range(doc: &Document, sampler: &Value) -> Option<(f64, f64)> {
    let acc = idx(&sampler["input"]).and_then(|i| doc.array("accessors").get(i))?;
    Some((acc["min"][0].as_f64()?, acc["max"][0].as_f64()?))
}

/// Which of the channels that may go (`goes`, with their two-key stand-ins) must stay as
/// those, so that the animation keeps a channel and its first and last time (a player such
/// as three.js takes an animation's duration from its channels): `stay` is what the other
/// channels will play. Without every range known, all of them stay.
pub(super) fn must_stay(doc: &Document, stay: &[Value], goes: &[(usize, Value)]) -> Vec<usize> {
    let ranges: Option<Vec<(f64, f64)>> = stay.iter().map(|s| input_range(doc, s)).collect();
    let going: Option<Vec<(f64, f64)>> = goes.iter().map(|g| input_range(doc, &g.1)).collect();
    let (Some(ranges), Some(going)) = (ranges, going) else {
        return goes.iter().map(|g| g.0).collect();
    };
    let all = ranges.iter().chain(&going);
    let lo = all.clone().map(|r| r.0).fold(f64::INFINITY, f64::min);
    let hi = all.map(|r| r.1).fold(f64::NEG_INFINITY, f64::max);
    let mut kept = Vec::new();
    let reaches = |r: &(f64, f64), end: bool| if end { r.1 >= hi } else { r.0 <= lo };
    let open = |end: bool| !ranges.iter().any(|r| reaches(r, end));
    if open(false) && open(true) {
        // One channel for both ends where one reaches them.
        kept.extend(
            (0..going.len()).find(|&k| reaches(&going[k], false) && reaches(&going[k], true)),
        );
    }
    for end in [false, true] {
        let covered = ranges.iter().any(|r| reaches(r, end))
            || kept.iter().any(|&k: &usize| reaches(&going[k], end));
        if !covered && let Some(k) = (0..going.len()).find(|&k| reaches(&going[k], end)) {
            kept.push(k);
        }
    }
    if ranges.is_empty() && kept.is_empty() && !goes.is_empty() {
        kept.push(0);
    }
    kept.into_iter().map(|k| goes[k].0).collect()
}

/// Points the re-keyed channels of animation `a` at their new samplers and removes those that
/// go, but for those [`must_stay`] names, which play their two keys; returns the old samplers'
/// indices and how many channels went.
pub(super) fn point_channels(
    doc: &mut Document,
    a: usize,
    new_samplers: Vec<(usize, Sampler)>,
) -> (Vec<usize>, usize) {
    let anim = &doc.array("animations")[a];
    let samplers = anim["samplers"].as_array().cloned().unwrap_or_default();
    let channels = anim["channels"].as_array().cloned().unwrap_or_default();
    let mut to: Vec<Option<Value>> = vec![None; channels.len()];
    let mut goes: Vec<(usize, Value)> = Vec::new();
    for (c, s) in new_samplers {
        match s {
            Sampler::To(v) => to[c] = Some(v),
            Sampler::Goes(v) => goes.push((c, v)),
        }
    }
    let stay: Vec<Value> = (0..channels.len())
        .filter(|&c| !goes.iter().any(|g| g.0 == c))
        .filter_map(|c| {
            to[c]
                .clone()
                .or_else(|| idx(&channels[c]["sampler"]).and_then(|s| samplers.get(s).cloned()))
        })
        .collect();
    for c in must_stay(doc, &stay, &goes) {
        let k = goes
            .iter()
            .position(|g| g.0 == c)
            .expect("a channel that may go");
        to[c] = Some(goes.remove(k).1);
    }
    let mut dropped = Vec::new();
    let anims = doc.array_mut("animations");
    let anim = anims[a].as_object_mut().expect("an animation object");
    let mut next = samplers.len();
    for (c, sampler) in to.into_iter().enumerate() {
        let Some(sampler) = sampler else { continue };
        dropped.extend(idx(&anim["channels"][c]["sampler"]));
        anim["channels"][c]["sampler"] = json!(next);
        next += 1;
        anim.get_mut("samplers")
            .and_then(Value::as_array_mut)
            .expect("samplers")
            .push(sampler);
    }
    let mut going: Vec<usize> = goes.iter().map(|g| g.0).collect();
    for &c in &going {
        dropped.extend(idx(&anim["channels"][c]["sampler"]));
    }
    going.sort_unstable();
    if let Some(cs) = anim.get_mut("channels").and_then(Value::as_array_mut) {
        for &c in going.iter().rev() {
            cs.remove(c);
        }
    }
    (dropped, going.len())
}

/// Animation `a`'s samplers that its channels read, by what became of them: those from
/// index `old` on are new (written by interpolation), the others kept.
pub(super) fn sampler_counts(doc: &Document, a: usize, old: usize) -> SamplerCounts {
    let anim = &doc.array("animations")[a];
    let samplers = anim["samplers"].as_array().cloned().unwrap_or_default();
    let used: std::collections::BTreeSet<usize> = anim["channels"]
        .as_array()
        .into_iter()
        .flatten()
        .filter_map(|c| idx(&c["sampler"]))
        .collect();
    let mut counts = SamplerCounts::default();
    for s in used {
        match (s >= old, samplers.get(s).map(|x| &x["interpolation"])) {
            (false, _) => counts.kept += 1,
            (true, Some(i)) if i == "CUBICSPLINE" => counts.cubicspline += 1,
            (true, _) => counts.linear += 1,
        }
    }
    counts
}

/// Keys over all channels and bytes of sampler data of animation `a` in `doc`.
pub(super) fn sampler_totals(doc: &Document, a: usize) -> (usize, usize) {
    let anim = &doc.array("animations")[a];
    let accessors = doc.array("accessors");
    let size = |i: &Value| -> (usize, usize) {
        let Some(acc) = idx(i).and_then(|i| accessors.get(i)) else {
            return (0, 0);
        };
        let count = idx(&acc["count"]).unwrap_or(0);
        let width = match acc["type"].as_str() {
            Some("SCALAR") => 1,
            Some("VEC2") => 2,
            Some("VEC3") => 3,
            Some("VEC4") | Some("MAT2") => 4,
            Some("MAT3") => 9,
            _ => 16,
        };
        let comp = match acc["componentType"].as_u64() {
            Some(5120 | 5121) => 1,
            Some(5122 | 5123) => 2,
            _ => 4,
        };
        (count, count * width * comp)
    };
    let samplers = anim["samplers"].as_array().cloned().unwrap_or_default();
    let mut keys = 0;
    for ch in anim["channels"].as_array().cloned().unwrap_or_default() {
        if let Some(s) = idx(&ch["sampler"]).and_then(|s| samplers.get(s)) {
            keys += size(&s["input"]).0;
        }
    }
    let mut bytes = 0;
    let mut seen = std::collections::BTreeSet::new();
    for s in &samplers {
        for k in ["input", "output"] {
            if seen.insert(idx(&s[k])) {
                bytes += size(&s[k]).1;
            }
        }
    }
    (keys, bytes)
}

/// Removes the samplers no channel uses any more and renumbers the channels' references.
pub(super) fn drop_samplers(doc: &mut Document, dropped: &[(usize, Vec<usize>)]) {
    for (a, list) in dropped {
        let anims = doc.array_mut("animations");
        let Some(anim) = anims.get_mut(*a).and_then(Value::as_object_mut) else {
            continue;
        };
        let used: std::collections::BTreeSet<usize> = anim
            .get("channels")
            .and_then(Value::as_array)
            .map(|cs| cs.iter().filter_map(|c| idx(&c["sampler"])).collect())
            .unwrap_or_default();
        let samplers = anim
            .get("samplers")
            .and_then(Value::as_array)
            .cloned()
            .unwrap_or_default();
        let mut map = vec![usize::MAX; samplers.len()];
        let mut kept = Vec::new();
        for (i, s) in samplers.into_iter().enumerate() {
            if list.contains(&i) && !used.contains(&i) {
                continue;
            }
            map[i] = kept.len();
            kept.push(s);
        }
        anim.insert("samplers".into(), Value::Array(kept));
        if let Some(cs) = anim.get_mut("channels").and_then(Value::as_array_mut) {
            for c in cs {
                if let Some(s) = idx(&c["sampler"]) {
                    c["sampler"] = json!(map[s]);
                }
            }
        }
    }
}

/// Keys over each node's channels (every path) of animation `a` in `doc`.
pub(super) fn keys_by_node(doc: &Document, a: usize) -> std::collections::BTreeMap<usize, usize> {
    let anim = &doc.array("animations")[a];
    let accessors = doc.array("accessors");
    let mut out = std::collections::BTreeMap::new();
    for ch in anim["channels"].as_array().into_iter().flatten() {
        let (Some(node), Some(s)) = (
            idx(&ch["target"]["node"]),
            idx(&ch["sampler"]).and_then(|s| anim["samplers"].get(s)),
        ) else {
            continue;
        };
        let keys = idx(&s["input"])
            .and_then(|i| accessors.get(i))
            .and_then(|x| idx(&x["count"]))
            .unwrap_or(0);
        *out.entry(node).or_insert(0) += keys;
    }
    out
}
