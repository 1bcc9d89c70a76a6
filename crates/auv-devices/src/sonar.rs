//! A two-beam sonar altimeter (`docs/sonar.md`): a downward beam and a
//! forward-down beam, each a cone fixed to the body, ranging to the first
//! return from the seabed ([`crate::seabed`]), with blanking and maximum
//! range, noise of a fixed part plus a fraction of the range, resolution,
//! a ping rate and latency, seeded dropouts and multipath spikes. Seeded
//! counter-based noise: the same run whatever the step size or master.

use crate::DeviceError;
use crate::noise::{gaussian, uniform};
use crate::sampling::SampleClock;
use crate::seabed::{Profile, first_return};

/// One beam: its axis and its cone.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BeamParams {
    /// Tilt of the axis from the body's z axis toward its x axis
    /// (forward) [rad]: 0 looks straight down the body.
    pub angle: f64,
    /// Half-width of the cone [rad].
    pub half_width: f64,
}

/// What an altimeter reports when it has no echo.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum NoEcho {
    /// Range 0 (e.g. Tritech PA500, Kongsberg 1007 in their default mode).
    Zero = 0,
    /// The maximum range (e.g. Teledyne Benthos PSA-916, many DVL
    /// altitude outputs).
    MaxRange = 1,
}

impl From<i32> for NoEcho {
    fn from(index: i32) -> Self {
        if index == 0 {
            NoEcho::Zero
        } else {
            NoEcho::MaxRange
        }
    }
}

/// The one declaration of the sonar's settings, as an X-macro (the grammar
/// of the `parameter-tree` crate): `sonar_parameter_table!(callback, {
/// head })` expands to `callback! { { head } tree }`, here into
/// [`SonarParams`] and [`SonarParams::SURVEY_ALTIMETER`], in `fmu-tables`
/// into AuvSonar's parameters. Adding a setting is one row; the rows are in
/// modelDescription order.
#[macro_export]
#[rustfmt::skip]
macro_rules! sonar_parameter_table {
    ($callback:path, { $($head:tt)* }) => {
        $callback! { { $($head)* }
            /// The sonar's settings, shared by its two beams.
            #[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
            pub struct SonarParams {
                // --- the beams ------------------------------------------------------
                /// The downward beam and the forward-down beam (3 deg half-width,
                /// the forward one tilted 45 deg).
                beams: [BeamParams; 2] {
                    [0] {
                        angle = 0.0 => real angle_down "Downward beam: tilt from the body's z axis toward its x axis (forward)" .unit("rad").display("deg").range(-1.5, 1.5);
                        half_width = 0.052_359_877_559_829_88 /* 3 deg */ => real half_width_down "Downward beam: half-width of its cone" .unit("rad").display("deg").range(0.0, 1.5);
                    }
                    [1] {
                        angle = core::f64::consts::FRAC_PI_4 => real angle_forward "Forward beam: tilt from the body's z axis toward its x axis (forward)" .unit("rad").display("deg").range(-1.5, 1.5);
                        half_width = 0.052_359_877_559_829_88 => real half_width_forward "Forward beam: half-width of its cone" .unit("rad").display("deg").range(0.0, 1.5);
                    }
                }
                // --- the measurement -------------------------------------------------
                /// Blanking distance: nearer returns are not seen [m].
                range_min: f64 = 0.5 => real range_min "Blanking distance: nearer returns are not seen" .unit("m").range(0.0, 1e3);
                /// Maximum range [m].
                range_max: f64 = 50.0 => real range_max "Maximum range" .unit("m").range(1e-3, 1e4);
                /// Range resolution (quantisation step; 0: none) [m].
                resolution: f64 = 0.02 => real resolution "Range resolution (quantisation step; 0: none)" .unit("m").range(0.0, 10.0);
                /// Fixed part of the noise standard deviation [m].
                sigma: f64 = 0.02 => real sigma "Range noise: fixed part of the standard deviation per ping" .unit("m").range(0.0, 100.0);
                /// Part of the noise standard deviation proportional to the range.
                sigma_rel: f64 = 0.002 => real sigma_rel "Range noise: part of the standard deviation proportional to the range" .range(0.0, 1.0);
                /// Ping rate [Hz] (0: every communication point).
                rate: f64 = 10.0 => real rate "Ping rate, pings at start time + k / rate (0: every communication point)" .unit("1/s").range(0.0, 1e4);
                /// From the ping to its output [s].
                latency: f64 = 0.05 => real latency "From the ping to its output" .unit("s").range(0.0, 100.0);
                /// What a beam reports without an echo.
                no_echo: NoEcho = NoEcho::Zero => integer no_echo "Range reported without an echo: 0 = zero, 1 = range_max (valid_* = false either way)" .int_range(0, 1);
                /// Probability that a ping returns no echo although the seabed is in
                /// range (aeration, soft sediment).
                dropout: f64 = 0.01 => real dropout "Probability that a ping has no echo although the seabed is in range" .range(0.0, 1.0);
                /// Probability of a spurious return (multipath, fish, bubbles).
                spike_probability: f64 = 0.0 => real spike_probability "Probability of a spurious return (multipath, fish, bubbles)" .range(0.0, 1.0);
                /// Size of a spurious return: the range is off by `+/- (0.5..1) x`
                /// this [m].
                spike_size: f64 = 2.0 => real spike_size "A spurious return is off by +/- 0.5 to 1 times this" .unit("m").range(0.0, 1e3);
                /// Start of an echo outage: no ping has an echo in `[outage_start,
                /// outage_start + outage_duration)` (aeration in a passing wake, a
                /// patch of soft mud; for lost-echo tests) [s].
                outage_start: f64 = 0.0 => real outage_start "Start of an echo outage: no ping has an echo for outage_duration (a wake, soft mud; for lost-echo tests)" .unit("s").range(-1e9, 1e9);
                /// Length of the outage (0: none) [s].
                outage_duration: f64 = 0.0 => real outage_duration "Length of the echo outage (0: none)" .unit("s").range(0.0, 1e9);
            }
            /// A 500 kHz-class survey altimeter (Tritech PA500-class: 6 deg
            /// conical beam, 0.5-50 m, 10 Hz) with a second transducer tilted
            /// 45 deg forward, as on survey AUVs' obstacle-avoidance sonars; 2 cm
            /// resolution, noise 2 cm + 0.2 % of range, 50 ms latency, 1 % dropouts,
            /// no spikes.
            pub const SURVEY_ALTIMETER;
        }
    };
}

