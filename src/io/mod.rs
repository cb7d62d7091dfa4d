//! The only owner of glTF: reading meshes (OBJ, glTF, GLB) into a [`Document`] with its
//! validated [`GltfView`], and writing documents (and every other output) safely.

mod animation_check;
mod atomic;
mod compact;
mod document;
pub mod extensions;
mod geometry;
pub(crate) mod gltf_read;
mod gltf_write;
pub mod meshopt;
mod obj;
pub mod pointer;
mod view;

pub use animation_check::{AnimationError, AnimationProblem};
pub(crate) use atomic::same_file;
pub use atomic::{write_atomic, Destination, OutputError};
pub use compact::compact;
pub(crate) use document::min_max;
pub use document::Document;
pub use gltf_read::from_bytes;
pub use gltf_write::{bin_path, write, Container, Written};
pub use obj::from_bytes as obj_from_bytes;
pub use view::{
    AccessorInfo, ChannelData, ChannelError, ChannelInfo, ChannelValues, ComponentType,
    ElementType, GltfView, Path as ChannelPath, SamplerInterpolation,
};

use std::path::{Path, PathBuf};

/// Why an input file could not be used.
///
/// Every variant names the file; [`InputError::Animation`] names the animation, channel and
/// key too.
///
/// # Examples
///
/// ```
/// use ratmotion::{from_bytes, load, InputError};
///
/// let e = load("model.stl".as_ref()).unwrap_err();
/// assert!(matches!(e, InputError::Extension { .. }));
/// assert_eq!(e.to_string(), "model.stl: unknown input type; expected .obj, .gltf or .glb");
///
/// let e = from_bytes(b"glTF\x02\0\0\0", "cut.glb".as_ref()).unwrap_err();
/// assert!(matches!(e, InputError::Glb { .. }), "{e}");
/// assert!(e.to_string().starts_with("cut.glb: byte "), "{e}");
/// ```
#[derive(Debug, thiserror::Error)]
pub enum InputError {
    /// The file could not be read.
    #[error("{}: cannot read: {source}", file.display())]
    Read {
        /// The file.
        file: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
    /// The file's extension is not one the command reads.
    #[error("{}: unknown input type; expected {expected}", file.display())]
    Extension {
        /// The file.
        file: PathBuf,
        /// What the command reads: `.obj, .gltf or .glb`, `a glTF file, .gltf or .glb`.
        expected: &'static str,
    },
    /// A malformed GLB container.
    #[error("{}: byte {offset}: {message}", file.display())]
    Glb {
        /// The file.
        file: PathBuf,
        /// Byte offset of the problem.
        offset: usize,
        /// What is wrong.
        message: String,
    },
    /// The glTF JSON is malformed or refers to things that are not there.
    #[error("{}: {message}", file.display())]
    Gltf {
        /// The file.
        file: PathBuf,
        /// What is wrong, with the JSON path where known.
        message: String,
    },
    /// A resource the document names (buffer or image file) is missing.
    #[error("{}: {what} `{uri}` cannot be read: {source}", file.display())]
    Resource {
        /// The document.
        file: PathBuf,
        /// `buffers[0]`, `images[2]`, ...
        what: String,
        /// The URI as written.
        uri: String,
        /// What the system said.
        source: std::io::Error,
    },
    /// A required extension that ratmotion does not know.
    #[error(
        "{}: {name}: the file requires this extension, which ratmotion does not know; it may \
         move nodes or vertices in ways the error bound would not see, so the file is refused",
        file.display()
    )]
    UnknownExtension {
        /// The document.
        file: PathBuf,
        /// The extension's name.
        name: String,
    },
    /// Keys compressed with `EXT_meshopt_compression` that cannot be decoded.
    #[error("{}: {source}", file.display())]
    Meshopt {
        /// The file.
        file: PathBuf,
        /// The view and why.
        source: meshopt::ViewDecodeError,
    },
    /// An animation that breaks a glTF rule (its place: animation, channel, key).
    #[error(transparent)]
    Animation(Box<AnimationError>),
    /// The OBJ file could not be parsed.
    #[error("{}: {message}", file.display())]
    Obj {
        /// The file.
        file: PathBuf,
        /// What is wrong, with the line where known.
        message: String,
    },
}

/// What kind of file a document came from.
///
/// # Examples
///
/// An OBJ's objects hang from one new root node:
///
/// ```
/// use ratmotion::{load, Source};
///
/// let teapot = load(concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/teapot.obj").as_ref())?;
/// let Source::Obj { root } = teapot.source else { panic!("an OBJ") };
/// let graph = teapot.view.scene_graph(&teapot.document.bin)?;
/// assert_eq!(graph.roots, [root]);
/// let gltf = load(concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/hierarchy.glb").as_ref())?;
/// assert_eq!(gltf.source, Source::Gltf);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Source {
    /// An OBJ file: every object is a child of one root node, this one.
    Obj {
        /// The index of the root node.
        root: usize,
    },
    /// A glTF or GLB file.
    Gltf,
}

