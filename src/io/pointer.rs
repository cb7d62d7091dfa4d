//! `KHR_animation_pointer` channels: a channel whose target is `{"path": "pointer",
//! "extensions": {"KHR_animation_pointer": {"pointer": "/materials/0/..."}}}` animates any
//! property a JSON pointer names (a material's colour, a light's intensity, a camera's field of
//! view), with no node.
//!
//! ratmotion keeps such channels as they are: their samplers and accessors pass through every
//! command untouched. The gltf crate reads node channels only (it requires `target.node`), so
//! the loader puts each animation's pointer channels after its node channels (the order of an
//! animation's channels means nothing in glTF), and the gltf crate is shown the document
//! without them: channel `c` of [`super::AnimationInfo::channels`] is then channel `c` of the
//! JSON, and the pointer channels follow in [`super::AnimationInfo::pointers`].
//!
//! A pointer that moves geometry (a node's translation, rotation, scale, matrix or weights, a
//! mesh's weights) would move vertices the bound does not see; the loader refuses it
//! ([`moves_geometry`]).

use serde_json::{Map, Value};

use super::SamplerInterpolation;

/// The extension's name.
pub const EXTENSION: &str = "KHR_animation_pointer";

/// One `KHR_animation_pointer` channel, as declared.
#[derive(Clone, Debug, PartialEq)]
pub struct PointerChannel {
    /// Its index among the animation's channels in the document.
    pub channel: usize,
    /// The JSON pointer it animates.
    pub pointer: String,
    /// Its sampler's index in the animation.
    pub sampler: usize,
    /// The sampler's interpolation.
    pub interpolation: SamplerInterpolation,
    /// The sampler's input accessor (times).
    pub input: usize,
    /// The sampler's output accessor (values).
    pub output: usize,
}

/// Whether a channel's target is a pointer (`"path": "pointer"`).
pub(crate) fn is_pointer(channel: &Value) -> bool {
    channel.pointer("/target/path").and_then(Value::as_str) == Some("pointer")
}

/// The JSON pointer of a pointer channel, where it is a string.
pub(crate) fn pointer_of(channel: &Value) -> Option<&str> {
    channel
        .pointer("/target/extensions/KHR_animation_pointer/pointer")
        .and_then(Value::as_str)
}

/// Whether a pointer animates something that moves vertices: a node's transform or weights,
/// or a mesh's weights.
pub fn moves_geometry(pointer: &str) -> bool {
    let parts: Vec<&str> = pointer.split('/').collect();
    match parts.as_slice() {
        ["", "nodes", _, p] => matches!(
            *p,
            "translation" | "rotation" | "scale" | "matrix" | "weights"
        ),
        ["", "meshes", _, "weights"] => true,
        _ => false,
    }
}

/// Moves each animation's pointer channels after its node channels, keeping the order within
/// each kind (the document's meaning is unchanged: channel order means nothing in glTF).
/// Returns, per animation, the index each channel had as written, in the new order (empty
/// where nothing moved).
pub(crate) fn pointer_channels_last(root: &mut Map<String, Value>) -> Vec<Vec<usize>> {
    let Some(Value::Array(animations)) = root.get_mut("animations") else {
        return Vec::new();
    };
    let mut order = Vec::with_capacity(animations.len());
    for animation in animations {
        let moved = match animation.get_mut("channels") {
            Some(Value::Array(channels)) if channels.iter().any(is_pointer) => {
                let taken: Vec<(usize, Value)> =
                    std::mem::take(channels).into_iter().enumerate().collect();
                let (pointers, nodes): (Vec<_>, Vec<_>) =
                    taken.into_iter().partition(|(_, c)| is_pointer(c));
                let mut was = Vec::with_capacity(pointers.len() + nodes.len());
                for (i, c) in nodes.into_iter().chain(pointers) {
                    was.push(i);
                    channels.push(c);
                }
                was
            }
            _ => Vec::new(),
        };
        order.push(moved);
    }
    order
}

