//! Funnel-based non-singular terminal sliding-mode control of a REMUS-class
//! AUV in the vertical plane, with an extended super-twisting observer:
//! sections 3-4 of "A Funnel Control based Terminal Sliding Mode Control
//! using a robust observer for AUVs in the vertical plane", corrected where
//! the paper cannot be implemented as printed (`docs/controller.md`).
//!
//! Pure Rust, no FMI types: `fmu-controller` wraps [`Controller`].

pub mod controller;
pub mod funnel;
pub mod model;
pub mod observer;
pub mod reaching;
pub mod reference;

pub use controller::{
    ControlError, Controller, ControllerParams, DepthParams, Limits, Measurements, Output,
    References, SpeedParams,
};
pub use funnel::{Funnel, FunnelShape, FunnelValue, Transformed, transform};
pub use model::{HeavePitch, InternalModel, z_ddot, z_dot};
pub use observer::{Observer, ObserverParams, OperatingPoint, reconstruction_gain};
pub use reaching::{ReachingLaw, implicit_magnitude, reach};
pub use reference::{ShapedReference, Shaper, ShaperParams};