sonar_parameter_table!(parameter_tree::parameter_structs, {});

impl SonarParams {
    /// Check the settings (names are the FMU's parameter names).
    pub fn validate(&self) -> Result<(), DeviceError> {
        let named = [
            ("angle_down", self.beams[0].angle),
            ("half_width_down", self.beams[0].half_width),
            ("angle_forward", self.beams[1].angle),
            ("half_width_forward", self.beams[1].half_width),
            ("range_min", self.range_min),
            ("range_max", self.range_max),
            ("resolution", self.resolution),
            ("sigma", self.sigma),
            ("sigma_rel", self.sigma_rel),
            ("rate", self.rate),
            ("latency", self.latency),
            ("dropout", self.dropout),
            ("spike_probability", self.spike_probability),
            ("spike_size", self.spike_size),
            ("outage_duration", self.outage_duration),
            ("outage_start", self.outage_start),
        ];
        for (name, value) in named {
            if !value.is_finite() {
                return Err(DeviceError::NotFinite {
                    name: name.into(),
                    value,
                });
            }
        }
        // Everything after the beam angles is >= 0 but the outage start.
        for (name, value) in named.into_iter().skip(4).take(11) {
            if value < 0.0 {
                return Err(DeviceError::Negative {
                    name: name.into(),
                    value,
                });
            }
        }
        if self.range_max <= self.range_min {
            return Err(DeviceError::Range {
                name: "range_max".into(),
                value: self.range_max,
                range: (self.range_min, f64::INFINITY),
            });
        }
        for (name, value) in [
            ("dropout", self.dropout),
            ("spike_probability", self.spike_probability),
        ] {
            if value > 1.0 {
                return Err(DeviceError::Range {
                    name: name.into(),
                    value,
                    range: (0.0, 1.0),
                });
            }
        }
        Ok(())
    }
}

/// The vehicle's pose in the vertical plane.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Pose {
    /// Horizontal position [m].
    pub x: f64,
    /// Depth, positive down [m].
    pub z: f64,
    /// Pitch, positive nose up [rad].
    pub theta: f64,
}

