//! AuvThruster: the propulsion chain between the controller's demanded
//! force and the plant's `F_P`, as an FMI 2.0 Co-Simulation FMU
//! ([`auv_devices::thruster`]: rpm loop, first-order motor lag, rpm and
//! thrust limits, open-water `K_T(J)` propeller law).
//!
//! `fmi2DoStep(t, h)` holds `F_demand` and `u` set for `t` over the step and
//! outputs the shaft speed and the thrust at `t + h`; no output depends on
//! an input at the same communication point (`dependencies=""`).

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

pub use fmu_tables::thruster as variables;

use auv_devices::thruster::{Thruster, ThrusterParams};
use fmi2_export::{FmuModel, Logger, ModelError, Setup, StepFailure, StepReport, Values};
use model_description::FmuInfo;

fmi2_export::generated_description!();

/// Value references, resolved from the table at compile time.
#[allow(missing_docs, non_upper_case_globals)]
pub mod vr {
    use super::variables::VARIABLES as T;
    use model_description::BaseType::{Boolean, Real};
    use model_description::vr_of;

    pub const F_demand: u32 = vr_of(T, "F_demand", Real);
    pub const u: u32 = vr_of(T, "u", Real);
    pub const thrust: u32 = vr_of(T, "thrust", Real);
    pub const rpm: u32 = vr_of(T, "rpm", Real);
    pub const rpm_cmd: u32 = vr_of(T, "rpm_cmd", Real);
    // The propeller's value references, emitted by its table.
    pub use super::variables::param_vr::*;
    pub const rpm0: u32 = vr_of(T, "rpm0", Real);
    pub const ideal: u32 = vr_of(T, "ideal", Boolean);
}

/// The FMU model: settings and state.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ThrusterFmu {
    params: ThrusterParams,
    ideal: bool,
    thruster: Thruster,
}

/// The propeller, motor and limits, each field from its row of the table
/// (`variables::read_params`), validated.
fn params(v: &Values) -> Result<ThrusterParams, ModelError> {
    let mut p = ThrusterParams::REMUS;
    variables::read_params(v, &mut p);
    p.validate().map_err(ModelError::model)?;
    Ok(p)
}

impl FmuModel for ThrusterFmu {
    const INFO: &'static FmuInfo = &variables::INFO;
    const GUID: &'static str = GUID;

    fn initialize(v: &Values, _setup: &Setup) -> Result<Self, ModelError> {
        let params = params(v)?;
        let n0 = v.real(vr::rpm0) / 60.0;
        let ideal = v.boolean(vr::ideal);
        let mut thruster = Thruster::new(&params, n0, v.real(vr::u));
        if ideal {
            thruster.thrust = 0.0;
        }
        Ok(ThrusterFmu {
            params,
            ideal,
            thruster,
        })
    }

    fn write_outputs(&self, v: &mut Values) {
        v.set_real(vr::thrust, self.thruster.thrust);
        v.set_real(vr::rpm, self.thruster.n * 60.0);
        v.set_real(vr::rpm_cmd, self.thruster.n_cmd * 60.0);
    }

    fn check_restored(&self, v: &Values) -> Result<(), ModelError> {
        if params(v)? != self.params || v.boolean(vr::ideal) != self.ideal {
            return Err(ModelError::Mismatch("thruster"));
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
        let (demand, u) = (v.real(vr::F_demand), v.real(vr::u));
        if self.ideal {
            self.thruster.thrust = demand;
            return Ok(StepReport::plain());
        }
        let mut next = self.thruster;
        next.step(&self.params, demand, u, h);
        if !(next.n.is_finite() && next.thrust.is_finite()) {
            return Err(StepFailure::Discard(format!(
                "non-finite thruster state (n = {} rev/s, T = {} N) for F_demand = {demand}, \
                 u = {u}; state kept",
                next.n, next.thrust
            )));
        }
        self.thruster = next;
        Ok(StepReport::plain())
    }
}

fmi2_export::export_fmi2!(ThrusterFmu);
