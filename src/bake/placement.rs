//! Where each motion goes in a document, and the points at which its error is measured:
//! shared by the bake and by `verify`.
//!
//! - [`Place::NewRoot`]: a new root node wraps the default scene's roots.
//! - [`Place::Named`]: that node's translation and rotation, in its parent's frame; its scale
//!   is kept.
//! - [`Place::Node`]: the same, for a node given by index (the root an OBJ's objects hang
//!   from).

use glam::{DMat4, DVec3, DVec4};

use crate::math::bernstein;
use crate::motion::{control_matrices, Motion};
use crate::scene::{decompose, max_stretch, Aabb, Bound, Local, SceneGraph};

/// Where a motion goes.
///
/// # Examples
///
/// An OBJ's objects hang from one root node: placed there by index, the motion drives that
/// node instead of a new root.
///
/// ```
/// use ratmotion::*;
///
/// let dir = env!("CARGO_MANIFEST_DIR");
/// let spec = SpecFile::load(format!("{dir}/fixtures/paper/fig5.json").as_ref())?;
/// let teapot = load(format!("{dir}/fixtures/teapot.obj").as_ref())?;
/// let graph = teapot.view.scene_graph(&teapot.document.bin)?;
/// let Source::Obj { root } = teapot.source else { unreachable!() };
/// let motion = &spec.motions[0].motion;
/// let placements = [Placement { place: Place::Node(root), motion, name: None }];
/// let opts = BakeOptions::default();
/// let (doc, report) = bake(teapot.document, &graph, &placements, "fig5", &opts, &mut |_| {})?;
/// assert_eq!(report.channels[0].node, root);
/// assert_eq!(doc.array("nodes").len(), graph.nodes.len()); // no new node
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Place {
    /// A new root node that wraps the default scene's roots: the whole model moves.
    NewRoot,
    /// The node of this name (which must be unique).
    Named(String),
    /// The node of this index.
    Node(usize),
}

/// A motion and where it goes.
///
/// # Examples
///
/// Two motions in one animation, each on a node of its own, by name:
///
/// ```
/// use ratmotion::*;
///
/// let dir = env!("CARGO_MANIFEST_DIR");
/// let fig5 = SpecFile::load(format!("{dir}/fixtures/paper/fig5.json").as_ref())?;
/// let fig6 = SpecFile::load(format!("{dir}/fixtures/paper/fig6.json").as_ref())?;
/// let file = load(format!("{dir}/fixtures/hierarchy.glb").as_ref())?;
/// let graph = file.view.scene_graph(&file.document.bin)?;
/// let (a, b) = (&fig5.motions[0].motion, &fig6.motions[0].motion);
/// let placements = [
///     Placement { place: Place::Named("Base".into()), motion: a, name: None },
///     Placement { place: Place::Named("Eye".into()), motion: b, name: None },
/// ];
/// let opts = BakeOptions::default();
/// let (_, report) = bake(file.document, &graph, &placements, "both", &opts, &mut |_| {})?;
/// let driven: Vec<_> = report.channels.iter().map(|c| c.node_name.as_deref()).collect();
/// assert_eq!(driven, [Some("Base"), Some("Eye")]);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone)]
pub struct Placement<'a> {
    /// Where it goes.
    pub place: Place,
    /// The motion.
    pub motion: &'a (dyn Motion + Sync),
    /// Its name (the name of a new root; shown in reports).
    pub name: Option<&'a str>,
}

impl std::fmt::Debug for Placement<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Placement")
            .field("place", &self.place)
            .field("domain", &self.motion.domain())
            .field("name", &self.name)
            .finish()
    }
}

/// The node a motion drives.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Driven {
    /// An existing node, by index.
    Node(usize),
    /// A new root that wraps the default scene's roots.
    NewRoot,
}

/// A motion's place in the document and what its error is measured on.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Target {
    /// The index of its placement in the list given to [`resolve`].
    pub motion: usize,
    /// The node it drives.
    pub driven: Driven,
    /// The kept scale of the driven node.
    pub scale: DVec3,
    /// The parent's world transform at rest (identity for a root).
    pub parent_world: DMat4,
    /// How much the parent's transform stretches lengths (its largest singular value).
    pub stretch: f64,
    /// Corners of a box, in the frame the pose acts on, around every vertex the motion moves.
    pub corners: Vec<DVec3>,
    /// What the corners bound: meshes, skinned vertices, instances, morph targets.
    pub bound: Bound,
    /// How many driven nodes lie on the longest chain through this one (errors add up along
    /// a chain, so each gets its share of the tolerance).
    pub depth: usize,
}

