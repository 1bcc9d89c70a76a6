//! AuvController: the funnel-based NTSM speed and depth laws with their
//! estimator, an extended Kalman filter with the lumped disturbances and a
//! model error as states (`auv-control`, `docs/controller.md` §3), as an
//! FMI 2.0 Co-Simulation FMU.
//!
//! Discrete-time at the communication step: `fmi2DoStep(t, h)` reads the
//! inputs set for `t`, computes the commands, holds them over `[t, t + h]`
//! and predicts the estimator over that interval; the outputs then hold
//! the commands until the next step. No output depends on an input at the
//! same communication point (`dependencies=""`): connect the controller
//! before the plant in a Gauss-Seidel master for a zero-delay sampled loop;
//! a Jacobi master adds one communication step of delay.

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

pub use fmu_tables::controller as variables;

use auv_control::{Controller, ControllerParams, Measurements, Output, References};
use fmi2_export::{FmuModel, Logger, ModelError, Setup, StepFailure, StepReport, Values};
use model_description::FmuInfo;

fmi2_export::generated_description!();

/// Value references, resolved from the table at compile time.
#[allow(missing_docs, non_upper_case_globals)]
pub mod vr {
    use super::variables::VARIABLES as T;
    use model_description::BaseType::{Boolean, Integer, Real};
    use model_description::vr_of;

    pub const u: u32 = vr_of(T, "u", Real);
    pub const z: u32 = vr_of(T, "z", Real);
    pub const u_ref: u32 = vr_of(T, "u_ref", Real);
    pub const u_ref_dot: u32 = vr_of(T, "u_ref_dot", Real);
    pub const z_ref: u32 = vr_of(T, "z_ref", Real);
    pub const z_ref_dot: u32 = vr_of(T, "z_ref_dot", Real);
    pub const z_ref_ddot: u32 = vr_of(T, "z_ref_ddot", Real);
    pub const theta_meas: u32 = vr_of(T, "theta_meas", Real);
    pub const q_meas: u32 = vr_of(T, "q_meas", Real);
    pub const u_valid: u32 = vr_of(T, "u_valid", Boolean);
    pub const z_valid: u32 = vr_of(T, "z_valid", Boolean);
    pub const F_P: u32 = vr_of(T, "F_P", Real);
    pub const delta: u32 = vr_of(T, "delta", Real);
    pub const w_hat: u32 = vr_of(T, "w_hat", Real);
    pub const q_hat: u32 = vr_of(T, "q_hat", Real);
    pub const theta_hat: u32 = vr_of(T, "theta_hat", Real);
    pub const z_dot_hat: u32 = vr_of(T, "z_dot_hat", Real);
    pub const u_hat: u32 = vr_of(T, "u_hat", Real);
    pub const z_hat: u32 = vr_of(T, "z_hat", Real);
    pub const z_d: u32 = vr_of(T, "z_d", Real);
    pub const e_u: u32 = vr_of(T, "e_u", Real);
    pub const funnel_u: u32 = vr_of(T, "funnel_u", Real);
    pub const e_z: u32 = vr_of(T, "e_z", Real);
    pub const funnel_z: u32 = vr_of(T, "funnel_z", Real);
    pub const depth_active: u32 = vr_of(T, "depth_active", Boolean);
    pub const funnel_breaches: u32 = vr_of(T, "funnel_breaches", Integer);
    pub const recoveries: u32 = vr_of(T, "recoveries", Integer);
    // The parameters' value references, emitted by their table.
    pub use super::variables::param_vr::*;
}

/// The FMU model: the controller, its clock and its last output.
///
/// The controller's time is the start time plus the sum of the step sizes,
/// not the master's `currentCommunicationPoint` (checked to agree within
/// 1e-9 by the export layer): masters compute communication points
/// differently (`k h`, `t += h`, integer nanoseconds) and differ in the last
/// bits, and the sliding-mode observer's `sgn` would turn such differences
/// into visible ones. With the same step sizes every master then gets
/// bit-identical results.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct ControllerFmu {
    controller: Controller,
    clock: f64,
    out: Output,
    /// The last step size `Controller::check_step` accepted (the parameters
    /// are fixed after initialisation, so the check depends on `h` alone);
    /// NaN before the first step and after a restore.
    #[serde(skip, default = "not_checked")]
    checked_step: f64,
}

fn not_checked() -> f64 {
    f64::NAN
}

/// The controller's parameters: the internal vehicle model (Table 1,
/// `vehicle-params`) and every other field from its row of the table
/// (`variables::read_params`).
fn params(v: &Values) -> Result<ControllerParams, ModelError> {
    let vehicle = vehicle_params::vehicle_params(variables::VARIABLES, |vr| v.real(vr))
        .map_err(ModelError::model)?;
    let mut p = ControllerParams {
        vehicle,
        ..ControllerParams::DEFAULT
    };
    variables::read_params(v, &mut p);
    if p.limits.f_p_min > p.limits.f_p_max {
        return Err(ModelError::Order {
            lower: ("F_P_min", p.limits.f_p_min),
            upper: ("F_P_max", p.limits.f_p_max),
        });
    }
    Ok(p)
}