/// The document as the gltf crate is shown it: without pointer channels (a copy only where
/// there are some).
pub(crate) fn without_pointers(
    json: &Map<String, Value>,
) -> std::borrow::Cow<'_, Map<String, Value>> {
    let any = json
        .get("animations")
        .and_then(Value::as_array)
        .is_some_and(|l| {
            l.iter().any(|a| {
                a.get("channels")
                    .and_then(Value::as_array)
                    .is_some_and(|c| c.iter().any(is_pointer))
            })
        });
    if !any {
        return std::borrow::Cow::Borrowed(json);
    }
    let mut copy = json.clone();
    if let Some(Value::Array(animations)) = copy.get_mut("animations") {
        for a in animations {
            if let Some(Value::Array(channels)) = a.get_mut("channels") {
                channels.retain(|c| !is_pointer(c));
            }
        }
    }
    std::borrow::Cow::Owned(copy)
}

/// The pointer channels of animation `animation` of the document, in order, and whether they
/// all follow its node channels (as the loader puts them).
pub(crate) fn pointer_channels(animation: &Value) -> (Vec<PointerChannel>, bool) {
    let channels = animation.get("channels").and_then(Value::as_array);
    let samplers = animation.get("samplers").and_then(Value::as_array);
    let index = |v: Option<&Value>| {
        v.and_then(Value::as_u64)
            .and_then(|x| usize::try_from(x).ok())
    };
    let mut out = Vec::new();
    let mut ordered = true;
    let mut seen_pointer = false;
    for (c, ch) in channels.into_iter().flatten().enumerate() {
        if !is_pointer(ch) {
            ordered &= !seen_pointer;
            continue;
        }
        seen_pointer = true;
        let sampler = index(ch.get("sampler"));
        let s = sampler.and_then(|i| samplers?.get(i));
        let interpolation = match s
            .and_then(|s| s.get("interpolation"))
            .and_then(Value::as_str)
        {
            Some("STEP") => SamplerInterpolation::Step,
            Some("CUBICSPLINE") => SamplerInterpolation::CubicSpline,
            _ => SamplerInterpolation::Linear,
        };
        if let (Some(sampler), Some(input), Some(output)) = (
            sampler,
            index(s.and_then(|s| s.get("input"))),
            index(s.and_then(|s| s.get("output"))),
        ) {
            out.push(PointerChannel {
                channel: c,
                pointer: pointer_of(ch).unwrap_or_default().to_string(),
                sampler,
                interpolation,
                input,
                output,
            });
        }
    }
    (out, ordered)
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn node_transforms_and_weights_move_geometry_materials_do_not() {
        for p in [
            "/nodes/3/translation",
            "/nodes/0/rotation",
            "/nodes/1/weights",
            "/meshes/2/weights",
        ] {
            assert!(moves_geometry(p), "{p}");
        }
        for p in [
            "/materials/0/pbrMetallicRoughness/baseColorFactor",
            "/nodes/0/extensions/KHR_node_visibility/visible",
            "/cameras/0/perspective/yfov",
            "/extensions/KHR_lights_punctual/lights/0/intensity",
        ] {
            assert!(!moves_geometry(p), "{p}");
        }
    }

    #[test]
    fn pointer_channels_go_last_in_their_order_and_the_gltf_crate_sees_none() {
        let ptr = |p: &str| json!({"sampler": 0, "target": {"path": "pointer", "extensions": {"KHR_animation_pointer": {"pointer": p}}}});
        let node = |n: u64| json!({"sampler": 0, "target": {"node": n, "path": "translation"}});
        let mut root = json!({"animations": [{"channels": [ptr("/a"), node(0), ptr("/b"), node(1)], "samplers": [{"input": 0, "output": 1}]}]});
        let map = root.as_object_mut().unwrap();
        assert!(!pointer_channels(&map["animations"][0]).1);
        let was = pointer_channels_last(map);
        assert_eq!(was, [vec![1, 3, 0, 2]]);
        let channels = map["animations"][0]["channels"].as_array().unwrap();
        let order: Vec<String> = channels
            .iter()
            .map(|c| pointer_of(c).map_or_else(|| c["target"]["node"].to_string(), str::to_string))
            .collect();
        assert_eq!(order, ["0", "1", "/a", "/b"]);
        let (list, ordered) = pointer_channels(&map["animations"][0]);
        assert!(ordered);
        assert_eq!(list.iter().map(|p| p.channel).collect::<Vec<_>>(), [2, 3]);
        let shown = without_pointers(map);
        assert_eq!(
            shown["animations"][0]["channels"].as_array().unwrap().len(),
            2
        );
    }
}