/// A loaded input: the document, its typed view and the warnings met while loading it.
///
/// # Examples
///
/// A `.gltf` with its buffer in a `.bin` beside it: the buffer's 2016 bytes are read into
/// the document's one buffer (with the images of files, if any), and the `.bin` is listed
/// among the resources:
///
/// ```
/// use ratmotion::load;
///
/// let loaded = load(concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/hierarchy.gltf").as_ref())?;
/// assert!(loaded.warnings.is_empty());
/// assert!(loaded.resources.iter().any(|r| r.ends_with("hierarchy.bin")));
/// assert!(loaded.document.bin.len() >= 2016);
/// assert_eq!(loaded.view.animations[0].name.as_deref(), Some("Slide"));
/// # Ok::<(), ratmotion::InputError>(())
/// ```
#[derive(Clone, Debug)]
pub struct Loaded {
    /// The document.
    pub document: Document,
    /// Its validated view.
    pub view: GltfView,
    /// Problems that did not stop the load (a missing .mtl or texture image).
    pub warnings: Vec<String>,
    /// What kind of file it was.
    pub source: Source,
    /// Other files the input refers to (buffers, images, material libraries).
    pub resources: Vec<PathBuf>,
    /// Per animation, the index each channel has in the file as written (the loader moves
    /// `KHR_animation_pointer` channels after the node channels); empty: as loaded.
    pub(crate) written_order: Vec<Vec<usize>>,
}

impl Loaded {
    /// Decodes the `EXT_meshopt_compression` views that animation data reads (meshoptimizer's
    /// decoder) and rebuilds the view; returns how many were decoded.
    ///
    /// # Errors
    ///
    /// [`InputError::Meshopt`] for a compressed view that cannot be decoded;
    /// [`InputError::Gltf`] if the decoded document's view cannot be made.
    ///
    /// # Examples
    ///
    /// gltfpack's compressed keys can be read once decoded:
    ///
    /// ```
    /// use ratmotion::load;
    ///
    /// let dir = env!("CARGO_MANIFEST_DIR");
    /// let path = format!("{dir}/fixtures/meshopt/fig5_dense60_gltfpack_cc.glb");
    /// let mut packed = load(path.as_ref())?;
    /// let e = packed.view.channel_data(&packed.document.bin, 0, 0).unwrap_err();
    /// assert!(e.to_string().contains("`Loaded::decode_animations` decodes them"));
    /// assert!(packed.decode_animations(path.as_ref())? >= 3);
    /// let keys = packed.view.channel_data(&packed.document.bin, 0, 0)?;
    /// assert_eq!(keys.times.len(), 181); // 3 s at 60 frames per second
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn decode_animations(&mut self, file: &Path) -> Result<usize, InputError> {
        let n = self.decode_keys(file)?;
        if n > 0 {
            self.rebuild_view(file)?;
        }
        Ok(n)
    }

    /// Every problem of the file's animations against the glTF rules (at most one per
    /// channel), for a listing (`info`).
    ///
    /// # Examples
    ///
    /// ```
    /// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/animations/rig.glb");
    /// let rig = ratmotion::load(path.as_ref())?;
    /// assert!(rig.animation_problems().is_empty());
    /// # Ok::<(), ratmotion::InputError>(())
    /// ```
    pub fn animation_problems(&self) -> Vec<AnimationProblem> {
        animation_check::problems(
            &self.view,
            &self.document.json,
            &self.document.bin,
            &self.written_order,
        )
    }

