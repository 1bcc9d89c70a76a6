//! Devices between the AUV controller and the plant, pure Rust (no FMI
//! types): the propulsion chain from a demanded force to delivered thrust
//! ([`thruster`]), the sampled, noisy depth and speed measurements
//! ([`sensor`]), and a two-beam sonar altimeter ([`sonar`]) over a seabed
//! profile ([`seabed`]). The FMU crates `fmu-thruster` and `fmu-sensor`
//! wrap the first two; `docs/devices.md` and `docs/sonar.md` give the
//! equations and the default values.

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

pub mod error;
pub mod noise;
pub mod sampling;
pub mod seabed;
pub mod sensor;
pub mod sonar;
pub mod thruster;

pub use error::DeviceError;
