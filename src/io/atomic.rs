//! Writing outputs safely: to a temporary file beside the target, synced, then renamed into
//! place, so that a failure leaves the previous file or none, never a partial one; or to
//! standard output for `-`. An output that is one of the inputs is refused.

use std::fs;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// Why an output could not be written.
///
/// # Examples
///
/// ```
/// use ratmotion::{load, write, Container, OutputError};
///
/// let input = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/animations/rig.glb");
/// let doc = load(input.as_ref())?.document;
/// let e = write(doc.clone(), input.as_ref(), Container::Glb, &[input.as_ref()]).unwrap_err();
/// assert!(matches!(e, OutputError::SameAsInput { .. }));
/// let e = write(doc, "no/such/folder/rig.glb".as_ref(), Container::Glb, &[]).unwrap_err();
/// assert_eq!(e.to_string(), "no/such/folder: the output folder does not exist");
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// The output path names one of the inputs.
    #[error("{}: the output would overwrite an input; choose another output path", path.display())]
    SameAsInput {
        /// The path.
        path: PathBuf,
    },
    /// The folder the output goes in does not exist (as the user wrote it).
    #[error("{}: the output folder does not exist", folder.display())]
    NoFolder {
        /// The folder, as written.
        folder: PathBuf,
    },
    /// The path's extension says the other container: GLB bytes into a `.gltf`, or glTF JSON
    /// into a `.glb` (other extensions are the caller's choice, `.vrm` for a GLB say).
    #[error("{}: a .{} file cannot hold {}; name it .{}", path.display(), ext, holds, should)]
    WrongExtension {
        /// The path.
        path: PathBuf,
        /// Its extension, as written.
        ext: String,
        /// What the container writes, in words.
        holds: &'static str,
        /// The extension it takes.
        should: &'static str,
    },
    /// Standard output cannot be written.
    #[error("cannot write to standard output: {source}")]
    Stdout {
        /// What the system said.
        source: io::Error,
    },
    /// The system refused a step of the write.
    #[error("{}: cannot write the output: {source}", path.display())]
    Io {
        /// The output path.
        path: PathBuf,
        /// What the system said.
        source: io::Error,
    },
}

/// Where an output goes.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Destination {
    /// Standard output (`-`).
    Stdout,
    /// A file.
    File(PathBuf),
}

impl Destination {
    /// `-` is standard output; anything else a file path.
    pub fn from_arg(arg: &Path) -> Self {
        if arg.as_os_str() == "-" {
            Destination::Stdout
        } else {
            Destination::File(arg.to_path_buf())
        }
    }
}

/// Whether two paths name one existing file.
pub(crate) fn same_file(a: &Path, b: &Path) -> bool {
    match (fs::canonicalize(a), fs::canonicalize(b)) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    }
}

/// Refuses a destination that is one of `inputs`.
pub(crate) fn check_not_input(dest: &Destination, inputs: &[&Path]) -> Result<(), OutputError> {
    if let Destination::File(path) = dest
        && inputs.iter().any(|i| same_file(i, path))
    {
        return Err(OutputError::SameAsInput { path: path.clone() });
    }
    Ok(())
}

/// Writes through `body` to the destination. For a file: a temporary file in the same
/// folder, flushed and synced, then renamed over the target; on any error the temporary file
/// is removed and the target is untouched. Standard output that cannot be written (a closed
/// pipe, a full disk) is an error like any other.
pub fn write_atomic(
    dest: &Destination,
    inputs: &[&Path],
    body: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> Result<(), OutputError> {
    check_not_input(dest, inputs)?;
    match dest {
        Destination::Stdout => {
            let stdout = io::stdout();
            let mut w = BufWriter::new(stdout.lock());
            body(&mut w)
                .and_then(|()| w.flush())
                .map_err(|source| OutputError::Stdout { source })
        }
        Destination::File(path) => {
            let io_err = |source| OutputError::Io {
                path: path.clone(),
                source,
            };
            let dir = match path.parent() {
                Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
                _ => PathBuf::from("."),
            };
            if !dir.is_dir() {
                return Err(OutputError::NoFolder { folder: dir });
            }
            let mut builder = tempfile::Builder::new();
            builder.prefix(".ratmotion-").suffix(".tmp");
            #[cfg(unix)]
            {
                use std::os::unix::fs::PermissionsExt;
                builder.permissions(fs::Permissions::from_mode(0o644));
            }
            // tempfile's errors name the temporary file: keep only what went wrong.
            let tmp = builder
                .tempfile_in(&dir)
                .map_err(|e| io_err(io::Error::from(e.kind())))?;
            {
                let mut w = BufWriter::new(tmp.as_file());
                body(&mut w).and_then(|()| w.flush()).map_err(io_err)?;
            }
            tmp.as_file().sync_all().map_err(io_err)?;
            tmp.persist(path).map_err(|e| io_err(e.error))?;
            Ok(())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{write_atomic, Destination};

    #[test]
    fn a_failed_write_leaves_the_previous_output_or_none() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("out.glb");
        let fail = |w: &mut dyn std::io::Write| -> std::io::Result<()> {
            w.write_all(&[7u8; 100_000])?;
            Err(std::io::Error::other("injected failure after 100000 bytes"))
        };
        // No previous file: none afterwards.
        assert!(write_atomic(&Destination::File(target.clone()), &[], fail).is_err());
        assert!(!target.exists());
        // A previous file: intact afterwards.
        std::fs::write(&target, b"previous").unwrap();
        let e = write_atomic(&Destination::File(target.clone()), &[], fail).unwrap_err();
        assert!(e.to_string().contains("injected failure"), "{e}");
        assert_eq!(std::fs::read(&target).unwrap(), b"previous");
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 1, "no temporary file left: {names:?}");
        // An unwritable folder is an error naming the path, not a panic.
        let missing = dir.path().join("no/such/folder/out.glb");
        let e = write_atomic(&Destination::File(missing), &[], |w| w.write_all(b"x")).unwrap_err();
        assert!(e.to_string().contains("no/such/folder"), "{e}");
    }
}
