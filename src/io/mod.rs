//! Reading meshes (OBJ, glTF, GLB) into a [`Document`], and writing documents out.

pub mod document;
pub mod gltf_read;
pub mod gltf_write;
pub mod obj;

pub use document::Document;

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
    /// The file's extension is not one we read.
    #[error("{}: unknown input type; expected .obj, .gltf or .glb", file.display())]
    Extension {
        /// The file.
        file: PathBuf,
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
    /// The OBJ file could not be parsed.
    #[error("{}: {message}", file.display())]
    Obj {
        /// The file.
        file: PathBuf,
        /// What is wrong, with the line where known.
        message: String,
    },
}

/// A loaded input: the document and the warnings met while loading it.
#[derive(Debug)]
pub struct Loaded {
    /// The document.
    pub document: Document,
    /// Problems that did not stop the load (a missing .mtl or texture image).
    pub warnings: Vec<String>,
    /// Whether the input was an OBJ (whose root node the motion drives).
    pub from_obj: bool,
    /// Other files the input refers to (buffers, images, material libraries).
    pub resources: Vec<PathBuf>,
}

/// Loads `.obj`, `.gltf` or `.glb` by extension.
pub fn load(path: &Path) -> Result<Loaded, InputError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("obj") => obj::load(path),
        Some("gltf") | Some("glb") => gltf_read::load(path),
        _ => Err(InputError::Extension {
            file: path.to_path_buf(),
        }),
    }
}

/// The MIME type of image bytes, from their magic numbers, else from the file extension.
pub fn image_mime(bytes: &[u8], name: &str) -> &'static str {
    if bytes.starts_with(b"\x89PNG") {
        "image/png"
    } else if bytes.starts_with(&[0xff, 0xd8]) {
        "image/jpeg"
    } else if name.to_ascii_lowercase().ends_with(".png") {
        "image/png"
    } else {
        "image/jpeg"
    }
}
