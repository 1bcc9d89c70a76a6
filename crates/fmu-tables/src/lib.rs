//! The variable tables of the project's FMUs, one module (and one cargo
//! feature) per FMU. Each table is the single source of its FMU's runtime
//! value store, of the `modelDescription.xml` its `build.rs` generates and
//! of its documentation tables (`cargo xtask docs`): the FMU crate, its build
//! script and xtask all depend on this crate instead of compiling the file
//! three times. The tables hold no FMI types beyond the descriptions of
//! `model-description`.

// Linked into the FMUs: no explicit panics (a const-evaluated check fails
// the build, not a call).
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

#[cfg(feature = "controller")]
pub mod controller;
#[cfg(feature = "guidance")]
pub mod guidance;
#[cfg(feature = "plant")]
pub mod plant;
#[cfg(feature = "sensor")]
pub mod sensor;
#[cfg(feature = "sonar")]
pub mod sonar;
#[cfg(test)]
mod testing;
#[cfg(feature = "thruster")]
pub mod thruster;
