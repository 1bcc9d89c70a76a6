//! AuvPlant: the REMUS-class AUV vertical-plane dynamics of eq. (1) as an
//! FMI 2.0 Co-Simulation FMU.
//!
//! This crate holds only the variable table ([`variables`]) and the glue
//! between the FMI value store and [`auv_dynamics`]; the FMI machinery is in
//! `fmi2-export`.

pub mod variables;

use auv_dynamics::{ActuatorLimits, Inputs, Integrator, State, StepError, Vehicle, VehicleParams};
use fmi2_export::{FmuModel, Logger, ModelError, StepFailure, Values};
use model_description::FmuInfo;

/// The GUID `build.rs` computed from the generated modelDescription.xml.
pub const GUID: &str = include_str!(concat!(env!("OUT_DIR"), "/guid.txt"));

/// The generated modelDescription.xml (as packaged into the FMU).
pub const MODEL_DESCRIPTION: &str = include_str!(concat!(env!("OUT_DIR"), "/modelDescription.xml"));

/// Value references, resolved from the table at compile time.
#[allow(missing_docs, non_upper_case_globals)]
pub mod vr {
    use super::variables::VARIABLES as T;
    use model_description::BaseType::{Boolean, Real};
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
    pub const W: u32 = vr_of(T, "W", Real);
    pub const B: u32 = vr_of(T, "B", Real);
    pub const m: u32 = vr_of(T, "m", Real);
    pub const Iyy: u32 = vr_of(T, "Iyy", Real);
    pub const xG: u32 = vr_of(T, "xG", Real);
    pub const yG: u32 = vr_of(T, "yG", Real);
    pub const zG: u32 = vr_of(T, "zG", Real);
    pub const xB: u32 = vr_of(T, "xB", Real);
    pub const yB: u32 = vr_of(T, "yB", Real);
    pub const zB: u32 = vr_of(T, "zB", Real);
    pub const X_qq: u32 = vr_of(T, "X_qq", Real);
    pub const X_udot: u32 = vr_of(T, "X_udot", Real);
    pub const X_wq: u32 = vr_of(T, "X_wq", Real);
    pub const X_qdelta: u32 = vr_of(T, "X_qdelta", Real);
    pub const X_ww: u32 = vr_of(T, "X_ww", Real);
    pub const X_wdelta: u32 = vr_of(T, "X_wdelta", Real);
    pub const X_deltadelta: u32 = vr_of(T, "X_deltadelta", Real);
    pub const X_uabsu: u32 = vr_of(T, "X_uabsu", Real);
    pub const Z_qdot: u32 = vr_of(T, "Z_qdot", Real);
    pub const Z_wdot: u32 = vr_of(T, "Z_wdot", Real);
    pub const Z_uq: u32 = vr_of(T, "Z_uq", Real);
    pub const Z_uw: u32 = vr_of(T, "Z_uw", Real);
    pub const Z_uudelta: u32 = vr_of(T, "Z_uudelta", Real);
    pub const Z_wabsw: u32 = vr_of(T, "Z_wabsw", Real);
    pub const Z_qabsq: u32 = vr_of(T, "Z_qabsq", Real);
    pub const M_qdot: u32 = vr_of(T, "M_qdot", Real);
    pub const M_wdot: u32 = vr_of(T, "M_wdot", Real);
    pub const M_uq: u32 = vr_of(T, "M_uq", Real);
    pub const M_uw: u32 = vr_of(T, "M_uw", Real);
    pub const M_uudelta: u32 = vr_of(T, "M_uudelta", Real);
    pub const M_wabsw: u32 = vr_of(T, "M_wabsw", Real);
    pub const M_qabsq: u32 = vr_of(T, "M_qabsq", Real);
    pub const u0: u32 = vr_of(T, "u0", Real);
    pub const w0: u32 = vr_of(T, "w0", Real);
    pub const q0: u32 = vr_of(T, "q0", Real);
    pub const theta0: u32 = vr_of(T, "theta0", Real);
    pub const z0: u32 = vr_of(T, "z0", Real);
    pub const x0: u32 = vr_of(T, "x0", Real);
    pub const limit_actuators: u32 = vr_of(T, "limit_actuators", Boolean);
    pub const delta_max: u32 = vr_of(T, "delta_max", Real);
    pub const F_P_min: u32 = vr_of(T, "F_P_min", Real);
    pub const F_P_max: u32 = vr_of(T, "F_P_max", Real);
    pub const max_substep: u32 = vr_of(T, "max_substep", Real);
}

