//! The node hierarchy of a document at rest: local transforms, parents, world transforms and
//! the bounding boxes of the meshes (read by [`crate::io::GltfView::scene_graph`]).

use glam::{DMat3, DMat4, DQuat, DVec3};

/// A hierarchy that is not a forest.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SceneError {
    /// A node is the child of two nodes.
    #[error("nodes[{0}] has more than one parent")]
    TwoParents(usize),
    /// A node is its own ancestor.
    #[error("nodes[{0}] is its own ancestor")]
    Cycle(usize),
    /// A scene lists a node that has a parent (glTF: a scene's nodes are roots).
    #[error(
        "scenes[{scene}] lists nodes[{node}], which is a child of nodes[{parent}]; a scene's nodes must be roots"
    )]
    SceneNonRoot {
        /// The scene.
        scene: usize,
        /// The node.
        node: usize,
        /// Its parent.
        parent: usize,
    },
    /// A scene lists a node twice.
    #[error("scenes[{scene}] lists nodes[{node}] twice")]
    SceneDuplicate {
        /// The scene.
        scene: usize,
        /// The node.
        node: usize,
    },
}

/// An axis-aligned box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// Smallest corner.
    pub min: DVec3,
    /// Largest corner.
    pub max: DVec3,
}

impl Aabb {
    /// The box around points (`None` for no points).
    pub fn around(points: impl IntoIterator<Item = DVec3>) -> Option<Aabb> {
        let mut it = points.into_iter();
        let first = it.next()?;
        Some(it.fold(
            Aabb {
                min: first,
                max: first,
            },
            |b, p| Aabb {
                min: b.min.min(p),
                max: b.max.max(p),
            },
        ))
    }

    /// The 8 corners.
    pub fn corners(&self) -> [DVec3; 8] {
        let (a, b) = (self.min, self.max);
        [
            DVec3::new(a.x, a.y, a.z),
            DVec3::new(b.x, a.y, a.z),
            DVec3::new(a.x, b.y, a.z),
            DVec3::new(b.x, b.y, a.z),
            DVec3::new(a.x, a.y, b.z),
            DVec3::new(b.x, a.y, b.z),
            DVec3::new(a.x, b.y, b.z),
            DVec3::new(b.x, b.y, b.z),
        ]
    }

    /// The box around this box's corners under an affine map.
    pub fn transformed(&self, m: &DMat4) -> Aabb {
        Aabb::around(self.corners().map(|c| m.transform_point3(c))).expect("8 corners")
    }

    /// The smallest box holding both.
    pub fn union(&self, o: &Aabb) -> Aabb {
        Aabb {
            min: self.min.min(o.min),
            max: self.max.max(o.max),
        }
    }

    /// The length of the diagonal.
    pub fn diagonal(&self) -> f64 {
        (self.max - self.min).length()
    }
}

/// A node's local transform as written.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Local {
    /// Translation, rotation, scale.
    Trs {
        /// Translation.
        t: DVec3,
        /// Rotation.
        r: DQuat,
        /// Scale.
        s: DVec3,
    },
    /// A column-major matrix.
    Matrix(DMat4),
}

impl Local {
    /// The 4x4 matrix.
    pub fn matrix(&self) -> DMat4 {
        match *self {
            Local::Trs { t, r, s } => DMat4::from_scale_rotation_translation(s, r, t),
            Local::Matrix(m) => m,
        }
    }
}