    /// The file's animations against the glTF rules: the first problem, as an error naming
    /// `file`, for the commands that play them (keys compressed with
    /// `EXT_meshopt_compression` are read once decoded: see [`Loaded::decode_animations`]).
    ///
    /// # Errors
    ///
    /// [`InputError::Animation`] with the first problem: its animation, channel and key (key
    /// times that do not increase, rotations off unit length, accessor types or counts that
    /// do not fit the path, and so on).
    ///
    /// # Examples
    ///
    /// A translation sampler whose output is the key times (scalars, not vectors), named by
    /// its place:
    ///
    /// ```
    /// use ratmotion::from_bytes;
    ///
    /// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/hierarchy.gltf");
    /// let mut json: serde_json::Value = serde_json::from_slice(&std::fs::read(path)?)?;
    /// from_bytes(&serde_json::to_vec(&json)?, path.as_ref())?.check_animations(path.as_ref())?;
    ///
    /// let sampler = &mut json["animations"][0]["samplers"][0];
    /// sampler["output"] = sampler["input"].clone();
    /// let bad = from_bytes(&serde_json::to_vec(&json)?, path.as_ref())?;
    /// let e = bad.check_animations(path.as_ref()).unwrap_err();
    /// assert!(e.to_string().contains("animations[0].channels[0]"), "{e}");
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn check_animations(&self, file: &Path) -> Result<(), InputError> {
        match self.animation_problems().into_iter().next() {
            None => Ok(()),
            Some(problem) => Err(InputError::Animation(Box::new(AnimationError {
                file: file.to_path_buf(),
                problem,
            }))),
        }
    }

    /// Decodes the views animation data reads, without rebuilding the view.
    fn decode_keys(&mut self, file: &Path) -> Result<usize, InputError> {
        meshopt::decode_animation_views(&mut self.document).map_err(|source| InputError::Meshopt {
            file: file.to_path_buf(),
            source,
        })
    }

    /// The view of the document as it is now (after decoding).
    fn rebuild_view(&mut self, file: &Path) -> Result<(), InputError> {
        self.view = GltfView::from_checked(&self.document).map_err(|e| InputError::Gltf {
            file: file.to_path_buf(),
            message: e.to_string(),
        })?;
        Ok(())
    }

    /// The node hierarchy at rest, with the mesh boxes; `file` names the document in errors.
    /// Geometry compressed with `EXT_meshopt_compression` is read from a decoded copy (the
    /// document itself is not changed).
    ///
    /// # Errors
    ///
    /// [`InputError::Gltf`] for nodes that do not form a forest (a node with two parents, a
    /// cycle, a scene that lists a child or a node twice) or compressed geometry whose view
    /// cannot be made.
    ///
    /// # Examples
    ///
    /// ```
    /// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/animations/rig.glb");
    /// let rig = ratmotion::load(path.as_ref())?;
    /// let graph = rig.scene_graph(path.as_ref())?;
    /// let head = graph.nodes.iter().position(|n| n.name.as_deref() == Some("Head")).unwrap();
    /// assert_eq!(graph.label(graph.nodes[head].parent.unwrap()), "Neck");
    /// # Ok::<(), ratmotion::InputError>(())
    /// ```
    pub fn scene_graph(&self, file: &Path) -> Result<crate::scene::SceneGraph, InputError> {
        let err = |e: String| InputError::Gltf {
            file: file.to_path_buf(),
            message: e,
        };
        if meshopt::compressed(&self.document) {
            let mut copy = self.document.clone();
            if meshopt::decode_all_views(&mut copy) > 0 {
                let view = GltfView::from_checked(&copy).map_err(|e| err(e.to_string()))?;
                return view.scene_graph(&copy.bin).map_err(|e| err(e.to_string()));
            }
        }
        self.view
            .scene_graph(&self.document.bin)
            .map_err(|e| err(e.to_string()))
    }

    /// Decodes the views animation data reads (as [`Loaded::decode_animations`], an error
    /// where one cannot be), then every other `EXT_meshopt_compression` view it can, geometry
    /// too, and rebuilds the view: for reading only (verify), never for writing.
    ///
    /// # Errors
    ///
    /// As [`Loaded::decode_animations`].
    ///
    /// # Examples
    ///
    /// ```
    /// let dir = env!("CARGO_MANIFEST_DIR");
    /// let path = format!("{dir}/fixtures/meshopt/fig5_dense60_gltfpack_cc.glb");
    /// let mut packed = ratmotion::load(path.as_ref())?;
    /// let mut keys_only = packed.clone();
    /// assert!(packed.decode_all(path.as_ref())? > keys_only.decode_animations(path.as_ref())?);
    /// # Ok::<(), ratmotion::InputError>(())
    /// ```
    pub fn decode_all(&mut self, file: &Path) -> Result<usize, InputError> {
        let n = self.decode_keys(file)? + meshopt::decode_all_views(&mut self.document);
        if n > 0 {
            self.rebuild_view(file)?;
        }
        Ok(n)
    }
}