/// The plant: validated vehicle, integrator, limits and the current state.
#[derive(Clone, Debug)]
pub struct Plant {
    vehicle: Vehicle,
    integrator: Integrator,
    limits: ActuatorLimits,
    state: State,
}

fn vehicle_params(v: &Values) -> VehicleParams {
    let r = |vr| v.real(vr);
    VehicleParams {
        weight: r(vr::W),
        buoyancy: r(vr::B),
        mass: r(vr::m),
        iyy: r(vr::Iyy),
        x_g: r(vr::xG),
        y_g: r(vr::yG),
        z_g: r(vr::zG),
        x_b: r(vr::xB),
        y_b: r(vr::yB),
        z_b: r(vr::zB),
        x_qq: r(vr::X_qq),
        x_udot: r(vr::X_udot),
        x_wq: r(vr::X_wq),
        x_qdelta: r(vr::X_qdelta),
        x_ww: r(vr::X_ww),
        x_wdelta: r(vr::X_wdelta),
        x_deltadelta: r(vr::X_deltadelta),
        x_uabsu: r(vr::X_uabsu),
        z_qdot: r(vr::Z_qdot),
        z_wdot: r(vr::Z_wdot),
        z_uq: r(vr::Z_uq),
        z_uw: r(vr::Z_uw),
        z_uudelta: r(vr::Z_uudelta),
        z_wabsw: r(vr::Z_wabsw),
        z_qabsq: r(vr::Z_qabsq),
        m_qdot: r(vr::M_qdot),
        m_wdot: r(vr::M_wdot),
        m_uq: r(vr::M_uq),
        m_uw: r(vr::M_uw),
        m_uudelta: r(vr::M_uudelta),
        m_wabsw: r(vr::M_wabsw),
        m_qabsq: r(vr::M_qabsq),
    }
}

impl FmuModel for Plant {
    const INFO: &'static FmuInfo = &variables::INFO;
    const GUID: &'static str = GUID;

    fn initialize(v: &Values, _start_time: f64) -> Result<Self, ModelError> {
        let vehicle = Vehicle::new(vehicle_params(v)).map_err(|e| ModelError(e.to_string()))?;
        let limits = if v.boolean(vr::limit_actuators) {
            let (lo, hi) = (v.real(vr::F_P_min), v.real(vr::F_P_max));
            if lo > hi {
                return Err(ModelError(format!(
                    "F_P_min = {lo} is greater than F_P_max = {hi}"
                )));
            }
            ActuatorLimits {
                delta_max: Some(v.real(vr::delta_max)),
                thrust: Some((lo, hi)),
            }
        } else {
            ActuatorLimits::default()
        };
        Ok(Plant {
            vehicle,
            integrator: Integrator::new(v.real(vr::max_substep)),
            limits,
            state: State {
                u: v.real(vr::u0),
                w: v.real(vr::w0),
                q: v.real(vr::q0),
                theta: v.real(vr::theta0),
                z: v.real(vr::z0),
                x: v.real(vr::x0),
            },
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

    fn do_step(&mut self, v: &Values, _t: f64, h: f64, _log: &Logger) -> Result<(), StepFailure> {
        let inputs = self.limits.apply(&Inputs {
            f_p: v.real(vr::F_P),
            delta: v.real(vr::delta),
            z_h: v.real(vr::Z_H),
            m_p: v.real(vr::M_P),
        });
        match self.integrator.step(&self.vehicle, &self.state, &inputs, h) {
            Ok(next) => {
                self.state = next;
                Ok(())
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
