//! Poses read off a scene: a spec pose written `{"node": NAME}` is the rest world transform of
//! that node of a glTF scene (an empty placed in Blender, say), or, for a motion with a
//! `target`, that transform in the frame of the target's parent, so that the pose is where the
//! target will be. The node's transform there must be rigid (scale 1 within 1e-6).

use std::cell::RefCell;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

use glam::{DMat4, DVec3};

use crate::math::pose::Pose;
use crate::scene::SceneGraph;

/// How far a node's scale may be from 1 for its transform to be a pose.
const SCALE_TOLERANCE: f64 = 1e-6;

/// Why a node cannot give a pose.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NodePoseError {
    /// Several nodes have the name.
    #[error("several nodes of {} are named `{name}`: {what} needs a name of its own", file.display())]
    Shared {
        /// The scene file.
        file: PathBuf,
        /// The name.
        name: String,
        /// What needs it: `a node pose`, `the target`.
        what: &'static str,
    },
    /// No node has the name.
    #[error("{} has no node named `{name}`; the named nodes are: {}", file.display(), names_list(names))]
    Missing {
        /// The scene file.
        file: PathBuf,
        /// The name.
        name: String,
        /// The names there are.
        names: Vec<String>,
    },
    /// The node's transform is not rigid in the frame the pose is in.
    #[error(
        "node `{name}` of {} has the scale [{}, {}, {}] in {frame}: a pose is rigid, so its \
         node's scale must be 1 (within {SCALE_TOLERANCE:e})",
        file.display(), scale.x, scale.y, scale.z
    )]
    Scaled {
        /// The scene file.
        file: PathBuf,
        /// The node.
        name: String,
        /// Its scale there.
        scale: DVec3,
        /// The frame: `the scene`, or that of the target's parent.
        frame: String,
    },
    /// A node pose read where there is no scene.
    #[error(
        "`{name}`: {NEEDS_SCENE}: bake and verify read it from their glTF input, frames, \
         trajectory, preview and plot from --scene FILE"
    )]
    NoScene {
        /// The node.
        name: String,
    },
}

