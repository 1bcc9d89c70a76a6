//! AuvDepthSensor: the navigation sensors between the plant and the
//! controller (pressure depth, DVL forward speed, AHRS pitch and pitch
//! rate), as an FMI 2.0 Co-Simulation FMU ([`auv_devices::sensor`]).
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

pub use fmu_tables::sensor as variables;

use auv_devices::sensor::{Channel, ChannelParams};
use fmi2_export::{FmuModel, Logger, ModelError, StepFailure, StepReport, Values};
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
    pub const theta_true: u32 = vr_of(T, "theta_true", Real);
    pub const q_true: u32 = vr_of(T, "q_true", Real);
    pub const z_meas: u32 = vr_of(T, "z_meas", Real);
    pub const u_meas: u32 = vr_of(T, "u_meas", Real);
    pub const theta_meas: u32 = vr_of(T, "theta_meas", Real);
    pub const q_meas: u32 = vr_of(T, "q_meas", Real);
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
    pub const sigma_theta: u32 = vr_of(T, "sigma_theta", Real);
    pub const bias_theta: u32 = vr_of(T, "bias_theta", Real);
    pub const resolution_theta: u32 = vr_of(T, "resolution_theta", Real);
    pub const rate_theta: u32 = vr_of(T, "rate_theta", Real);
    pub const latency_theta: u32 = vr_of(T, "latency_theta", Real);
    pub const sigma_q: u32 = vr_of(T, "sigma_q", Real);
    pub const bias_q: u32 = vr_of(T, "bias_q", Real);
    pub const resolution_q: u32 = vr_of(T, "resolution_q", Real);
    pub const rate_q: u32 = vr_of(T, "rate_q", Real);
    pub const latency_q: u32 = vr_of(T, "latency_q", Real);
    pub const seed: u32 = vr_of(T, "seed", Integer);
    pub const ideal: u32 = vr_of(T, "ideal", Boolean);
}

/// One measured signal of the FMU: its name (the suffix of its parameters),
/// its noise stream, its input, its output and its five settings
/// `(sigma, bias, resolution, rate, latency)`.
pub struct ChannelVars {
    /// Suffix of the parameter names.
    pub name: &'static str,
    /// Noise stream (distinct per channel, fixed forever: a seed's noise
    /// stays the same when channels are added).
    pub stream: u64,
    /// The true value.
    pub input: u32,
    /// The measurement.
    pub output: u32,
    /// `sigma`, `bias`, `resolution`, `rate`, `latency`.
    pub settings: [u32; 5],
}

/// The four channels, in the order of [`SensorFmu`]'s arrays: depth (a
/// pressure sensor), forward speed (a DVL), pitch and pitch rate (an AHRS).
pub const CHANNELS: [ChannelVars; 4] = [
    ChannelVars {
        name: "z",
        stream: 1,
        input: vr::z_true,
        output: vr::z_meas,
        settings: [
            vr::sigma_z,
            vr::bias_z,
            vr::resolution_z,
            vr::rate_z,
            vr::latency_z,
        ],
    },
    ChannelVars {
        name: "u",
        stream: 2,
        input: vr::u_true,
        output: vr::u_meas,
        settings: [
            vr::sigma_u,
            vr::bias_u,
            vr::resolution_u,
            vr::rate_u,
            vr::latency_u,
        ],
    },
    ChannelVars {
        name: "theta",
        stream: 3,
        input: vr::theta_true,
        output: vr::theta_meas,
        settings: [
            vr::sigma_theta,
            vr::bias_theta,
            vr::resolution_theta,
            vr::rate_theta,
            vr::latency_theta,
        ],
    },
    ChannelVars {
        name: "q",
        stream: 4,
        input: vr::q_true,
        output: vr::q_meas,
        settings: [
            vr::sigma_q,
            vr::bias_q,
            vr::resolution_q,
            vr::rate_q,
            vr::latency_q,
        ],
    },
];

/// Noise stream of the depth channel.
pub const STREAM_Z: u64 = CHANNELS[0].stream;
/// Noise stream of the speed channel.
pub const STREAM_U: u64 = CHANNELS[1].stream;

/// The FMU model: the four channels, their outputs and the sensor clock.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SensorFmu {
    ideal: bool,
    channels: [Channel; 4],
    clock: f64,
    out: [f64; 4],
}

fn channel_params(v: &Values, c: &ChannelVars) -> Result<ChannelParams, ModelError> {
    let [sigma, bias, resolution, rate, latency] = c.settings.map(|vr| v.real(vr));
    let p = ChannelParams {
        sigma,
        bias,
        resolution,
        rate,
        latency,
    };
    p.validate(c.name).map_err(ModelError::model)?;
    Ok(p)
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
        let seed = Self::seed(v);
        let ideal = v.boolean(vr::ideal);
        let mut params = [ChannelParams::IDEAL; 4];
        for (p, c) in params.iter_mut().zip(&CHANNELS) {
            *p = channel_params(v, c)?;
        }
        let channels: [Channel; 4] = std::array::from_fn(|i| {
            let c = &CHANNELS[i];
            Channel::new(params[i], seed, c.stream, start_time, v.real(c.input))
        });
        let out = std::array::from_fn(|i| {
            if ideal {
                v.real(CHANNELS[i].input)
            } else {
                channels[i].output()
            }
        });
        Ok(SensorFmu {
            ideal,
            channels,
            clock: start_time,
            out,
        })
    }

    fn write_outputs(&self, v: &mut Values) {
        for (c, y) in CHANNELS.iter().zip(self.out) {
            v.set_real(c.output, y);
        }
    }

    fn check_restored(&self, v: &Values) -> Result<(), ModelError> {
        let rebuilt = Self::initialize(v, self.clock)?;
        if rebuilt.ideal != self.ideal || !self.clock.is_finite() {
            return Err(ModelError::Mismatch("sensor"));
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
        let t_end = self.clock + h;
        if self.ideal {
            for (y, c) in self.out.iter_mut().zip(&CHANNELS) {
                *y = v.real(c.input);
            }
        } else {
            // Every check before any channel changes: a refused step keeps
            // the sensor as it was.
            for ch in &self.channels {
                ch.check_step(t_end)
                    .map_err(|e| StepFailure::Discard(e.to_string()))?;
            }
            for ((ch, c), y) in self.channels.iter_mut().zip(&CHANNELS).zip(&mut self.out) {
                ch.step(t_end, v.real(c.input))
                    .map_err(|e| StepFailure::Discard(e.to_string()))?;
                *y = ch.output();
            }
        }
        self.clock = t_end;
        Ok(StepReport::plain())
    }
}

fmi2_export::export_fmi2!(SensorFmu);
