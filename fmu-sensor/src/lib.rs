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

use auv_devices::sensor::Channel;
use fmi2_export::{FmuModel, Logger, ModelError, Setup, StepFailure, StepReport, Values};
use model_description::FmuInfo;
use variables::SensorSettings;

fmi2_export::generated_description!();

/// Value references, resolved from the table at compile time.
#[allow(missing_docs, non_upper_case_globals)]
pub mod vr {
    use super::variables::VARIABLES as T;
    use model_description::BaseType::Real;
    use model_description::vr_of;

    pub const z_true: u32 = vr_of(T, "z_true", Real);
    pub const u_true: u32 = vr_of(T, "u_true", Real);
    pub const theta_true: u32 = vr_of(T, "theta_true", Real);
    pub const q_true: u32 = vr_of(T, "q_true", Real);
    pub const z_meas: u32 = vr_of(T, "z_meas", Real);
    pub const u_meas: u32 = vr_of(T, "u_meas", Real);
    pub const theta_meas: u32 = vr_of(T, "theta_meas", Real);
    pub const q_meas: u32 = vr_of(T, "q_meas", Real);
    // The settings' value references, emitted by their table.
    pub use super::variables::param_vr::*;
}

/// One measured signal of the FMU: its name (the suffix of its parameters),
/// its noise stream, its input and its output (its settings are
/// `SensorSettings::channels`, bound by the parameter table).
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
}

/// The four channels, in the order of [`SensorFmu`]'s arrays: depth (a
/// pressure sensor), forward speed (a DVL), pitch and pitch rate (an AHRS).
pub const CHANNELS: [ChannelVars; 4] = [
    ChannelVars {
        name: "z",
        stream: 1,
        input: vr::z_true,
        output: vr::z_meas,
    },
    ChannelVars {
        name: "u",
        stream: 2,
        input: vr::u_true,
        output: vr::u_meas,
    },
    ChannelVars {
        name: "theta",
        stream: 3,
        input: vr::theta_true,
        output: vr::theta_meas,
    },
    ChannelVars {
        name: "q",
        stream: 4,
        input: vr::q_true,
        output: vr::q_meas,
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

/// The settings, each field from its row of the table
/// (`variables::read_params`), every channel validated.
fn settings(v: &Values) -> Result<SensorSettings, ModelError> {
    let mut s = variables::SensorSettings::DEFAULT;
    variables::read_params(v, &mut s);
    for (p, c) in s.channels.iter().zip(&CHANNELS) {
        p.validate(c.name).map_err(ModelError::model)?;
    }
    Ok(s)
}

impl FmuModel for SensorFmu {
    const INFO: &'static FmuInfo = &variables::INFO;
    const GUID: &'static str = GUID;

    fn initialize(v: &Values, setup: &Setup) -> Result<Self, ModelError> {
        let start_time = setup.start_time;
        let s = settings(v)?;
        // The Integer parameter's bits, so every seed is distinct.
        let seed = u64::from(s.seed as u32);
        let (ideal, params) = (s.ideal, s.channels);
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
        let rebuilt = Self::initialize(v, &Setup::at(self.clock))?;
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
