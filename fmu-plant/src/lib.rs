//! AuvPlant: the REMUS-class AUV vertical-plane dynamics of eq. (1) as an
//! FMI 2.0 Co-Simulation FMU.
//!
//! This crate holds only the variable table ([`variables`]) and the glue
//! between the FMI value store and [`auv_dynamics`]; the FMI machinery is in
//! `fmi2-export`.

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

pub use fmu_tables::plant as variables;

use auv_dynamics::{ActuatorLimits, Inputs, Integrator, State, StepError, Vehicle};
use fmi2_export::{FmuModel, Logger, ModelError, Setup, StepFailure, StepReport, Values};
use model_description::FmuInfo;

fmi2_export::generated_description!();

/// Value references, resolved from the table at compile time.
#[allow(missing_docs, non_upper_case_globals)]
pub mod vr {
    use super::variables::VARIABLES as T;
    use model_description::BaseType::Real;
    use model_description::vr_of;

    pub const F_P: u32 = vr_of(T, "F_P", Real);
    pub const delta: u32 = vr_of(T, "delta", Real);
    pub const Z_H: u32 = vr_of(T, "Z_H", Real);
    pub const M_P: u32 = vr_of(T, "M_P", Real);
    pub const u: u32 = vr_of(T, "u", Real);
    pub const w: u32 = vr_of(T, "w", Real);
    pub const q: u32 = vr_of(T, "q", Real);
    pub const theta: u32 = vr_of(T, "theta", Real);
    pub const z: u32 = vr_of(T, "z", Real);
    pub const x: u32 = vr_of(T, "x", Real);
    pub const m: u32 = vr_of(T, "m", Real);
    pub const X_udot: u32 = vr_of(T, "X_udot", Real);
    // The settings' value references, emitted by their table.
    pub use super::variables::param_vr::*;
}

/// The plant: validated vehicle, integrator, limits and the current state.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Plant {
    vehicle: Vehicle,
    integrator: Integrator,
    limits: ActuatorLimits,
    state: State,
}

impl FmuModel for Plant {
    const INFO: &'static FmuInfo = &variables::INFO;
    const GUID: &'static str = GUID;

    fn initialize(v: &Values, _setup: &Setup) -> Result<Self, ModelError> {
        let params = vehicle_params::vehicle_params(variables::VARIABLES, |vr| v.real(vr))
            .map_err(ModelError::model)?;
        let vehicle = Vehicle::new(params).map_err(ModelError::model)?;
        let mut s = variables::PlantSettings::DEFAULT;
        variables::read_params(v, &mut s);
        let limits = if s.limit_actuators {
            if s.f_p_min > s.f_p_max {
                return Err(ModelError::Order {
                    lower: ("F_P_min", s.f_p_min),
                    upper: ("F_P_max", s.f_p_max),
                });
            }
            ActuatorLimits {
                delta_max: Some(s.delta_max),
                thrust: Some((s.f_p_min, s.f_p_max)),
            }
        } else {
            ActuatorLimits::default()
        };
        Ok(Plant {
            vehicle,
            integrator: Integrator::new(s.max_substep),
            limits,
            state: s.initial,
        })
    }

    fn write_outputs(&self, v: &mut Values) {
        let s = &self.state;
        v.set_real(vr::u, s.u);
        v.set_real(vr::w, s.w);
        v.set_real(vr::q, s.q);
        v.set_real(vr::theta, s.theta);
        v.set_real(vr::z, s.z);
        v.set_real(vr::x, s.x);
    }

    fn check_restored(&self, v: &Values) -> Result<(), ModelError> {
        // The model must be the one these parameters build, and its state sane.
        let rebuilt = Self::initialize(v, &Setup::at(0.0))?;
        if rebuilt.vehicle != self.vehicle
            || rebuilt.limits != self.limits
            || rebuilt.integrator != self.integrator
        {
            return Err(ModelError::Mismatch("model"));
        }
        match self.integrator.bounds.violation(&self.state) {
            Some((name, value, bound)) => Err(ModelError::StateOutOfBounds { name, value, bound }),
            None => Ok(()),
        }
    }

    fn do_step(
        &mut self,
        v: &Values,
        _t: f64,
        h: f64,
        _log: &Logger,
    ) -> Result<StepReport, StepFailure> {
        let inputs = self.limits.apply(&Inputs {
            f_p: v.real(vr::F_P),
            delta: v.real(vr::delta),
            z_h: v.real(vr::Z_H),
            m_p: v.real(vr::M_P),
        });
        match self.integrator.step(&self.vehicle, &self.state, &inputs, h) {
            Ok(next) => {
                self.state = next;
                Ok(StepReport::plain())
            }
            Err(e @ (StepError::Runaway { .. } | StepError::TooManySubsteps { .. })) => {
                Err(StepFailure::Discard(e.to_string()))
            }
            Err(e @ (StepError::BadInput(..) | StepError::BadStepSize(_))) => {
                Err(StepFailure::Error(e.to_string()))
            }
        }
    }
}

fmi2_export::export_fmi2!(Plant);
