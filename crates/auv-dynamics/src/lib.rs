//! REMUS-class AUV dynamics in the vertical plane: eq. (1)-(9) of
//! "A Funnel Control based Terminal Sliding Mode Control using a robust
//! observer for AUVs in the vertical plane", with Table 1 as defaults.
//!
//! Pure Rust (nalgebra), no FMI types: the FMU crate `fmu-plant` wraps it,
//! the controller crate reuses [`Vehicle::forces`] for its internal model.
//! See `docs/plant-model.md` for the equations and the typo corrections.

// Code reachable from an exported FMI function must not panic on purpose:
// errors are values (statuses at the edge). Enforced by clippy in CI and by
// crates/fmi2-export/tests/no_panics.rs.
#![cfg_attr(
    not(test),
    deny(
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::panic,
        clippy::todo,
        clippy::unimplemented,
        clippy::unreachable
    )
)]

pub mod integrate;
pub mod limits;
pub mod model;
pub mod params;
pub mod trim;

pub use integrate::{Integrator, StateBounds, StepError, rk4};
pub use limits::ActuatorLimits;
pub use model::{Inputs, ParamError, State, Vehicle, inertia_matrix};
pub use params::{ParameterKind, VehicleParams};
pub use trim::{Trim, TrimError, eigenvalues, level_trim, state_jacobian};
