//! All-or-nothing output: every file of a run is first written to a temporary file in its
//! target directory, and only renamed into place once every exporter and check succeeded. A
//! failed run therefore leaves neither a partial file nor a half-updated set of outputs.

use crate::PluginError;
use std::io::Write;
use std::path::{Path, PathBuf};

/// One output written to a temporary file, waiting to be renamed to `target`.
#[derive(Debug)]
pub struct PendingFile {
    target: PathBuf,
    temp: tempfile::NamedTempFile,
}

impl PendingFile {
    /// Create a temporary file next to `target` (same directory, so the final rename is
    /// atomic) and fill it with `write`.
    pub fn write_with<F>(target: &Path, write: F) -> Result<Self, PluginError>
    where
        F: FnOnce(&mut dyn Write) -> std::io::Result<()>,
    {
        let dir = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let mut builder = tempfile::Builder::new();
        builder.prefix(".foamexport-").suffix(".part");
        // Outputs are ordinary user files, not secrets: rw-r--r-- rather than tempfile's 0600.
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            builder.permissions(std::fs::Permissions::from_mode(0o644));
        }
        let temp = builder
            .tempfile_in(&dir)
            .map_err(|e| PluginError::io(target, e))?;
        {
            let mut w = std::io::BufWriter::new(temp.as_file());
            write(&mut w).map_err(|e| PluginError::io(target, e))?;
            w.flush().map_err(|e| PluginError::io(target, e))?;
        }
        Ok(Self {
            target: target.to_path_buf(),
            temp,
        })
    }

    /// Create from bytes.
    pub fn from_bytes(target: &Path, bytes: &[u8]) -> Result<Self, PluginError> {
        Self::write_with(target, |w| w.write_all(bytes))
    }

    /// Path the file will get once committed.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Path of the temporary file (for checks that run before commit).
    pub fn temp_path(&self) -> &Path {
        self.temp.path()
    }

    /// Rename into place.
    pub fn commit(self) -> Result<PathBuf, PluginError> {
        let target = self.target;
        self.temp
            .persist(&target)
            .map_err(|e| PluginError::io(&target, e.error))?;
        Ok(target)
    }
}

/// The outputs of one run; dropped without [`OutputSet::commit`], every temporary file is
/// deleted.
#[derive(Debug, Default)]
pub struct OutputSet {
    files: Vec<PendingFile>,
}

impl OutputSet {
    /// Empty set.
    pub fn new() -> Self {
        Self::default()
    }

    /// Add a written file.
    pub fn push(&mut self, f: PendingFile) {
        self.files.push(f);
    }

    /// The pending files, in the order they were added.
    pub fn files(&self) -> &[PendingFile] {
        &self.files
    }

    /// Rename every file into place, in order; returns the final paths.
    pub fn commit(self) -> Result<Vec<PathBuf>, PluginError> {
        self.files.into_iter().map(PendingFile::commit).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dropped_set_leaves_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("a.txt");
        {
            let mut set = OutputSet::new();
            set.push(PendingFile::from_bytes(&target, b"x").unwrap());
        }
        assert!(!target.exists());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }

    #[test]
    fn committed_set_renames() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("a.txt");
        let mut set = OutputSet::new();
        set.push(PendingFile::from_bytes(&target, b"hello").unwrap());
        set.commit().unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"hello");
    }

    #[cfg(unix)]
    #[test]
    fn committed_files_are_world_readable() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("a.txt");
        PendingFile::from_bytes(&target, b"x").unwrap().commit().unwrap();
        assert_eq!(
            std::fs::metadata(&target).unwrap().permissions().mode() & 0o777,
            0o644
        );
    }

    #[test]
    fn unwritable_directory_is_an_io_error_naming_the_path() {
        let target = Path::new("/nonexistent-dir-foamexport/x.txt");
        let e = PendingFile::from_bytes(target, b"x").unwrap_err();
        assert!(e.to_string().contains("/nonexistent-dir-foamexport/x.txt"), "{e}");
    }
}