/// Why a spec does not fit a document.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TargetError {
    /// The spec has a target name no node has.
    #[error("motions[{motion}].target: no node is named `{name}`; the nodes are: {available}")]
    Missing {
        /// Motion index.
        motion: usize,
        /// The name given.
        name: String,
        /// The node names there are.
        available: String,
    },
    /// Several nodes have the target's name.
    #[error(
        "motions[{motion}].target: {count} nodes are named `{name}`; names must be unique to be targets"
    )]
    Ambiguous {
        /// Motion index.
        motion: usize,
        /// The name.
        name: String,
        /// How many nodes have it.
        count: usize,
    },
    /// A target that draws a skinned mesh: players ignore its transform.
    #[error(
        "motions[{motion}].target: `{node}` draws a skinned mesh, and glTF players ignore the \
         transform of a skinned mesh's node (its joints place it), so the motion would move \
         nothing; target the skeleton's root joint `{root}` instead"
    )]
    SkinnedMesh {
        /// Motion index.
        motion: usize,
        /// The node.
        node: String,
        /// The skeleton's root joint.
        root: String,
    },
    /// A whole-model motion in a document without scenes.
    #[error(
        "motions[{0}]: the glTF input has no scene, so there is no model to move as a whole; \
         give the motion a `target` node"
    )]
    NoScene(usize),
    /// A whole-model motion whose roots other scenes share, differently.
    #[error(
        "motions[{motion}]: nodes[{node}] is a root of the default scene, scenes[{default}], and \
         of scenes[{scene}], which lacks the default scene's other roots: one new root cannot \
         wrap it in both; give the motion a `target`"
    )]
    SharedRoot {
        /// Motion index.
        motion: usize,
        /// The node.
        node: usize,
        /// The default scene.
        default: usize,
        /// The other scene.
        scene: usize,
    },
    /// A node index past the end.
    #[error("motions[{motion}]: there is no nodes[{node}]")]
    NoNode {
        /// Motion index.
        motion: usize,
        /// The index.
        node: usize,
    },
    /// Two motions drive one node.
    #[error("motions[{a}] and motions[{b}] drive the same node")]
    Twice {
        /// First motion.
        a: usize,
        /// Second motion.
        b: usize,
    },
    /// A matrix that is not translation, rotation and scale.
    #[error("node `{0}` has a matrix with shear, which glTF cannot animate as TRS")]
    Shear(String),
    /// Animation times must not be negative in glTF.
    #[error("motions[{0}] starts before time 0; glTF animation times must be >= 0")]
    NegativeTime(usize),
}

/// A node's name, or `nodes[i]`.
pub(crate) fn node_label(graph: &SceneGraph, i: usize) -> String {
    graph.nodes[i]
        .name
        .clone()
        .unwrap_or_else(|| format!("nodes[{i}]"))
}

/// The default scene's roots that a new root wraps: all but skinned meshes' nodes, which stay
/// roots (players ignore their transforms; their joints carry them).
pub(crate) fn wrapped_roots(graph: &SceneGraph) -> Vec<usize> {
    graph
        .roots
        .iter()
        .copied()
        .filter(|&r| !graph.nodes[r].skinned_mesh)
        .collect()
}

/// A new root can wrap the default scene's roots: there is a scene, and every other scene
/// that shares one of them holds them all (it then shows the new root in their place).
fn check_wrappable(graph: &SceneGraph, motion: usize) -> Result<(), TargetError> {
    let Some(default) = graph.scene else {
        return Err(TargetError::NoScene(motion));
    };
    let wrapped = wrapped_roots(graph);
    for (s, roots) in graph.scenes.iter().enumerate() {
        if s == default {
            continue;
        }
        if let Some(&node) = roots.iter().find(|r| wrapped.contains(r))
            && !wrapped.iter().all(|w| roots.contains(w))
        {
            return Err(TargetError::SharedRoot {
                motion,
                node,
                default,
                scene: s,
            });
        }
    }
    Ok(())
}