/// One beam's output.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Reading {
    /// Slant range, or the no-echo value [m].
    pub range: f64,
    /// An echo was received.
    pub valid: bool,
}

/// Noise streams: Gaussian range noise, dropout, spike, spike sign;
/// beam `i` uses `STREAMS[j] + i`.
const STREAMS: [u64; 4] = [11, 21, 31, 41];

/// The sonar's state: settings, seabed, schedule and the held readings.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Sonar {
    p: SonarParams,
    seabed: Profile,
    seed: u64,
    clock: SampleClock<Pose>,
    t0: f64,
    out: [Reading; 2],
}

/// The axis of a beam from the downward vertical, positive forward: the
/// body's z axis is `(sin theta, cos theta)` in (x, z-down), so a beam
/// tilted by `angle` toward the body's x axis points at `angle + theta`.
pub fn beam_axis(beam: &BeamParams, theta: f64) -> f64 {
    beam.angle + theta
}

/// The true slant range of `beam` at `pose`: the first return inside its
/// cone, if within `range_max` (blanking not applied). Searched over the
/// seabed's polyline in windows that hold every point of the cone out to a
/// reach, from [`first_reach`] growing fourfold up to `range_max`: a return
/// found within a reach is the first (every nearer point of the cone was in
/// the window), so the result is that of the whole range's window.
pub fn true_range(
    seabed: &Profile,
    beam: &BeamParams,
    range_max: f64,
    pose: &Pose,
) -> Result<Option<f64>, DeviceError> {
    let axis = beam_axis(beam, pose.theta);
    let right_angle = std::f64::consts::FRAC_PI_2;
    let (sin_lo, sin_hi) = (
        (axis - beam.half_width)
            .clamp(-right_angle, right_angle)
            .sin(),
        (axis + beam.half_width)
            .clamp(-right_angle, right_angle)
            .sin(),
    );
    let mut reach =
        first_reach(seabed.depth_at(pose.x) - pose.z, axis, beam.half_width).min(range_max);
    loop {
        // The cone from the transducer out to `reach`.
        let (a, b) = (
            pose.x + (reach * sin_lo).min(0.0) - 1e-6,
            pose.x + (reach * sin_hi).max(0.0) + 1e-6,
        );
        let r = first_return(
            seabed.polyline(a, b)?,
            (pose.x, pose.z),
            axis,
            beam.half_width,
            reach,
        );
        if r.is_some() || reach >= range_max {
            return Ok(r);
        }
        reach = (4.0 * reach).min(range_max);
    }
}

/// The first reach [`true_range`] searches: a tenth beyond the slant range
/// of the cone's edge nearest the vertical over a flat seabed at the
/// altitude `altitude` under the vehicle (the edge's angle capped at 70
/// deg), plus 0.5 m; a seabed that falls away ahead takes a wider window.
pub fn first_reach(altitude: f64, axis: f64, half_width: f64) -> f64 {
    let nearest = (axis.abs() - half_width).clamp(0.0, 70f64.to_radians());
    1.1 * altitude.abs() / nearest.cos() + 0.5
}

impl Sonar {
    /// A sonar started at `t0` at `pose`; the first ping is at `t0`.
    pub fn new(
        p: SonarParams,
        seabed: Profile,
        seed: u64,
        t0: f64,
        pose: Pose,
    ) -> Result<Sonar, DeviceError> {
        p.validate()?;
        seabed.validate()?;
        let no_echo = Reading {
            range: 0.0,
            valid: false,
        };
        let mut s = Sonar {
            p,
            seabed,
            seed,
            clock: SampleClock::new(t0, p.rate, p.latency, pose),
            t0,
            out: [no_echo; 2],
        };
        s.out = [s.measure(0, &pose, 0, t0)?, s.measure(1, &pose, 0, t0)?];
        Ok(s)
    }

    /// The held readings: downward beam, forward beam.
    pub fn readings(&self) -> [Reading; 2] {
        self.out
    }

    /// The seabed.
    pub fn seabed(&self) -> &Profile {
        &self.seabed
    }

    /// The true altitude at `pose`: the depth under the vehicle of the
    /// seabed the beams see, minus its depth (truth, for plots; not a
    /// measurement).
    pub fn altitude(&self, pose: &Pose) -> Result<f64, DeviceError> {
        Ok(self.seabed.surface_at(pose.x)? - pose.z)
    }