fn names_list(names: &[String]) -> String {
    if names.is_empty() {
        "(none)".to_string()
    } else {
        names
            .iter()
            .map(|n| format!("`{n}`"))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// The rest world transforms of a scene's named nodes, and each one's parent's.
#[derive(Clone, Debug)]
pub struct NodePoses {
    file: PathBuf,
    names: Vec<String>,
    /// Name -> (world at rest, parent's world at rest), or `None` when several nodes share it.
    nodes: HashMap<String, Option<(DMat4, DMat4)>>,
}

impl NodePoses {
    /// The named nodes of `graph` (read from `file`, which errors name), their rest
    /// transforms taken at full precision from the glTF JSON's `nodes` (`json_nodes`; the
    /// graph's own are f32), where they are numbers.
    pub fn new(graph: &SceneGraph, json_nodes: &[serde_json::Value], file: &Path) -> NodePoses {
        let locals: Vec<DMat4> = graph
            .nodes
            .iter()
            .enumerate()
            .map(|(i, n)| {
                json_nodes
                    .get(i)
                    .and_then(local_f64)
                    .unwrap_or(n.local.matrix())
            })
            .collect();
        let worlds = graph.worlds(&locals, DMat4::IDENTITY);
        let mut nodes: HashMap<String, Option<(DMat4, DMat4)>> = HashMap::new();
        let mut names = Vec::new();
        for (i, n) in graph.nodes.iter().enumerate() {
            let Some(name) = &n.name else { continue };
            let parent = n.parent.map_or(DMat4::IDENTITY, |p| worlds[p]);
            match nodes.get_mut(name) {
                Some(slot) => *slot = None,
                None => {
                    names.push(name.clone());
                    nodes.insert(name.clone(), Some((worlds[i], parent)));
                }
            }
        }
        NodePoses {
            file: file.to_path_buf(),
            names,
            nodes,
        }
    }

    fn lookup(&self, name: &str, what: &'static str) -> Result<(DMat4, DMat4), NodePoseError> {
        match self.nodes.get(name) {
            Some(Some(m)) => Ok(*m),
            Some(None) => Err(NodePoseError::Shared {
                file: self.file.clone(),
                name: name.to_string(),
                what,
            }),
            None => Err(NodePoseError::Missing {
                file: self.file.clone(),
                name: name.to_string(),
                names: self.names.clone(),
            }),
        }
    }

    /// The pose of node `name`: its world transform at rest, or with a `target`, that in the
    /// frame of the target's parent.
    pub fn pose(&self, name: &str, target: Option<&str>) -> Result<Pose, NodePoseError> {
        let (world, _) = self.lookup(name, "a node pose")?;
        let (m, frame) = match target {
            None => (world, "the scene".to_string()),
            Some(t) => {
                let (_, parent) = self.lookup(t, "the target")?;
                (
                    parent.inverse() * world,
                    format!("the frame of the parent of the target `{t}`"),
                )
            }
        };
        let (s, r, t) = m.to_scale_rotation_translation();
        let rigid = DMat4::from_rotation_translation(r, t);
        let off = (m - rigid)
            .to_cols_array()
            .iter()
            .fold(0.0f64, |a, x| a.max(x.abs()));
        if (s - DVec3::ONE).abs().max_element() > SCALE_TOLERANCE || off > SCALE_TOLERANCE * 10.0 {
            return Err(NodePoseError::Scaled {
                file: self.file.clone(),
                name: name.to_string(),
                scale: s,
                frame,
            });
        }
        Ok(Pose::new(r.normalize(), t))
    }
}

/// A node's local transform from its JSON at full precision: `matrix`, or `translation`,
/// `rotation` and `scale`; `None` where a field is not the numbers glTF says.
fn local_f64(node: &serde_json::Value) -> Option<DMat4> {
    let nums = |k: &str, n: usize| -> Option<Option<Vec<f64>>> {
        match node.get(k) {
            None => Some(None),
            Some(v) => {
                let a: Option<Vec<f64>> = v
                    .as_array()?
                    .iter()
                    .map(serde_json::Value::as_f64)
                    .collect();
                a.filter(|a| a.len() == n).map(Some)
            }
        }
    };
    if let Some(m) = nums("matrix", 16)? {
        return Some(DMat4::from_cols_slice(&m));
    }
    let t = nums("translation", 3)?.map_or(DVec3::ZERO, |v| DVec3::from_slice(&v));
    let r = nums("rotation", 4)?.map_or(glam::DQuat::IDENTITY, |v| {
        glam::DQuat::from_xyzw(v[0], v[1], v[2], v[3]).normalize()
    });
    let s = nums("scale", 3)?.map_or(DVec3::ONE, |v| DVec3::from_slice(&v));
    Some(DMat4::from_scale_rotation_translation(s, r, t))
}

thread_local! {
    /// The scene that node poses are read from while a spec is parsed.
    static SCENE: RefCell<Option<NodePoses>> = const { RefCell::new(None) };
}

/// Runs `f` with `scene` as the scene node poses are read from (the one before restored after,
/// on unwinding too).
pub(super) fn with_scene<T>(scene: Option<&NodePoses>, f: impl FnOnce() -> T) -> T {
    struct Restore(Option<NodePoses>);
    impl Drop for Restore {
        fn drop(&mut self) {
            let before = self.0.take();
            SCENE.with(|s| *s.borrow_mut() = before);
        }
    }
    let _restore = Restore(SCENE.with(|s| s.replace(scene.cloned())));
    f()
}

/// Checks that a motion's `target` names one node of the current scene (where there is one).
pub(super) fn check_target(target: &str) -> Result<(), NodePoseError> {
    SCENE.with(|s| match s.borrow().as_ref() {
        Some(scene) => scene.lookup(target, "the target").map(|_| ()),
        None => Ok(()),
    })
}

/// What a node pose says where there is no scene to read it from.
pub const NEEDS_SCENE: &str = "a pose written as a node is read off a glTF scene";

/// The pose of node `name` in the current scene (for a motion with `target`).
pub(super) fn resolve(name: &str, target: Option<&str>) -> Result<Pose, NodePoseError> {
    SCENE.with(|s| match s.borrow().as_ref() {
        Some(scene) => scene.pose(name, target),
        None => Err(NodePoseError::NoScene {
            name: name.to_string(),
        }),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Bound, Local, Node};
    use glam::DQuat;

    fn node(name: &str, children: Vec<usize>, t: DVec3, r: DQuat, s: DVec3) -> Node {
        Node {
            name: Some(name.to_string()),
            parent: None,
            children,
            local: Local::Trs { t, r, s },
            mesh_box: None,
            skinned_mesh: false,
            skeleton_root: None,
            bound: Bound::default(),
        }
    }

    /// `Rig` (scale 2, turned) holds the target `Box` and the empty `Key`; `Twin` twice.
    fn graph() -> SceneGraph {
        let turn = DQuat::from_rotation_z(0.5);
        let nodes = vec![
            node(
                "Rig",
                vec![1, 2],
                DVec3::new(1.0, 0.0, 0.0),
                turn,
                DVec3::splat(2.0),
            ),
            node("Box", vec![], DVec3::ZERO, DQuat::IDENTITY, DVec3::ONE),
            node(
                "Key",
                vec![],
                DVec3::new(0.0, 1.0, 0.0),
                DQuat::from_rotation_x(0.3),
                DVec3::ONE,
            ),
            node("Twin", vec![], DVec3::ZERO, DQuat::IDENTITY, DVec3::ONE),
            node("Twin", vec![], DVec3::ONE, DQuat::IDENTITY, DVec3::ONE),
        ];
        SceneGraph::new(nodes, Some(0), vec![vec![0, 3, 4]]).unwrap()
    }

    #[test]
    fn under_a_scaled_parent_a_pose_is_rigid_in_the_targets_parent_frame_only() {
        let np = NodePoses::new(&graph(), &[], Path::new("scene.glb"));
        // In the world, Key carries Rig's scale: refused, naming it.
        let e = np.pose("Key", None).unwrap_err().to_string();
        assert!(e.contains("`Key`") && e.contains("scale [2"), "{e}");
        // In the frame of Box's parent (Rig), Key is its own local transform.
        let p = np.pose("Key", Some("Box")).unwrap();
        assert!((p.translation - DVec3::new(0.0, 1.0, 0.0)).length() < 1e-12);
        assert!(p.rotation.dot(DQuat::from_rotation_x(0.3)).abs() > 1.0 - 1e-15);
    }

    #[test]
    fn shared_and_missing_names_are_refused() {
        let np = NodePoses::new(&graph(), &[], Path::new("scene.glb"));
        let twin = np.pose("Twin", None).unwrap_err();
        assert!(matches!(twin, NodePoseError::Shared { .. }), "{twin}");
        let e = np.pose("Nope", None).unwrap_err().to_string();
        assert!(e.contains("`Rig`, `Box`, `Key`, `Twin`"), "{e}");
    }
}
