//! The only owner of glTF: reading meshes (OBJ, glTF, GLB) into a [`Document`] with its
//! validated [`GltfView`], and writing documents (and every other output) safely.

mod animation_check;
mod atomic;
mod compact;
mod document;
pub mod extensions;
mod geometry;
mod gltf_read;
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
    pub fn decode_animations(&mut self, file: &Path) -> Result<usize, InputError> {
        let n = self.decode_keys(file)?;
        if n > 0 {
            self.rebuild_view(file)?;
        }
        Ok(n)
    }

    /// Every problem of the file's animations against the glTF rules (at most one per
    /// channel), for a listing (`info`).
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
    pub fn decode_all(&mut self, file: &Path) -> Result<usize, InputError> {
        let n = self.decode_keys(file)? + meshopt::decode_all_views(&mut self.document);
        if n > 0 {
            self.rebuild_view(file)?;
        }
        Ok(n)
    }
}

/// Loads `.obj`, `.gltf` or `.glb` by extension.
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
