//! The short human summary printed on stderr after a run (silent with `-q`).

use crate::report::Report;

/// Print what was made, measured and checked.
pub fn print(report: &Report) {
    for c in report.checks() {
        eprintln!(
            "{} {} {}: {}",
            if c.passed { "PASS" } else { "FAIL" },
            c.name,
            c.file.display(),
            c.message
        );
    }
}
