//! AuvDepthSensor: the pressure depth sensor and the DVL speed measurement
//! between the plant and the controller, as an FMI 2.0 Co-Simulation FMU
//! ([`auv_devices::sensor`]).
//!
//! `fmi2DoStep(t, h)` takes the true values set before the step as the
//! values at the end of the step, `t + h` (a Gauss-Seidel master that steps
//! the sensor after the plant hands it exactly those), samples at the
//! channel's sample instants in `(t, t + h]` and holds the last sample. With
//! `ideal = true` or every channel setting 0 the outputs equal the inputs
//! bit for bit, so the loop equals a direct plant-controller connection.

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

pub mod variables;

use auv_devices::sensor::{Channel, ChannelParams};
use fmi2_export::{FmuModel, Logger, ModelError, StepFailure, Values};
use model_description::FmuInfo;

fmi2_export::generated_description!();

/// Value references, resolved from the table at compile time.
#[allow(missing_docs, non_upper_case_globals)]
pub mod vr {
    use super::variables::VARIABLES as T;
    use model_description::BaseType::{Boolean, Integer, Real};
    use model_description::vr_of;

    pub const z_true: u32 = vr_of(T, "z_true", Real);
    pub const u_true: u32 = vr_of(T, "u_true", Real);
    pub const z_meas: u32 = vr_of(T, "z_meas", Real);
    pub const u_meas: u32 = vr_of(T, "u_meas", Real);
    pub const sigma_z: u32 = vr_of(T, "sigma_z", Real);
    pub const bias_z: u32 = vr_of(T, "bias_z", Real);
    pub const resolution_z: u32 = vr_of(T, "resolution_z", Real);
    pub const rate_z: u32 = vr_of(T, "rate_z", Real);
    pub const latency_z: u32 = vr_of(T, "latency_z", Real);
    pub const sigma_u: u32 = vr_of(T, "sigma_u", Real);
    pub const bias_u: u32 = vr_of(T, "bias_u", Real);
    pub const resolution_u: u32 = vr_of(T, "resolution_u", Real);
    pub const rate_u: u32 = vr_of(T, "rate_u", Real);
    pub const latency_u: u32 = vr_of(T, "latency_u", Real);
    pub const seed: u32 = vr_of(T, "seed", Integer);
    pub const ideal: u32 = vr_of(T, "ideal", Boolean);
}

/// Noise stream of the depth channel.
pub const STREAM_Z: u64 = 1;
/// Noise stream of the speed channel.
pub const STREAM_U: u64 = 2;

/// The FMU model: both channels and the sensor clock.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SensorFmu {
    ideal: bool,
    z: Channel,
    u: Channel,
    clock: f64,
    z_out: f64,
    u_out: f64,
}

fn channel(v: &Values, vrs: [u32; 5], name: &str) -> Result<ChannelParams, ModelError> {
    let [sigma, bias, resolution, rate, latency] = vrs.map(|vr| v.real(vr));
    let p = ChannelParams {
        sigma,
        bias,
        resolution,
        rate,
        latency,
    };
    p.validate(name).map_err(ModelError)?;
    Ok(p)
}

fn channels(v: &Values) -> Result<(ChannelParams, ChannelParams), ModelError> {
    Ok((
        channel(
            v,
            [
                vr::sigma_z,
                vr::bias_z,
                vr::resolution_z,
                vr::rate_z,
                vr::latency_z,
            ],
            "z",
        )?,
        channel(
            v,
            [
                vr::sigma_u,
                vr::bias_u,
                vr::resolution_u,
                vr::rate_u,
                vr::latency_u,
            ],
            "u",
        )?,
    ))
}

impl SensorFmu {
    fn seed(v: &Values) -> u64 {
        // The Integer parameter's bits, so every seed is distinct.
        u64::from(v.integer(vr::seed) as u32)
    }
}

impl FmuModel for SensorFmu {
    const INFO: &'static FmuInfo = &variables::INFO;
    const GUID: &'static str = GUID;

    fn initialize(v: &Values, start_time: f64) -> Result<Self, ModelError> {
        let (pz, pu) = channels(v)?;
        let seed = Self::seed(v);
        let (z0, u0) = (v.real(vr::z_true), v.real(vr::u_true));
        let z = Channel::new(pz, seed, STREAM_Z, start_time, z0);
        let u = Channel::new(pu, seed, STREAM_U, start_time, u0);
        let ideal = v.boolean(vr::ideal);
        Ok(SensorFmu {
            ideal,
            z_out: if ideal { z0 } else { z.output() },
            u_out: if ideal { u0 } else { u.output() },
            z,
            u,
            clock: start_time,
        })
    }

    fn write_outputs(&self, v: &mut Values) {
        v.set_real(vr::z_meas, self.z_out);
        v.set_real(vr::u_meas, self.u_out);
    }

    fn check_restored(&self, v: &Values) -> Result<(), ModelError> {
        let rebuilt = Self::initialize(v, self.clock)?;
        if rebuilt.ideal != self.ideal || !self.clock.is_finite() {
            return Err(ModelError(
                "sensor does not match its parameter values".into(),
            ));
        }
        Ok(())
    }

    fn do_step(&mut self, v: &Values, _t: f64, h: f64, _log: &Logger) -> Result<(), StepFailure> {
        let (z, u) = (v.real(vr::z_true), v.real(vr::u_true));
        let t_end = self.clock + h;
        if self.ideal {
            (self.z_out, self.u_out) = (z, u);
        } else {
            // Both checks before either channel changes: a refused step keeps
            // the sensor as it was.
            self.z.check_step(t_end).map_err(StepFailure::Discard)?;
            self.u.check_step(t_end).map_err(StepFailure::Discard)?;
            self.z.step(t_end, z).map_err(StepFailure::Discard)?;
            self.u.step(t_end, u).map_err(StepFailure::Discard)?;
            (self.z_out, self.u_out) = (self.z.output(), self.u.output());
        }
        self.clock = t_end;
        Ok(())
    }
}

fmi2_export::export_fmi2!(SensorFmu);