fn measurements(v: &Values) -> Measurements {
    Measurements {
        u: v.real(vr::u),
        z: v.real(vr::z),
        theta: v.real(vr::theta_meas),
        q: v.real(vr::q_meas),
        u_valid: v.boolean(vr::u_valid),
        z_valid: v.boolean(vr::z_valid),
    }
}

fn references(v: &Values) -> References {
    References {
        u: v.real(vr::u_ref),
        u_dot: v.real(vr::u_ref_dot),
        z: v.real(vr::z_ref),
        z_dot: v.real(vr::z_ref_dot),
        z_ddot: v.real(vr::z_ref_ddot),
    }
}

/// The Real parameters whose values differ from their start values, as
/// `" (parameters changed from their defaults: a = 1, b = 2)"`, so that a
/// failed design (observer gain, trim) names what the user changed.
fn changed_parameters(v: &Values) -> String {
    use model_description::{Causality, VarType, value_reference};
    let changed: Vec<String> = variables::VARIABLES
        .iter()
        .enumerate()
        .filter(|(_, var)| var.causality == Causality::Parameter)
        .filter_map(|(index, var)| match var.ty {
            VarType::Real {
                start: Some(start), ..
            } => {
                let value = v.real(value_reference(variables::VARIABLES, index));
                (value.to_bits() != start.to_bits()).then(|| format!("{} = {value:e}", var.name))
            }
            _ => None,
        })
        .collect();
    if changed.is_empty() {
        String::new()
    } else {
        format!(
            " (parameters changed from their defaults: {})",
            changed.join(", ")
        )
    }
}

impl FmuModel for ControllerFmu {
    const INFO: &'static FmuInfo = &variables::INFO;
    const GUID: &'static str = GUID;

    fn initialize(v: &Values, setup: &Setup) -> Result<Self, ModelError> {
        let start_time = setup.start_time;
        for (name, vr) in [("u_valid", vr::u_valid), ("z_valid", vr::z_valid)] {
            if !v.boolean(vr) {
                return Err(ModelError::MissingAtStart {
                    name,
                    why: "the observer starts from a first measurement of u and z",
                });
            }
        }
        let p = params(v)?;
        let (m, r) = (measurements(v), references(v));
        let controller = Controller::new(p, &m, &r, start_time).map_err(|e| ModelError::Model {
            source: Box::new(e),
            context: changed_parameters(v),
        })?;
        // The outputs at the start: the command the controller would apply at
        // t0 with these inputs, computed on a copy so that the first
        // fmi2DoStep arms the funnels with the inputs it actually gets (a
        // master may change them between initialisation and the first step).
        let out = controller
            .clone()
            .command(start_time, p.design_step, &m, &r);
        Ok(ControllerFmu {
            controller,
            clock: start_time,
            out,
            checked_step: not_checked(),
        })
    }

    fn write_outputs(&self, v: &mut Values) {
        let o = &self.out;
        v.set_real(vr::F_P, o.f_p);
        v.set_real(vr::delta, o.delta);
        v.set_real(vr::w_hat, o.w_hat);
        v.set_real(vr::q_hat, o.q_hat);
        v.set_real(vr::theta_hat, o.theta_hat);
        v.set_real(vr::z_dot_hat, o.z_dot_hat);
        v.set_real(vr::u_hat, o.u_hat);
        v.set_real(vr::z_hat, o.z_hat);
        v.set_real(vr::z_d, o.z_d);
        v.set_real(vr::e_u, o.e_u);
        v.set_real(vr::funnel_u, o.funnel_u);
        v.set_real(vr::e_z, o.e_z);
        v.set_real(vr::funnel_z, o.funnel_z);
        v.set_boolean(vr::depth_active, o.depth_active);
        v.set_integer(
            vr::funnel_breaches,
            i32::try_from(o.breaches).unwrap_or(i32::MAX),
        );
        v.set_integer(
            vr::recoveries,
            i32::try_from(o.recoveries).unwrap_or(i32::MAX),
        );
    }

    fn check_restored(&self, v: &Values) -> Result<(), ModelError> {
        if self.controller.params() != &params(v)? {
            return Err(ModelError::Mismatch("controller"));
        }
        if !self.controller.estimator().is_finite() {
            return Err(ModelError::NotFinite("estimator state"));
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
        if h.to_bits() != self.checked_step.to_bits() {
            self.controller
                .check_step(h)
                .map_err(|e| StepFailure::Discard(e.to_string()))?;
            self.checked_step = h;
        }
        let m = measurements(v);
        let r = references(v);
        self.out = self.controller.step(self.clock, h, &m, &r);
        self.clock += h;
        let mut report = StepReport::plain();
        for e in self.controller.take_events() {
            let text = e.to_string();
            if e.is_recovery() {
                report.warnings.push(text);
            } else {
                report.events.push(text);
            }
        }
        Ok(report)
    }
}

fmi2_export::export_fmi2!(ControllerFmu);
