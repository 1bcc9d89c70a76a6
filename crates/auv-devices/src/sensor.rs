//! A sampled measurement channel: a pressure depth sensor or a DVL speed
//! measurement.
//!
//! The channel sees the true value `x` at the end of every communication
//! step. At its sample instants `t_k = t_0 + k / rate` (or at every step end
//! for `rate = 0`) it measures
//!
//! ```text
//! y_k = Q( x(t_k - latency) + bias + sigma * n_k ),   Q(v) = r * round(v / r)
//! ```
//!
//! with `x` held between the step ends it was given (zero-order hold),
//! `n_k` standard normal from [`crate::noise::gaussian`] (counter-based:
//! the same seed gives the same noise whatever the step size), `Q` the
//! quantisation to the resolution `r` (none for `r = 0`); the output holds
//! `y_k` until the next sample. With `sigma = bias = r = latency = rate = 0`
//! the output is the input, bit for bit.

use crate::DeviceError;
use crate::noise::gaussian;
use crate::sampling::SampleClock;
pub use crate::sampling::{MAX_HISTORY, MAX_SAMPLE_INDEX};

/// Channel settings.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ChannelParams {
    /// Standard deviation of the white noise, per sample.
    pub sigma: f64,
    /// Constant bias.
    pub bias: f64,
    /// Quantisation step; 0 for none.
    pub resolution: f64,
    /// Sample rate [Hz]; 0 samples at every communication point.
    pub rate: f64,
    /// Delay from the true value to the measurement [s].
    pub latency: f64,
}

impl ChannelParams {
    /// A perfect channel: the output is the input.
    pub const IDEAL: ChannelParams = ChannelParams {
        sigma: 0.0,
        bias: 0.0,
        resolution: 0.0,
        rate: 0.0,
        latency: 0.0,
    };

    /// A strain-gauge pressure depth sensor of a small AUV (0.1 % of a
    /// 100 m range class): 1 cm noise, 1 cm resolution, 10 Hz, 50 ms.
    pub const PRESSURE_DEPTH: ChannelParams = ChannelParams {
        sigma: 0.01,
        bias: 0.0,
        resolution: 0.01,
        rate: 10.0,
        latency: 0.05,
    };

    /// A 600 kHz-class DVL's forward speed: 5 mm/s noise (0.2 % of 2 m/s
    /// plus 1 mm/s), 1 mm/s resolution, 5 Hz, 0.1 s.
    pub const DVL_SPEED: ChannelParams = ChannelParams {
        sigma: 0.005,
        bias: 0.0,
        resolution: 0.001,
        rate: 5.0,
        latency: 0.1,
    };

    /// The pitch angle of a MEMS-class AHRS (Xsens MTi-class in a small
    /// AUV): 0.1 deg white noise, 50 Hz, no quantisation, latency below a
    /// 10 ms communication step.
    pub const AHRS_PITCH: ChannelParams = ChannelParams {
        sigma: 0.001_745_329_251_994_329_5,
        bias: 0.0,
        resolution: 0.0,
        rate: 50.0,
        latency: 0.0,
    };

    /// The pitch rate of the same AHRS: 0.05 deg/s white noise, 50 Hz.
    pub const AHRS_PITCH_RATE: ChannelParams = ChannelParams {
        sigma: 0.000_872_664_625_997_164_8,
        bias: 0.0,
        resolution: 0.0,
        rate: 50.0,
        latency: 0.0,
    };

    /// Check the settings; `name` prefixes the parameter names in messages.
    pub fn validate(&self, name: &str) -> Result<(), DeviceError> {
        let values = [
            ("sigma", self.sigma),
            ("bias", self.bias),
            ("resolution", self.resolution),
            ("rate", self.rate),
            ("latency", self.latency),
        ];
        for (what, v) in values {
            if !v.is_finite() {
                return Err(DeviceError::NotFinite {
                    name: format!("{what}_{name}"),
                    value: v,
                });
            }
            if what != "bias" && v < 0.0 {
                return Err(DeviceError::Negative {
                    name: format!("{what}_{name}"),
                    value: v,
                });
            }
        }
        Ok(())
    }
}

/// A channel's state.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Channel {
    p: ChannelParams,
    seed: u64,
    stream: u64,
    clock: SampleClock<f64>,
    output: f64,
}

impl Channel {
    /// A channel started at `t0` with true value `x0`; the first sample is
    /// taken at `t0`.
    pub fn new(p: ChannelParams, seed: u64, stream: u64, t0: f64, x0: f64) -> Channel {
        let clock = SampleClock::new(t0, p.rate, p.latency, x0);
        let mut c = Channel {
            p,
            seed,
            stream,
            clock,
            output: x0,
        };
        c.output = c.measure(x0, 0);
        c
    }

    /// The measurement held now.
    pub fn output(&self) -> f64 {
        self.output
    }

    /// Buffered true values.
    pub fn history_len(&self) -> usize {
        self.clock.history_len()
    }

