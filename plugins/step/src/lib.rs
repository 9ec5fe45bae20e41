//! foamexport-step (being written): no exporter registered yet, so `--format step` reports
//! "not available yet".

use foamexport_api::{Exporter, Reader};

/// The exporters this crate provides.
pub fn exporters() -> Vec<Box<dyn Exporter>> {
    Vec::new()
}

/// The readers this crate provides.
pub fn readers() -> Vec<Box<dyn Reader>> {
    Vec::new()
}
