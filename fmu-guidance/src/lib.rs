//! AuvGuidance: the bottom follower of `auv_control::guidance` as an FMI
//! 2.0 Co-Simulation FMU, between an altimeter (AuvSonar or any other) and
//! the AuvController (`shape_reference = false`, its `z_ref`, `z_ref_dot`,
//! `z_ref_ddot` inputs).
//!
//! `fmi2DoStep(t, h)` advances the estimate and the reference over the
//! step with the inputs set for `t` held; the outputs then hold the values
//! at `t + h`. No output depends on an input at the same communication
//! point. `docs/guidance.md` has the design.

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

pub use fmu_tables::guidance as variables;

use auv_control::guidance::{Guidance, GuidanceInputs, GuidanceParams};
use fmi2_export::{FmuModel, Logger, ModelError, Setup, StepFailure, StepReport, Values};
use model_description::FmuInfo;

fmi2_export::generated_description!();

/// Value references, resolved from the table at compile time.
#[allow(missing_docs, non_upper_case_globals)]
pub mod vr {
    use super::variables::VARIABLES as T;
    use model_description::BaseType::{Boolean, Integer, Real};
    use model_description::vr_of;

    pub const range_down: u32 = vr_of(T, "range_down", Real);
    pub const valid_down: u32 = vr_of(T, "valid_down", Boolean);
    pub const range_forward: u32 = vr_of(T, "range_forward", Real);
    pub const valid_forward: u32 = vr_of(T, "valid_forward", Boolean);
    pub const z: u32 = vr_of(T, "z", Real);
    pub const theta: u32 = vr_of(T, "theta", Real);
    pub const u: u32 = vr_of(T, "u", Real);
    pub const z_ref: u32 = vr_of(T, "z_ref", Real);
    pub const z_ref_dot: u32 = vr_of(T, "z_ref_dot", Real);
    pub const z_ref_ddot: u32 = vr_of(T, "z_ref_ddot", Real);
    pub const seabed_depth_hat: u32 = vr_of(T, "seabed_depth_hat", Real);
    pub const seabed_slope_hat: u32 = vr_of(T, "seabed_slope_hat", Real);
    pub const altitude_hat: u32 = vr_of(T, "altitude_hat", Real);
    pub const mode: u32 = vr_of(T, "mode", Integer);
    // The settings' value references, emitted by their table.
    pub use super::variables::param_vr::*;
}

/// The FMU model: the follower.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GuidanceFmu {
    params: GuidanceParams,
    guidance: Guidance,
}

fn params(v: &Values) -> GuidanceParams {
    let mut p = GuidanceParams::DEFAULT;
    variables::read_params(v, &mut p);
    p
}

fn inputs(v: &Values) -> GuidanceInputs {
    GuidanceInputs {
        down: (v.real(vr::range_down), v.boolean(vr::valid_down)),
        forward: (v.real(vr::range_forward), v.boolean(vr::valid_forward)),
        z: v.real(vr::z),
        theta: v.real(vr::theta),
        u: v.real(vr::u),
    }
}

impl FmuModel for GuidanceFmu {
    const INFO: &'static FmuInfo = &variables::INFO;
    const GUID: &'static str = GUID;

    fn initialize(v: &Values, _setup: &Setup) -> Result<Self, ModelError> {
        let p = params(v);
        let guidance = Guidance::new(p, v.real(vr::z)).map_err(ModelError::model)?;
        Ok(GuidanceFmu {
            params: p,
            guidance,
        })
    }

    fn write_outputs(&self, v: &mut Values) {
        let o = self.guidance.output();
        v.set_real(vr::z_ref, o.z_ref);
        v.set_real(vr::z_ref_dot, o.z_ref_dot);
        v.set_real(vr::z_ref_ddot, o.z_ref_ddot);
        v.set_real(vr::seabed_depth_hat, o.seabed_depth);
        v.set_real(vr::seabed_slope_hat, o.seabed_slope);
        v.set_real(vr::altitude_hat, o.altitude);
        v.set_integer(vr::mode, self.guidance.mode() as i32);
    }

    fn check_restored(&self, v: &Values) -> Result<(), ModelError> {
        if params(v) != self.params {
            return Err(ModelError::Mismatch("guidance"));
        }
        Ok(())
    }

    fn do_step(
        &mut self,
        v: &Values,
        _t: f64,
        h: f64,
        _log: &Logger,
    ) -> Result<StepReport, StepFailure> {
        let inp = inputs(v);
        for (name, x) in [("z", inp.z), ("theta", inp.theta), ("u", inp.u)] {
            if !x.is_finite() {
                return Err(StepFailure::Discard(format!(
                    "input {name} = {x} is not finite"
                )));
            }
        }
        self.guidance.step(h, &inp);
        Ok(StepReport::plain())
    }
}

fmi2_export::export_fmi2!(GuidanceFmu);