/// One node.
#[derive(Clone, Debug, PartialEq)]
pub struct Node {
    /// Its name, if any.
    pub name: Option<String>,
    /// Its parent, if any.
    pub parent: Option<usize>,
    /// Its children.
    pub children: Vec<usize>,
    /// Its local transform at rest.
    pub local: Local,
    /// The box, in the node's own frame, around every vertex a glTF player draws with this
    /// node's transform: its mesh's positions (grown by the morph targets' reach, repeated
    /// at every `EXT_mesh_gpu_instancing` instance) and, for a joint, the skinned vertices it
    /// influences (through its inverse bind matrix). `None`: nothing; a skinned mesh's own
    /// node has none, since players ignore its transform.
    pub mesh_box: Option<Aabb>,
    /// Whether the node draws a skinned mesh (its own transform is ignored by players).
    pub skinned_mesh: bool,
    /// For a skinned mesh's node: the root joint of its skeleton (the skin's `skeleton`, or
    /// the joint that is an ancestor of the others).
    pub skeleton_root: Option<usize>,
    /// How the box was made.
    pub bound: Bound,
}

/// How a node's box was made: what the error bound covers there.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Bound {
    /// A mesh's positions.
    pub mesh: bool,
    /// Skinned vertices, read per joint from the vertex data (positions, joints, weights).
    pub skinned: bool,
    /// Skinned vertices where the vertex data cannot be read (compressed): every joint of
    /// the skin is taken to influence the whole mesh.
    pub skinned_conservative: bool,
    /// `EXT_mesh_gpu_instancing` instances.
    pub instanced: bool,
    /// Morph targets over the weights the file can reach.
    pub morph: bool,
    /// Positions taken from the accessors' declared `min`/`max` (compressed or unreadable
    /// data).
    pub declared: bool,
}

impl Bound {
    /// Whether it covers nothing (no geometry).
    pub fn is_empty(self) -> bool {
        self == Bound::default()
    }

    /// Both.
    pub fn union(self, o: Bound) -> Bound {
        Bound {
            mesh: self.mesh || o.mesh,
            skinned: self.skinned || o.skinned,
            skinned_conservative: self.skinned_conservative || o.skinned_conservative,
            instanced: self.instanced || o.instanced,
            morph: self.morph || o.morph,
            declared: self.declared || o.declared,
        }
    }

    /// The names of what it covers, for reports: `mesh`, `skinned`, `skinned (conservative)`,
    /// `instanced`, `morph`, `declared bounds`.
    pub fn names(self) -> Vec<&'static str> {
        [
            (self.mesh, "mesh"),
            (self.skinned, "skinned"),
            (self.skinned_conservative, "skinned (conservative)"),
            (self.instanced, "instanced"),
            (self.morph, "morph"),
            (self.declared, "declared bounds"),
        ]
        .into_iter()
        .filter_map(|(on, name)| on.then_some(name))
        .collect()
    }
}

/// All nodes of a document and the roots of its default scene.
///
/// # Examples
///
/// The world transforms at rest of a chain of nodes:
///
/// ```
/// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/hierarchy.glb");
/// let file = ratmotion::load(path.as_ref())?;
/// let graph = file.view.scene_graph(&file.document.bin)?;
/// let hand = graph.nodes.iter().position(|n| n.name.as_deref() == Some("Hand")).unwrap();
/// let arm = graph.nodes[hand].parent.unwrap();
/// assert_eq!(graph.label(arm), "Arm");
/// let local = graph.nodes[hand].local.matrix();
/// assert!(graph.world(hand).abs_diff_eq(graph.world(arm) * local, 1e-12));
/// assert!(graph.subtree(arm).contains(&hand));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct SceneGraph {
    /// Nodes, by index.
    pub nodes: Vec<Node>,
    /// The index of the default scene (`scene`, else 0), if there is a scene.
    pub scene: Option<usize>,
    /// Root nodes of the default scene.
    pub roots: Vec<usize>,
    /// Root nodes of every scene.
    pub scenes: Vec<Vec<usize>>,
}

impl SceneGraph {
    /// How messages name node `n`: its name, or `nodes[n]` where it has none.
    pub fn label(&self, n: usize) -> String {
        self.nodes
            .get(n)
            .and_then(|x| x.name.clone())
            .unwrap_or_else(|| format!("nodes[{n}]"))
    }

