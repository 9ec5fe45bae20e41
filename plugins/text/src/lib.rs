//! foamexport-text: the text and JSON sphere lists (writers, readers, checks) and the bridge
//! readers for SVPGen and plain `x y z r` lists. (Being written.)

use foamexport_api::{Exporter, Reader};

/// The exporters this crate provides.
pub fn exporters() -> Vec<Box<dyn Exporter>> {
    Vec::new()
}

/// The readers this crate provides.
pub fn readers() -> Vec<Box<dyn Reader>> {
    Vec::new()
}
