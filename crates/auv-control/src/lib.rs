//! Funnel-based non-singular terminal sliding-mode control of a REMUS-class
//! AUV in the vertical plane, with an extended state estimator (the
//! paper's observer rebuilt as a sampled, latency-compensated extended
//! Kalman filter with the lumped disturbances as states): sections 3-4 of "A Funnel Control based Terminal Sliding Mode Control
//! using a robust observer for AUVs in the vertical plane", corrected where
//! the paper cannot be implemented as printed (`docs/controller.md`).
//!
//! Pure Rust, no FMI types: `fmu-controller` wraps [`Controller`].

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

pub mod controller;
pub mod covariance;
pub mod estimator;
pub mod events;
pub mod funnel;
pub mod guidance;
pub mod model;
pub mod numeric;
pub mod params;
pub mod reaching;
pub mod reference;

pub use controller::{
    ControlError, Controller, ControllerParams, DepthParams, Limits, Measurements, Output,
    References, Resolution, SpeedParams, StepSizeError,
};
pub use estimator::{Channel, DisturbanceModel, Estimator, EstimatorParams, Sensor};
pub use events::ControllerEvent;
pub use funnel::{Funnel, FunnelShape, FunnelValue, Transformed, transform};
pub use model::{HeavePitch, InternalModel, z_ddot, z_dot};
pub use reaching::{ReachingLaw, implicit_magnitude, reach, reach_with_layer};
pub use reference::{ShapedReference, Shaper, ShaperParams};