/// The node of a [`Place::Named`], or an error that lists the names there are.
fn find_named(graph: &SceneGraph, motion: usize, name: &str) -> Result<usize, TargetError> {
    let hits: Vec<usize> = (0..graph.nodes.len())
        .filter(|&n| graph.nodes[n].name.as_deref() == Some(name))
        .collect();
    match hits.len() {
        1 => Ok(hits[0]),
        0 => {
            let mut names: Vec<String> =
                graph.nodes.iter().filter_map(|n| n.name.clone()).collect();
            names.sort();
            names.dedup();
            let available = if names.is_empty() {
                "(no node has a name)".to_string()
            } else {
                names
                    .iter()
                    .map(|n| format!("`{n}`"))
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            Err(TargetError::Missing {
                motion,
                name: name.to_string(),
                available,
            })
        }
        count => Err(TargetError::Ambiguous {
            motion,
            name: name.to_string(),
            count,
        }),
    }
}

/// Resolves where every motion goes.
pub(crate) fn resolve(
    graph: &SceneGraph,
    placements: &[Placement],
) -> Result<Vec<Target>, TargetError> {
    let mut driven = Vec::new();
    for (i, p) in placements.iter().enumerate() {
        if p.motion.domain().0 < 0.0 {
            return Err(TargetError::NegativeTime(i));
        }
        let d = match &p.place {
            Place::NewRoot => Driven::NewRoot,
            Place::Named(name) => Driven::Node(find_named(graph, i, name)?),
            &Place::Node(node) if node < graph.nodes.len() => Driven::Node(node),
            &Place::Node(node) => return Err(TargetError::NoNode { motion: i, node }),
        };
        if let Some(a) = driven.iter().position(|&x| x == d) {
            return Err(TargetError::Twice { a, b: i });
        }
        if let Driven::Node(n) = d
            && graph.nodes[n].skinned_mesh
        {
            return Err(TargetError::SkinnedMesh {
                motion: i,
                node: node_label(graph, n),
                root: graph.nodes[n].skeleton_root.map_or_else(
                    || "(the skin has no joints)".into(),
                    |r| node_label(graph, r),
                ),
            });
        }
        if d == Driven::NewRoot {
            check_wrappable(graph, i)?;
        }
        driven.push(d);
    }
    // Depth of nesting: driven nodes on the chain above and below.
    let above = |n: Driven| -> usize {
        match n {
            Driven::NewRoot => 0,
            Driven::Node(x) => driven
                .iter()
                .filter(|&&o| {
                    o != n
                        && match o {
                            Driven::NewRoot => true,
                            Driven::Node(y) => graph.is_ancestor_or_self(y, x),
                        }
                })
                .count(),
        }
    };
    let max_depth = driven.iter().map(|&d| above(d) + 1).max().unwrap_or(1);
    let mut out = Vec::new();
    for (i, &d) in driven.iter().enumerate() {
        let (scale, parent_world) = match d {
            Driven::NewRoot => (DVec3::ONE, DMat4::IDENTITY),
            Driven::Node(n) => {
                let s = match graph.nodes[n].local {
                    Local::Trs { s, .. } => s,
                    Local::Matrix(m) => {
                        decompose(&m)
                            .ok_or_else(|| TargetError::Shear(node_label(graph, n)))?
                            .2
                    }
                };
                (s, graph.parent_world(n))
            }
        };
        let (corners, bound) = corners(graph, placements, &driven, i, scale);
        // Below another driven node the parent's transform turns while it plays: its stretch
        // is at most the product of its nodes' own stretches (a rotation stretches nothing).
        let stretch = match d {
            Driven::Node(n) if above(d) > 0 => {
                let mut product = 1.0;
                let mut p = graph.nodes[n].parent;
                while let Some(q) = p {
                    product *= max_stretch(&graph.nodes[q].local.matrix());
                    p = graph.nodes[q].parent;
                }
                product
            }
            _ => max_stretch(&parent_world),
        };
        out.push(Target {
            bound,
            motion: i,
            driven: d,
            scale,
            parent_world,
            stretch,
            corners,
            depth: max_depth,
        });
    }
    Ok(out)
}

/// The nodes from just below `top` down to `d` (top first): the chain whose rest transforms
/// carry the driven frame to `d`'s frame.
fn chain(graph: &SceneGraph, top: Option<usize>, d: usize) -> Vec<usize> {
    // Nodes from just below `top` down to `d`, top first.
    let mut path = Vec::new();
    let mut p = Some(d);
    while let Some(q) = p {
        if Some(q) == top {
            break;
        }
        path.push(q);
        p = graph.nodes[q].parent;
    }
    path.reverse();
    path
}

fn corners(
    graph: &SceneGraph,
    placements: &[Placement],
    driven: &[Driven],
    me: usize,
    scale: DVec3,
) -> (Vec<DVec3>, Bound) {
    let (top, members): (Option<usize>, Vec<usize>) = match driven[me] {
        Driven::NewRoot => (None, graph.scene_nodes()),
        Driven::Node(n) => (Some(n), graph.subtree(n)),
    };
    let s = DMat4::from_scale(scale);
    let mut boxes: Vec<Aabb> = Vec::new();
    let mut bound = Bound::default();
    for d in members {
        let Some(mesh_box) = graph.nodes[d].mesh_box else {
            continue;
        };
        bound = bound.union(graph.nodes[d].bound);
        let path = chain(graph, top, d);
        // A driven node strictly below `me` on the path moves what lies under it: sweep it.
        let inner = path.iter().position(|&q| {
            driven
                .iter()
                .enumerate()
                .any(|(j, &x)| j != me && x == Driven::Node(q))
        });
        let product = |nodes: &[usize]| {
            nodes
                .iter()
                .fold(DMat4::IDENTITY, |m, &q| m * graph.nodes[q].local.matrix())
        };
        match inner {
            None => boxes.push(mesh_box.transformed(&(s * product(&path)))),
            Some(k) => {
                let q = path[k];
                let j = driven
                    .iter()
                    .position(|&x| x == Driven::Node(q))
                    .expect("found above");
                let motion = placements[j].motion;
                let inner_scale = match graph.nodes[q].local {
                    Local::Trs { s, .. } => s,
                    Local::Matrix(m) => decompose(&m).map_or(DVec3::ONE, |x| x.2),
                };
                let above = s * product(&path[..k]);
                let below = DMat4::from_scale(inner_scale) * product(&path[k + 1..]);
                let inner = mesh_box.transformed(&below);
                if let Some(bx) = swept_box(motion, &inner) {
                    boxes.push(bx.transformed(&above));
                }
            }
        }
    }
    match boxes.into_iter().reduce(|a, b| a.union(&b)) {
        Some(b) => (b.corners().to_vec(), bound),
        // Nothing to move: measure at the node's origin.
        None => (vec![DVec3::ZERO], bound),
    }
}

/// A box that holds `b` under every pose of `motion`: each corner's trajectory is a rational
/// Bézier curve with positive weights, so it lies in the hull of its projected control
/// points (each piece cut in four, which tightens the hull); the box of all of them holds
/// the moving box, whose points are convex combinations of its corners.
fn swept_box(motion: &(dyn Motion + Sync), b: &Aabb) -> Option<Aabb> {
    let mut out: Option<Aabb> = None;
    for piece in motion.curve().pieces() {
        let mats = control_matrices(&piece.controls);
        for c in b.corners() {
            let points: Vec<DVec4> = mats.iter().map(|h| *h * c.extend(1.0)).collect();
            let (l, r) = bernstein::subdivide(&points, 0.5);
            for half in [l, r] {
                let (a, b) = bernstein::subdivide(&half, 0.5);
                for quarter in [a, b] {
                    let h = hull_box(&quarter, 12)?;
                    out = Some(out.map_or(h, |o| o.union(&h)));
                }
            }
        }
    }
    out
}

/// The box of a rational Bézier curve's projected control points, halving it while a
/// weight is not positive; `None` past `splits` halvings.
fn hull_box(points: &[DVec4], splits: u32) -> Option<Aabb> {
    if points.iter().all(|p| p.w > 0.0) {
        return Aabb::around(points.iter().map(|p| p.truncate() / p.w));
    }
    if splits == 0 {
        return None;
    }
    let (l, r) = bernstein::subdivide(points, 0.5);
    Some(hull_box(&l, splits - 1)?.union(&hull_box(&r, splits - 1)?))
}

/// The largest sum of `values` (one per target, in scene units) along a chain of nested
/// targets: a vertex below several driven nodes carries all their errors.
pub(crate) fn chain_sum(graph: &SceneGraph, targets: &[Target], values: &[f64]) -> f64 {
    let above = |a: Driven, b: Driven| match (a, b) {
        (Driven::NewRoot, _) => true,
        (Driven::Node(_), Driven::NewRoot) => false,
        (Driven::Node(x), Driven::Node(y)) => graph.is_ancestor_or_self(x, y),
    };
    targets
        .iter()
        .map(|t| {
            targets
                .iter()
                .zip(values)
                .filter(|(o, _)| above(o.driven, t.driven))
                .map(|(_, v)| *v)
                .sum::<f64>()
        })
        .fold(0.0, f64::max)
}

/// Where a tolerance comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ToleranceBasis {
    /// Given (`--tolerance`).
    Given,
    /// `1e-4` of the diagonal of the scene-space box of what the motions move.
    Diagonal,
    /// An absolute `1e-4` scene units: nothing the motions drive draws a vertex (cameras,
    /// lights, empty joints).
    Absolute,
}

/// The default tolerance: `1e-4` of the diagonal of the scene-space box of what the motions
/// move, at the start of each motion; an absolute `1e-4` when they move nothing that draws.
pub(crate) fn default_tolerance(
    targets: &[Target],
    placements: &[Placement],
) -> (f64, ToleranceBasis) {
    let mut bx: Option<Aabb> = None;
    for t in targets.iter().filter(|t| !t.bound.is_empty()) {
        let m = placements[t.motion].motion;
        let p = m.pose(m.domain().0);
        let pts: Vec<DVec3> = t
            .corners
            .iter()
            .map(|&c| t.parent_world.transform_point3(p.transform_point(c)))
            .collect();
        if let Some(b) = Aabb::around(pts) {
            bx = Some(bx.map_or(b, |x| x.union(&b)));
        }
    }
    let diag = bx.map_or(0.0, |b| b.diagonal());
    if diag > 0.0 {
        (1e-4 * diag, ToleranceBasis::Diagonal)
    } else {
        (1e-4, ToleranceBasis::Absolute)
    }
}