    /// The exact reading of beam `i` at `pose` (the ideal sonar): the true
    /// range, valid when an echo is within `[range_min, range_max]`.
    pub fn exact(&self, i: usize, pose: &Pose) -> Result<Reading, DeviceError> {
        let r = true_range(&self.seabed, &self.p.beams[i], self.p.range_max, pose)?;
        Ok(self.reading(r.filter(|r| *r >= self.p.range_min)))
    }

    fn reading(&self, range: Option<f64>) -> Reading {
        match range {
            Some(range) => Reading { range, valid: true },
            None => Reading {
                range: match self.p.no_echo {
                    NoEcho::Zero => 0.0,
                    NoEcho::MaxRange => self.p.range_max,
                },
                valid: false,
            },
        }
    }

    /// Ping `k` (at `t_k`) of beam `i` at `pose`: outage, blanking,
    /// dropout, noise, spike, resolution, range limits.
    fn measure(&self, i: usize, pose: &Pose, k: u64, t_k: f64) -> Result<Reading, DeviceError> {
        let p = &self.p;
        let stream = |j: usize| STREAMS[j] + i as u64;
        let outage = t_k >= p.outage_start && t_k < p.outage_start + p.outage_duration;
        let range = if outage {
            None
        } else {
            true_range(&self.seabed, &p.beams[i], p.range_max, pose)?
        };
        let Some(r) = range else {
            return Ok(self.reading(None));
        };
        if r < p.range_min || uniform(self.seed, stream(1), k) <= p.dropout {
            return Ok(self.reading(None));
        }
        let mut v = r + (p.sigma + p.sigma_rel * r) * gaussian(self.seed, stream(0), k);
        if uniform(self.seed, stream(2), k) <= p.spike_probability {
            let u = uniform(self.seed, stream(3), k);
            let sign = if u <= 0.5 { -1.0 } else { 1.0 };
            v += sign * p.spike_size * (0.5 + (2.0 * u).fract() * 0.5);
        }
        if p.resolution > 0.0 {
            v = p.resolution * (v / p.resolution).round();
        }
        let in_range = v >= p.range_min && v <= p.range_max;
        Ok(self.reading(in_range.then_some(v)))
    }

    /// Whether a step ending at `t_end` can be taken (nothing changes).
    pub fn check_step(&self, t_end: f64) -> Result<(), DeviceError> {
        self.clock.check_step(t_end)
    }

