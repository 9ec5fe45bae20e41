//! The Chan et al. bubble contact law and contact statistics of a scene.
//!
//! - [`law`]: closed form F = 2πσδ/L, L = −W₋₁(−δ/4R̄); energy, stiffness, force ratio.
//! - [`newton`]: the implicit form solved by Newton–Raphson with a safe start.
//! - [`cells`]: periodic cell grid enumerating every (pair, image) within a cutoff.
//! - [`stats`]: coordination, overlaps, forces and the unbalanced force of any scene.

pub mod cells;
pub mod law;
pub mod newton;
pub mod stats;

pub use law::{
    delta_max, energy, force, force_ratio, log_factor, overlap_ratio_at_force_ratio, stiffness, ContactError,
    FORCE_RATIO_MAX, T_MAX,
};
pub use newton::{solve_newton, ContactSolver, NewtonSolution};
pub use stats::{contact_statistics, ContactStats, ForceRatioExceeded, Histogram};