    /// The graph of `nodes` (their `parent` fields are filled in from the children lists),
    /// with the default scene's index and every scene's roots; refuses a node with two parents
    /// or a cycle.
    ///
    /// # Errors
    ///
    /// A `SceneError` for a node that is the child of two nodes, a node that is its own
    /// ancestor, or a scene that lists a node with a parent, or a node twice.
    ///
    /// # Panics
    /// When a child index is out of range.
    ///
    /// # Examples
    ///
    /// A graph's nodes (parents cleared) rebuild it; a scene that lists a root twice is
    /// refused:
    ///
    /// ```
    /// use ratmotion::SceneGraph;
    ///
    /// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/hierarchy.glb");
    /// let file = ratmotion::load(path.as_ref())?;
    /// let graph = file.view.scene_graph(&file.document.bin)?;
    /// let mut nodes = graph.nodes.clone();
    /// nodes.iter_mut().for_each(|n| n.parent = None);
    /// let again = SceneGraph::new(nodes.clone(), graph.scene, graph.scenes.clone())?;
    /// assert_eq!(again, graph);
    /// let root = graph.roots[0];
    /// let e = SceneGraph::new(nodes, Some(0), vec![vec![root, root]]).unwrap_err();
    /// assert_eq!(e.to_string(), format!("scenes[0] lists nodes[{root}] twice"));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn new(
        mut nodes: Vec<Node>,
        scene: Option<usize>,
        scenes: Vec<Vec<usize>>,
    ) -> Result<SceneGraph, SceneError> {
        let roots = scene
            .and_then(|s| scenes.get(s))
            .cloned()
            .unwrap_or_default();
        for i in 0..nodes.len() {
            for c in nodes[i].children.clone() {
                if nodes[c].parent.is_some() {
                    return Err(SceneError::TwoParents(c));
                }
                nodes[c].parent = Some(i);
            }
        }
        for (si, list) in scenes.iter().enumerate() {
            for (k, &r) in list.iter().enumerate() {
                if let Some(parent) = nodes.get(r).and_then(|n| n.parent) {
                    return Err(SceneError::SceneNonRoot {
                        scene: si,
                        node: r,
                        parent,
                    });
                }
                if list[..k].contains(&r) {
                    return Err(SceneError::SceneDuplicate { scene: si, node: r });
                }
            }
        }
        let graph = SceneGraph {
            nodes,
            scene,
            roots,
            scenes,
        };
        graph.check_acyclic()?;
        Ok(graph)
    }

    fn check_acyclic(&self) -> Result<(), SceneError> {
        for i in 0..self.nodes.len() {
            let mut steps = 0;
            let mut p = self.nodes[i].parent;
            while let Some(q) = p {
                steps += 1;
                if steps > self.nodes.len() {
                    return Err(SceneError::Cycle(i));
                }
                p = self.nodes[q].parent;
            }
        }
        Ok(())
    }

    /// The world transform at rest.
    pub fn world(&self, i: usize) -> DMat4 {
        self.world_with(i, &|q| self.nodes[q].local.matrix())
    }

    /// The world transform of node `i` with the local transforms `local(node)`.
    fn world_with(&self, i: usize, local: &dyn Fn(usize) -> DMat4) -> DMat4 {
        let mut m = local(i);
        let mut p = self.nodes[i].parent;
        while let Some(q) = p {
            m = local(q) * m;
            p = self.nodes[q].parent;
        }
        m
    }

    /// The world transforms of every node, given every node's local transform, all under `top`.
    pub fn worlds(&self, locals: &[DMat4], top: DMat4) -> Vec<DMat4> {
        (0..self.nodes.len())
            .map(|i| top * self.world_with(i, &|q| locals[q]))
            .collect()
    }

    /// The world transform of the node's parent (identity for a root).
    pub fn parent_world(&self, i: usize) -> DMat4 {
        self.nodes[i]
            .parent
            .map_or(DMat4::IDENTITY, |p| self.world(p))
    }

    /// The node and all its descendants.
    pub fn subtree(&self, i: usize) -> Vec<usize> {
        let mut out = vec![i];
        let mut k = 0;
        while k < out.len() {
            out.extend(self.nodes[out[k]].children.iter().copied());
            k += 1;
        }
        out
    }

    /// Nodes reachable from the default scene's roots.
    pub fn scene_nodes(&self) -> Vec<usize> {
        self.roots.iter().flat_map(|&r| self.subtree(r)).collect()
    }

    /// The ancestors of node `i`, its parent first.
    pub fn ancestors(&self, i: usize) -> impl Iterator<Item = usize> + '_ {
        std::iter::successors(self.nodes[i].parent, |&q| self.nodes[q].parent)
    }

    /// Whether `a` is `b` or one of its ancestors.
    pub fn is_ancestor_or_self(&self, a: usize, b: usize) -> bool {
        let mut p = Some(b);
        while let Some(q) = p {
            if q == a {
                return true;
            }
            p = self.nodes[q].parent;
        }
        false
    }
}