    /// The step ending at `t_end` brought the vehicle to `pose`.
    pub fn step(&mut self, t_end: f64, pose: Pose) -> Result<(), DeviceError> {
        // Measure first, then commit: a refused step leaves the sonar as it was.
        let out = match self.clock.due(t_end, pose)? {
            Some((k, seen)) => {
                let t_k = if self.p.rate > 0.0 {
                    self.t0 + k as f64 / self.p.rate
                } else {
                    t_end
                };
                Some([
                    self.measure(0, &seen, k, t_k)?,
                    self.measure(1, &seen, k, t_k)?,
                ])
            }
            None => None,
        };
        self.clock.step(t_end, pose)?;
        if let Some(out) = out {
            self.out = out;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const FLAT: Profile = Profile::Flat { depth: 25.0 };

    fn quiet() -> SonarParams {
        SonarParams {
            resolution: 0.0,
            sigma: 0.0,
            sigma_rel: 0.0,
            dropout: 0.0,
            ..SonarParams::SURVEY_ALTIMETER
        }
    }

    /// Level at 5 m altitude: the down beam reads 5 m, the 45 deg beam
    /// 5 / cos(45 deg - 3 deg); pitched nose-up by 10 deg the down beam
    /// reads 5 / cos(10 deg - 3 deg).
    #[test]
    fn flat_seabed_geometry() {
        let pose = Pose {
            x: 0.0,
            z: 20.0,
            theta: 0.0,
        };
        let s = Sonar::new(quiet(), FLAT, 1, 0.0, pose).unwrap();
        let [down, fwd] = s.readings();
        let beta = 3f64.to_radians();
        assert!(down.valid && (down.range - 5.0).abs() < 1e-9);
        assert!((fwd.range - 5.0 / (45f64.to_radians() - beta).cos()).abs() < 1e-9);
        let th = 10f64.to_radians();
        let r = s.exact(0, &Pose { theta: th, ..pose }).unwrap();
        assert!((r.range - 5.0 / (th - beta).cos()).abs() < 1e-9);
        assert_eq!(s.altitude(&pose), Ok(5.0));
    }

    #[test]
    fn no_echo_conventions_and_blanking() {
        let deep = Pose {
            x: 0.0,
            z: -40.0,
            theta: 0.0,
        };
        let s = Sonar::new(quiet(), FLAT, 1, 0.0, deep).unwrap();
        assert_eq!(
            s.readings()[0],
            Reading {
                range: 0.0,
                valid: false
            }
        );
        let p = SonarParams {
            no_echo: NoEcho::MaxRange,
            ..quiet()
        };
        let s = Sonar::new(p, FLAT, 1, 0.0, deep).unwrap();
        assert_eq!(s.readings()[0].range, 50.0);
        let close = Pose {
            z: 24.8,
            ..Pose::default()
        };
        assert!(!s.exact(0, &close).unwrap().valid, "inside the blanking");
    }

    /// Noise of the stated size at the ping rate, dropouts at their rate,
    /// and the same pings at 10 ms and 50 ms steps.
    #[test]
    fn noise_dropouts_and_step_independence() {
        let p = SonarParams {
            resolution: 0.0,
            dropout: 0.1,
            ..SonarParams::SURVEY_ALTIMETER
        };
        let pose = Pose {
            x: 0.0,
            z: 20.0,
            theta: 0.0,
        };
        let run = |h: f64| {
            let mut s = Sonar::new(p, FLAT, 7, 0.0, pose).unwrap();
            let mut pings = Vec::new();
            let n = (500.0 / h).round() as usize;
            for k in 1..=n {
                let before = s.clock.next();
                s.step(k as f64 * h, pose).unwrap();
                if s.clock.next() != before {
                    pings.push(s.readings()[0]);
                }
            }
            pings
        };
        let a = run(0.01);
        assert_eq!(a, run(0.05));
        assert_eq!(a.len(), 5000);
        let valid: Vec<f64> = a.iter().filter(|r| r.valid).map(|r| r.range).collect();
        let drop = 1.0 - valid.len() as f64 / a.len() as f64;
        assert!((drop - 0.1).abs() < 0.015, "dropouts {drop}");
        let sd = (valid.iter().map(|r| (r - 5.0).powi(2)).sum::<f64>() / valid.len() as f64).sqrt();
        let want = 0.02 + 0.002 * 5.0;
        assert!((sd - want).abs() < 0.05 * want, "sd {sd} vs {want}");
    }

    #[test]
    fn spikes_are_off_by_their_size() {
        let p = SonarParams {
            spike_probability: 0.05,
            ..quiet()
        };
        let pose = Pose {
            x: 0.0,
            z: 20.0,
            theta: 0.0,
        };
        let mut s = Sonar::new(p, FLAT, 3, 0.0, pose).unwrap();
        let mut off = Vec::new();
        for k in 1..=20_000 {
            s.step(k as f64 * 0.1, pose).unwrap();
            let e = s.readings()[0].range - 5.0;
            if e.abs() > 1e-9 {
                off.push(e);
            }
        }
        let frac = off.len() as f64 / 20_000.0;
        assert!((frac - 0.05).abs() < 0.006, "spike fraction {frac}");
        assert!(
            off.iter().all(|e| (1.0..=2.0).contains(&e.abs())),
            "spike sizes"
        );
        let up = off.iter().filter(|e| **e > 0.0).count() as f64 / off.len() as f64;
        assert!((up - 0.5).abs() < 0.08, "both signs: {up}");
    }

    #[test]
    fn bad_settings_are_named() {
        let mut p = SonarParams::SURVEY_ALTIMETER;
        p.range_max = 0.2;
        assert!(p.validate().unwrap_err().to_string().contains("range_max"));
        let mut p = SonarParams::SURVEY_ALTIMETER;
        p.dropout = 1.5;
        assert!(p.validate().unwrap_err().to_string().contains("dropout"));
        let mut p = SonarParams::SURVEY_ALTIMETER;
        p.sigma = f64::NAN;
        assert!(p.validate().unwrap_err().to_string().contains("sigma"));
    }
}