    /// Sample `k` of the true value `x`: bias, noise, quantisation.
    fn measure(&self, x: f64, k: u64) -> f64 {
        let p = &self.p;
        let noise = if p.sigma > 0.0 {
            p.sigma * gaussian(self.seed, self.stream, k)
        } else {
            0.0
        };
        let v = x + p.bias + noise;
        let quantised = p.resolution * (v / p.resolution).round();
        // At magnitudes where v / r overflows, quantisation is moot.
        if p.resolution > 0.0 && quantised.is_finite() {
            quantised
        } else {
            v
        }
    }

    /// Whether a step ending at `t_end` can be taken; checked before
    /// anything changes, so that a refused step leaves the channel as it was.
    pub fn check_step(&self, t_end: f64) -> Result<(), DeviceError> {
        self.clock.check_step(t_end)
    }

    /// The step ending at `t_end` delivered the true value `x_end`
    /// ([`Channel::check_step`] first; nothing changes when it refuses).
    pub fn step(&mut self, t_end: f64, x_end: f64) -> Result<(), DeviceError> {
        if let Some((k, x)) = self.clock.step(t_end, x_end)? {
            self.output = self.measure(x, k);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ideal_channel_is_the_identity_bit_for_bit() {
        let mut c = Channel::new(ChannelParams::IDEAL, 1, 0, 0.0, 3.25);
        assert_eq!(c.output().to_bits(), 3.25f64.to_bits());
        for k in 1..1000 {
            let x = (k as f64 * 0.37).sin() * 20.0;
            c.step(k as f64 * 0.01, x).expect("step");
            assert_eq!(c.output().to_bits(), x.to_bits());
        }
        assert!(c.history_len() <= 2);
    }

    /// Latency, sample-and-hold and quantisation on a ramp x = t.
    #[test]
    fn latency_rate_and_resolution_on_a_ramp() {
        let p = ChannelParams {
            sigma: 0.0,
            bias: 0.5,
            resolution: 0.25,
            rate: 10.0,
            latency: 0.05,
        };
        let mut c = Channel::new(p, 1, 0, 0.0, 0.0);
        let h = 0.01;
        for k in 1..=1000 {
            let t = k as f64 * h;
            c.step(t, t).expect("step");
            // The last sample instant at or before t, the true value there
            // delayed by 50 ms (a ramp sampled at 10 ms steps), plus bias,
            // quantised.
            let t_s = (t * 10.0 + 1e-9).floor() / 10.0;
            let delayed = ((t_s - 0.05) / h + 1e-9).floor().max(0.0) * h;
            let want = 0.25 * ((delayed + 0.5) / 0.25).round();
            assert!(
                (c.output() - want).abs() < 1e-12,
                "t {t}: {} vs {want}",
                c.output()
            );
        }
        assert!(c.history_len() <= 20, "history pruned: {}", c.history_len());
    }

    /// Noise statistics at the sample rate, and the same noise whatever the
    /// communication step.
    #[test]
    fn noise_is_white_at_the_sample_rate_and_step_independent() {
        let p = ChannelParams {
            sigma: 0.02,
            bias: 0.0,
            resolution: 0.0,
            rate: 10.0,
            latency: 0.0,
        };
        let run = |h: f64| {
            let mut c = Channel::new(p, 42, 3, 0.0, 5.0);
            let mut samples = vec![c.output()];
            let n = (1000.0 / h).round() as usize;
            for k in 1..=n {
                let before = c.clock.next();
                c.step(k as f64 * h, 5.0).expect("step");
                if c.clock.next() != before {
                    samples.push(c.output());
                }
            }
            samples
        };
        let a = run(0.01);
        let b = run(0.05);
        assert_eq!(a.len(), 10_001);
        assert_eq!(a, b, "same samples at 10 ms and 50 ms steps");
        let e: Vec<f64> = a.iter().map(|y| y - 5.0).collect();
        let n = e.len() as f64;
        let mean = e.iter().sum::<f64>() / n;
        let sd = (e.iter().map(|v| v * v).sum::<f64>() / n).sqrt();
        assert!(mean.abs() < 4.0 * 0.02 / n.sqrt(), "mean {mean}");
        assert!((sd - 0.02).abs() < 0.02 * 4.0 / (2.0 * n).sqrt(), "sd {sd}");
    }

    #[test]
    fn bad_settings_are_named() {
        let mut p = ChannelParams::PRESSURE_DEPTH;
        p.sigma = -1.0;
        assert!(p.validate("z").unwrap_err().to_string().contains("sigma_z"));
        p.sigma = f64::INFINITY;
        assert!(
            p.validate("z")
                .unwrap_err()
                .to_string()
                .contains("not finite")
        );
        let mut p = ChannelParams::DVL_SPEED;
        p.bias = -0.1;
        p.validate("u").expect("a negative bias is fine");
    }
}