/// Loads `.obj`, `.gltf` or `.glb` by extension (compared without regard to case).
///
/// # Errors
///
/// [`InputError::Extension`] for any other extension; [`InputError::Read`] when the file
/// cannot be read; [`InputError::Obj`] for an OBJ that cannot be parsed; for glTF, the errors
/// of [`from_bytes`] and [`InputError::Resource`] for a buffer or image file it names that
/// cannot be read.
///
/// # Examples
///
/// ```
/// use ratmotion::{load, InputError};
///
/// let teapot = load(concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/teapot.obj").as_ref())?;
/// let graph = teapot.view.scene_graph(&teapot.document.bin)?;
/// assert_eq!(graph.nodes.len(), 7); // the root and the six objects
/// let e = load("no/such/teapot.obj".as_ref()).unwrap_err();
/// assert!(matches!(e, InputError::Read { .. }));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn load(path: &Path) -> Result<Loaded, InputError> {
    match Extension::of(path) {
        Some(Extension::Obj) => obj::load(path),
        Some(Extension::Gltf | Extension::Glb) => gltf_read::load(path),
        _ => Err(InputError::Extension {
            file: path.to_path_buf(),
            expected: ".obj, .gltf or .glb",
        }),
    }
}

/// Loads a `.gltf` or `.glb` file (the commands that read animations or scenes take nothing
/// else).
pub fn load_gltf(path: &Path) -> Result<Loaded, InputError> {
    match Extension::of(path) {
        Some(Extension::Gltf | Extension::Glb) => gltf_read::load(path),
        _ => Err(InputError::Extension {
            file: path.to_path_buf(),
            expected: "a glTF file, .gltf or .glb",
        }),
    }
}

/// The input kinds a file name can have.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Extension {
    /// `.obj`.
    Obj,
    /// `.gltf`.
    Gltf,
    /// `.glb`.
    Glb,
    /// `.json`.
    Json,
    /// `.csv`.
    Csv,
    /// `.svg`.
    Svg,
    /// `.png`.
    Png,
}

impl Extension {
    /// The extension of `path`, compared without regard to case; `None` for any other.
    pub fn of(path: &Path) -> Option<Extension> {
        let e = path.extension()?.to_str()?.to_ascii_lowercase();
        Some(match e.as_str() {
            "obj" => Extension::Obj,
            "gltf" => Extension::Gltf,
            "glb" => Extension::Glb,
            "json" => Extension::Json,
            "csv" => Extension::Csv,
            "svg" => Extension::Svg,
            "png" => Extension::Png,
            _ => return None,
        })
    }
}

/// The MIME type of image bytes, from their magic numbers (PNG, JPEG, and the formats that
/// `KHR_texture_basisu`, `EXT_texture_webp`, `EXT_texture_avif` and `MSFT_texture_dds` supply:
/// KTX2, WebP, AVIF, DDS), else from the file name's extension; JPEG when neither tells.
pub(crate) fn image_mime(bytes: &[u8], name: &str) -> &'static str {
    const KTX2: &[u8] = b"\xabKTX 20\xbb\r\n\x1a\n";
    let ext = name.rsplit('.').next().unwrap_or("").to_ascii_lowercase();
    let brand = bytes.get(8..12);
    if bytes.starts_with(b"\x89PNG") {
        "image/png"
    } else if bytes.starts_with(&[0xff, 0xd8]) {
        "image/jpeg"
    } else if bytes.starts_with(KTX2) {
        "image/ktx2"
    } else if bytes.starts_with(b"RIFF") && bytes.get(8..12) == Some(b"WEBP") {
        "image/webp"
    } else if bytes.get(4..8) == Some(b"ftyp") && matches!(brand, Some(b"avif" | b"avis")) {
        "image/avif"
    } else if bytes.starts_with(b"DDS ") {
        "image/vnd-ms.dds"
    } else {
        match ext.as_str() {
            "png" => "image/png",
            "ktx2" => "image/ktx2",
            "webp" => "image/webp",
            "avif" => "image/avif",
            "dds" => "image/vnd-ms.dds",
            _ => "image/jpeg",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::image_mime;

    #[test]
    fn image_types_come_from_their_magic_numbers_before_their_names() {
        let cases: [(&[u8], &str); 6] = [
            (b"\x89PNG\r\n\x1a\n", "image/png"),
            (b"\xff\xd8\xff\xe0", "image/jpeg"),
            (b"\xabKTX 20\xbb\r\n\x1a\n\0\0\0\0", "image/ktx2"),
            (b"RIFF\x10\0\0\0WEBPVP8 ", "image/webp"),
            (b"\0\0\0\x1cftypavif\0\0\0\0", "image/avif"),
            (b"DDS |\0\0\0", "image/vnd-ms.dds"),
        ];
        for (bytes, mime) in cases {
            assert_eq!(image_mime(bytes, "a.png"), mime, "{bytes:?}");
        }
        assert_eq!(image_mime(b"????", "x.KTX2"), "image/ktx2");
        assert_eq!(image_mime(b"????", "x"), "image/jpeg");
    }
}
