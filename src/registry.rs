//! The plugin registry: exporters by `--format` name and file suffix, readers by file,
//! external plugins `foamexport-X` on PATH (the cargo/git subcommand convention).
//!
//! Adding a built-in format is one crate under `plugins/` and one line in
//! [`Registry::builtin`].

use foamexport_api::{Exporter, PluginError, Reader};
use std::path::{Path, PathBuf};

/// Formats the CLI knows by name whose plugin crates are not in this build yet.
const PLANNED: &[&str] = &["stl", "step", "geo"];

/// What a `--format` name resolves to.
pub enum Resolved<'a> {
    /// A plugin compiled into this binary.
    Builtin(&'a dyn Exporter),
    /// An executable `foamexport-NAME` found on PATH.
    External { name: String, program: PathBuf },
}

/// Every exporter and reader this binary knows.
pub struct Registry {
    exporters: Vec<Box<dyn Exporter>>,
    readers: Vec<Box<dyn Reader>>,
}

impl Registry {
    /// The built-in plugins: one line per plugin crate.
    pub fn builtin() -> Self {
        let mut r = Registry {
            exporters: Vec::new(),
            readers: Vec::new(),
        };
        r.add(foamexport_text::exporters(), foamexport_text::readers());
        r.add(foamexport_stl::exporters(), foamexport_stl::readers());
        r.add(foamexport_step::exporters(), foamexport_step::readers());
        r.add(foamexport_geo::exporters(), foamexport_geo::readers());
        r.add(foamexport_openfoam::exporters(), foamexport_openfoam::readers());
        r
    }

    fn add(&mut self, exporters: Vec<Box<dyn Exporter>>, readers: Vec<Box<dyn Reader>>) {
        self.exporters.extend(exporters);
        self.readers.extend(readers);
    }

    /// Names of the built-in exporters, in registry order.
    pub fn exporter_names(&self) -> Vec<&'static str> {
        self.exporters.iter().map(|e| e.name()).collect()
    }

    /// Resolve a `--format` name: built-in, then "not available yet", then PATH.
    pub fn resolve(&self, name: &str) -> Result<Resolved<'_>, PluginError> {
        if let Some(e) = self.exporters.iter().find(|e| e.name() == name) {
            return Ok(Resolved::Builtin(e.as_ref()));
        }
        if let Some(program) = find_on_path(&format!("foamexport-{name}")) {
            return Ok(Resolved::External {
                name: name.to_string(),
                program,
            });
        }
        if PLANNED.contains(&name) {
            return Err(PluginError::NotAvailable(name.to_string()));
        }
        Err(PluginError::BadInput(format!(
            "unknown format '{name}': built-in formats are {}; no executable 'foamexport-{name}' on PATH",
            self.exporter_names().join(", ")
        )))
    }

    /// The exporter that wrote `file`, by the longest matching suffix.
    pub fn exporter_for_file(&self, file: &Path) -> Option<&dyn Exporter> {
        let name = file.file_name()?.to_string_lossy().to_string();
        self.exporters
            .iter()
            .filter_map(|e| {
                e.suffixes()
                    .iter()
                    .filter(|s| name.ends_with(*s))
                    .map(|s| s.len())
                    .max()
                    .map(|len| (len, e.as_ref()))
            })
            .max_by_key(|(len, _)| *len)
            .map(|(_, e)| e)
    }

    /// The first reader (in registry order) that accepts `path`.
    pub fn reader_for(&self, path: &Path) -> Result<&dyn Reader, PluginError> {
        let head = read_head(path)?;
        self.readers
            .iter()
            .find(|r| r.accepts(path, &head))
            .map(|r| r.as_ref())
            .ok_or_else(|| PluginError::in_file(path, "", "no reader for this file"))
    }
}

/// First 4 KiB of a file, for readers that sniff content.
fn read_head(path: &Path) -> Result<Vec<u8>, PluginError> {
    use std::io::Read;
    let mut f = std::fs::File::open(path).map_err(|e| PluginError::io(path, e))?;
    let mut buf = vec![0u8; 4096];
    let mut n = 0;
    loop {
        let k = f.read(&mut buf[n..]).map_err(|e| PluginError::io(path, e))?;
        if k == 0 {
            break;
        }
        n += k;
        if n == buf.len() {
            break;
        }
    }
    buf.truncate(n);
    Ok(buf)
}

/// Search PATH for an executable file called `program`.
pub fn find_on_path(program: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|dir| dir.join(program))
        .find(|p| is_executable(p))
}

#[cfg(unix)]
fn is_executable(p: &Path) -> bool {
    use std::os::unix::fs::PermissionsExt;
    p.metadata()
        .map(|m| m.is_file() && m.permissions().mode() & 0o111 != 0)
        .unwrap_or(false)
}

#[cfg(not(unix))]
fn is_executable(p: &Path) -> bool {
    p.is_file()
}