/// The largest singular value of the linear part of an affine map: how much it can stretch
/// a length. The largest eigenvalue of the symmetric `A^T A` in closed form (the
/// trigonometric solution of its characteristic cubic), then rounded up by a few ulps so that
/// it bounds the stretch from above.
pub fn max_stretch(m: &DMat4) -> f64 {
    let a = DMat3::from_mat4(*m);
    let s = a.transpose() * a;
    let (c0, c1, c2) = (s.x_axis, s.y_axis, s.z_axis);
    let p1 = c1.x * c1.x + c2.x * c2.x + c2.y * c2.y;
    let q = (c0.x + c1.y + c2.z) / 3.0;
    let top = if p1 == 0.0 {
        c0.x.max(c1.y).max(c2.z)
    } else {
        let p2 = (c0.x - q).powi(2) + (c1.y - q).powi(2) + (c2.z - q).powi(2) + 2.0 * p1;
        let p = (p2 / 6.0).sqrt();
        if p == 0.0 {
            q
        } else {
            let b = (s - DMat3::from_diagonal(DVec3::splat(q))) * (1.0 / p);
            let r = (b.determinant() / 2.0).clamp(-1.0, 1.0);
            q + 2.0 * p * (r.acos() / 3.0).cos()
        }
    };
    top.max(0.0).sqrt() * (1.0 + 1e-12)
}

/// A node matrix as translation, rotation and scale, if it is one (no shear, no reflection
/// mixed into a rotation beyond what a negative scale gives).
pub fn decompose(m: &DMat4) -> Option<(DVec3, DQuat, DVec3)> {
    let (s, r, t) = m.to_scale_rotation_translation();
    let back = DMat4::from_scale_rotation_translation(s, r, t);
    let err = (back - *m)
        .to_cols_array()
        .iter()
        .fold(0.0f64, |a, v| a.max(v.abs()));
    let scale = m.to_cols_array().iter().fold(1.0f64, |a, v| a.max(v.abs()));
    (err <= 1e-6 * scale && r.is_finite()).then_some((t, r, s))
}

/// A forest of `parents` (each node's parent, `None` for a root), for tests.
#[cfg(test)]
pub(crate) fn forest(parents: &[Option<usize>]) -> SceneGraph {
    let nodes: Vec<Node> = (0..parents.len())
        .map(|i| Node {
            name: None,
            parent: None,
            children: (0..parents.len())
                .filter(|&j| parents[j] == Some(i))
                .collect(),
            local: Local::Trs {
                t: glam::DVec3::ZERO,
                r: glam::DQuat::IDENTITY,
                s: glam::DVec3::ONE,
            },
            mesh_box: None,
            skinned_mesh: false,
            skeleton_root: None,
            bound: Default::default(),
        })
        .collect();
    let roots = (0..parents.len())
        .filter(|&i| parents[i].is_none())
        .collect();
    SceneGraph::new(nodes, Some(0), vec![roots]).unwrap()
}
