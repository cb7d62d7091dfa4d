//! The node hierarchy of a document at rest: local transforms, parents, world transforms and
//! the bounding boxes of the meshes, read through the gltf crate.

use glam::{DMat3, DMat4, DQuat, DVec3};

use crate::io::Document;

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
    /// The box around its mesh's vertex positions, in the node's frame.
    pub mesh_box: Option<Aabb>,
}

/// All nodes of a document and the roots of its default scene.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneGraph {
    /// Nodes, by index.
    pub nodes: Vec<Node>,
    /// The index of the default scene (`scene`, else 0), if there is a scene.
    pub scene: Option<usize>,
    /// Root nodes of the default scene.
    pub roots: Vec<usize>,
}

impl SceneGraph {
    /// Reads the hierarchy and mesh boxes. The document must have passed the loader's checks.
    pub fn of(doc: &Document) -> Result<SceneGraph, String> {
        let root = gltf::json::Root::from_slice(&doc.json_bytes()).map_err(|e| e.to_string())?;
        let gdoc = gltf::Document::from_json_without_validation(root);
        let bin = doc.bin.as_slice();
        let mut mesh_boxes = Vec::new();
        for mesh in gdoc.meshes() {
            let mut b: Option<Aabb> = None;
            for prim in mesh.primitives() {
                let reader = prim.reader(|_| Some(bin));
                let pb = match reader.read_positions() {
                    Some(it) => {
                        Aabb::around(it.map(|p| DVec3::new(p[0].into(), p[1].into(), p[2].into())))
                    }
                    None => {
                        let bb = prim.bounding_box();
                        Some(Aabb {
                            min: DVec3::from_array(bb.min.map(f64::from)),
                            max: DVec3::from_array(bb.max.map(f64::from)),
                        })
                    }
                };
                b = match (b, pb) {
                    (Some(a), Some(c)) => Some(a.union(&c)),
                    (a, c) => a.or(c),
                };
            }
            mesh_boxes.push(b);
        }
        let mut nodes: Vec<Node> = gdoc
            .nodes()
            .map(|n| {
                let local = match n.transform() {
                    gltf::scene::Transform::Matrix { matrix } => {
                        Local::Matrix(DMat4::from_cols_array_2d(&matrix.map(|c| c.map(f64::from))))
                    }
                    gltf::scene::Transform::Decomposed {
                        translation,
                        rotation,
                        scale,
                    } => Local::Trs {
                        t: DVec3::from_array(translation.map(f64::from)),
                        r: DQuat::from_array(rotation.map(f64::from)).normalize(),
                        s: DVec3::from_array(scale.map(f64::from)),
                    },
                };
                Node {
                    name: n.name().map(str::to_string),
                    parent: None,
                    children: n.children().map(|c| c.index()).collect(),
                    local,
                    mesh_box: n.mesh().and_then(|m| mesh_boxes[m.index()]),
                }
            })
            .collect();
        for i in 0..nodes.len() {
            for c in nodes[i].children.clone() {
                if nodes[c].parent.is_some() {
                    return Err(format!("nodes[{c}] has more than one parent"));
                }
                nodes[c].parent = Some(i);
            }
        }
        let scene = gdoc
            .default_scene()
            .map(|s| s.index())
            .or_else(|| gdoc.scenes().next().map(|s| s.index()));
        let roots = scene
            .and_then(|s| gdoc.scenes().nth(s))
            .map(|s| s.nodes().map(|n| n.index()).collect())
            .unwrap_or_default();
        let graph = SceneGraph {
            nodes,
            scene,
            roots,
        };
        graph.check_acyclic()?;
        Ok(graph)
    }

    fn check_acyclic(&self) -> Result<(), String> {
        for i in 0..self.nodes.len() {
            let mut steps = 0;
            let mut p = self.nodes[i].parent;
            while let Some(q) = p {
                steps += 1;
                if steps > self.nodes.len() {
                    return Err(format!("nodes[{i}] is its own ancestor"));
                }
                p = self.nodes[q].parent;
            }
        }
        Ok(())
    }

    /// The world transform at rest.
    pub fn world(&self, i: usize) -> DMat4 {
        let mut m = self.nodes[i].local.matrix();
        let mut p = self.nodes[i].parent;
        while let Some(q) = p {
            m = self.nodes[q].local.matrix() * m;
            p = self.nodes[q].parent;
        }
        m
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
/// a length.
pub fn max_stretch(m: &DMat4) -> f64 {
    let a = DMat3::from_mat4(*m);
    let ata = a.transpose() * a;
    // Power iteration on the symmetric positive semi-definite A^T A.
    let mut v = DVec3::new(0.577, 0.5774, 0.5773);
    let mut lambda = 0.0;
    for _ in 0..100 {
        let w = ata * v;
        let len = w.length();
        if len == 0.0 {
            return 0.0;
        }
        lambda = len;
        v = w / len;
    }
    lambda.sqrt()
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
