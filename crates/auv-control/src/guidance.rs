//! Bottom following (`docs/guidance.md`): from an altimeter's downward and
//! forward-down slant ranges to a depth reference `z_ref`, `z_ref'`,
//! `z_ref''` that keeps the vehicle at `altitude_ref` above the seabed and
//! that the depth law can track (bounded rate and acceleration).
//!
//! 1. Each valid range becomes a seabed point: a cone's first return from
//!    a locally planar seabed rising `g` per metre comes from the direction
//!    inside the cone closest to the seabed's normal `atan g`: `psi' =
//!    clamp(atan g, psi - w, psi + w)` (`psi = angle + theta`), at `depth =
//!    z + r cos psi'`, `ahead = r sin psi'` (for a flat seabed: the cone's
//!    edge nearest the vertical). The depth under the vehicle is then
//!    `depth + g ahead`.
//! 2. An estimator of the seabed depth under the vehicle `d` and its rise
//!    per metre `g` (slope `atan g`): `d' = -g x'` between pings with
//!    `x' = u cos theta`, corrected toward each measurement: with both
//!    beams at `k_depth`, the slope measured from the two beams' points at
//!    `k_slope`; with one beam at `k_path`, the slope from the innovation
//!    `e = d_m - d` along the path (`g' = -k_path^2 e / (4 x')`, a critically
//!    damped observer in distance). A measurement farther than `gate` from
//!    the prediction is rejected, unless the rejections last `gate_time` (a
//!    real step of the seabed: the estimate restarts there); a forward point
//!    that far off the predicted plane is used from its second consecutive
//!    ping (a spike is one ping; rough seabed and obstacles last).
//! 3. The target `r = d - altitude_ref` (with the forward beam: the
//!    shallower of that and of the seabed ahead less `preview_margin`), its
//!    rate `r' = -g x'`, bounded to `[0, depth_max]`; echo lost: hold the depth; lost
//!    longer than `dropout_timeout`: climb to `depth_safe`.
//! 4. The reference: `z_ref'' = clamp(w^2 (r - z_ref) + 2 w (r' - z_ref'),
//!    +/-accel_max)`, `|z_ref'| <= rate_max`, integrated exactly per step
//!    (trapezoid for the position), so `z_ref'` is the derivative of `z_ref`.

/// One beam's geometry, as the sonar mounts it.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BeamGeometry {
    /// Tilt from the body's z axis toward its x axis [rad].
    pub angle: f64,
    /// Half-width of the cone [rad].
    pub half_width: f64,
}

/// The one declaration of the bottom follower's settings, as an X-macro
/// (the grammar of the `parameter-tree` crate):
/// `guidance_parameter_table!(callback! { head })` expands to `callback! {
/// { head } tree }`, here into [`GuidanceParams`] and its `DEFAULT`, in
/// `fmu-tables` into AuvGuidance's parameters. Adding a setting is one
/// row; the rows are in modelDescription order.
#[macro_export]
#[rustfmt::skip]
macro_rules! guidance_parameter_table {
    ($callback:path, { $($head:tt)* }) => {
        $callback! { { $($head)* }
            /// The bottom follower's settings.
            #[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
            pub struct GuidanceParams {
                // --- what to fly ---------------------------------------------------
                /// Altitude to keep [m].
                altitude_ref: f64 = 5.0 => real altitude_ref "Altitude to keep above the seabed" .unit("m").range(0.1, 1e3);
                /// Never closer to the seabed than this: the target is at least this
                /// high above the seabed under and ahead of the vehicle [m].
                altitude_min: f64 = 2.0 => real altitude_min "Never closer: the target clears the seabed under and ahead by at least this" .unit("m").range(0.0, 1e3);
                /// Deepest reference [m].
                depth_max: f64 = 100.0 => real depth_max "Deepest reference" .unit("m").range(0.0, 1e5);
                /// Depth to climb to when the echo is lost for `dropout_timeout` [m].
                depth_safe: f64 = 2.0 => real depth_safe "Depth to climb to when the echo is lost longer than dropout_timeout" .unit("m").range(0.0, 1e5);
                /// Largest `|z_ref'|` [m/s].
                rate_max: f64 = 0.8 => real rate_max "Largest depth rate of the reference" .unit("m/s").range(1e-3, 10.0);
                /// Largest `|z_ref''|` [m/s^2].
                accel_max: f64 = 0.15 => real accel_max "Largest depth acceleration of the reference" .unit("m/s2").range(1e-4, 10.0);
                /// Bandwidth `w` of the reference (critically damped) [rad/s].
                bandwidth: f64 = 0.5 => real bandwidth "Bandwidth of the (critically damped) reference" .unit("1/s").range(1e-3, 100.0);
                // --- the beams (as the sonar mounts them) --------------------------
                /// The downward and the forward beam (AuvSonar's default beams:
                /// 3 deg half-width, the forward one tilted 45 deg).
                beams: [BeamGeometry; 2] {
                    [0] {
                        angle = 0.0 => real angle_down "Downward beam: tilt from the body's z axis toward its x axis (as AuvSonar's angle_down)" .unit("rad").display("deg").range(-1.5, 1.5);
                        half_width = 0.052_359_877_559_829_88 => real half_width_down "Downward beam: half-width of its cone" .unit("rad").display("deg").range(0.0, 1.5);
                    }
                    [1] {
                        angle = core::f64::consts::FRAC_PI_4 => real angle_forward "Forward beam: tilt from the body's z axis toward its x axis" .unit("rad").display("deg").range(-1.5, 1.5);
                        half_width = 0.052_359_877_559_829_88 => real half_width_forward "Forward beam: half-width of its cone" .unit("rad").display("deg").range(0.0, 1.5);
                    }
                }
                /// Use the forward beam for preview (the target also clears the seabed
                /// ahead) and for the slope.
                use_forward: bool = true => boolean use_forward "Use the forward beam: preview (the target also clears the seabed ahead) and slope";
                /// The preview acts only when the seabed ahead rises more than this
                /// above the estimated plane [m]: a few standard deviations of the
                /// forward beam's noise, so that the noise of single pings (the
                /// minimum of a noisy sample is biased up) does not move the target.
                preview_margin: f64 = 0.1 => real preview_margin "The preview acts only when the seabed ahead rises more than this above the estimated plane (about 3 standard deviations of the forward beam's noise)" .unit("m").range(0.0, 1e3);
                /// Ranges at or below this are no echo (an altimeter reporting 0) [m].
                range_valid_min: f64 = 0.01 => real range_valid_min "Ranges at or below this are no echo (an altimeter that reports 0)" .unit("m").range(0.0, 1e4);
                /// Ranges at or above this are no echo (one reporting its maximum) [m].
                range_valid_max: f64 = 50.0 => real range_valid_max "Ranges at or above this are no echo (one that reports its maximum range)" .unit("m").range(1e-3, 1e5);
                // --- the seabed estimate -------------------------------------------
                /// Rejection distance of a measurement from the prediction [m].
                gate: f64 = 1.0 => real gate "A measurement farther than this from the prediction is rejected (multipath)" .unit("m").range(1e-3, 1e3);
                /// Rejections lasting this long are a real change: accepted [s].
                gate_time: f64 = 0.5 => real gate_time "Rejections lasting this long are a real change of the seabed: accepted" .unit("s").range(0.0, 100.0);
                /// Echo lost this long: climb to `depth_safe` [s].
                dropout_timeout: f64 = 10.0 => real dropout_timeout "Echo lost this long: climb to depth_safe" .unit("s").range(1e-3, 1e4);
                /// Correction rate of the seabed depth estimate with both beams [1/s]
                /// (one beam: `k_path`).
                k_depth: f64 = 1.0 => real k_depth "Correction rate of the seabed depth estimate with both beams" .unit("1/s").range(1e-3, 1e3);
                /// Correction rate of the slope estimate from both beams [1/s].
                k_slope: f64 = 0.5 => real k_slope "Correction rate of the slope estimate" .unit("1/s").range(0.0, 1e3);
                /// Bandwidth of the one-beam observer of depth and slope along the
                /// path (no forward echo, or a single-beam altimeter) [1/s]: its depth
                /// correction rate, the slope's following from the innovation.
                k_path: f64 = 2.0 => real k_path "Bandwidth of the one-beam observer of depth and slope along the path (no forward echo, or a single-beam altimeter)" .unit("1/s").range(1e-3, 1e3);
                /// Largest slope the estimate takes [rad].
                slope_max: f64 = core::f64::consts::FRAC_PI_6 => real slope_max "Largest slope the estimate takes" .unit("rad").display("deg").range(0.0, 1.5);
            }
            /// The defaults (`docs/guidance.md`): 5 m altitude, never closer than
            /// 2 m, the AuvSonar's default beams, 0.8 m/s and 0.15 m/s^2 (what the
            /// vehicle flies at 2 m/s without saturating its fin), preview on.
            pub const DEFAULT;
        }
    };
}

guidance_parameter_table!(parameter_tree::parameter_structs, {});

impl GuidanceParams {
    /// Check the settings (names are the FMU's parameter names).
    pub fn validate(&self) -> Result<(), GuidanceError> {
        let positive = [
            ("altitude_ref", self.altitude_ref),
            ("rate_max", self.rate_max),
            ("accel_max", self.accel_max),
            ("bandwidth", self.bandwidth),
            ("gate", self.gate),
            ("dropout_timeout", self.dropout_timeout),
            ("k_depth", self.k_depth),
            ("k_path", self.k_path),
            ("range_valid_max", self.range_valid_max),
        ];
        for (name, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(GuidanceError::NotPositive { name, value });
            }
        }
        for (name, value) in [
            ("altitude_min", self.altitude_min),
            ("gate_time", self.gate_time),
            ("preview_margin", self.preview_margin),
            ("k_slope", self.k_slope),
            ("range_valid_min", self.range_valid_min),
            ("slope_max", self.slope_max),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(GuidanceError::Negative { name, value });
            }
        }
        if self.altitude_min > self.altitude_ref {
            return Err(GuidanceError::Order {
                lower: ("altitude_min", self.altitude_min),
                upper: ("altitude_ref", self.altitude_ref),
            });
        }
        if !(self.depth_safe.is_finite() && self.depth_max.is_finite())
            || self.depth_safe > self.depth_max
        {
            return Err(GuidanceError::Order {
                lower: ("depth_safe", self.depth_safe),
                upper: ("depth_max", self.depth_max),
            });
        }
        Ok(())
    }
}

/// Why settings are refused.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GuidanceError {
    /// A setting that must be finite and `> 0` is not.
    NotPositive {
        /// The parameter.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// A setting that must be finite and `>= 0` is not.
    Negative {
        /// The parameter.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// Two settings out of order.
    Order {
        /// The lower one.
        lower: (&'static str, f64),
        /// The upper one.
        upper: (&'static str, f64),
    },
}

impl std::fmt::Display for GuidanceError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            GuidanceError::NotPositive { name, value } => {
                write!(f, "{name} = {value} must be finite and > 0")
            }
            GuidanceError::Negative { name, value } => {
                write!(f, "{name} = {value} must be finite and >= 0")
            }
            GuidanceError::Order {
                lower: (a, x),
                upper: (b, y),
            } => write!(f, "{a} = {x} must not exceed {b} = {y}"),
        }
    }
}

impl std::error::Error for GuidanceError {}

/// What the follower is doing.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum GuidanceMode {
    /// Following the seabed.
    Following = 0,
    /// Echo lost: holding the depth.
    Holding = 1,
    /// Echo lost for `dropout_timeout`: climbing to `depth_safe`.
    Climbing = 2,
}

/// The inputs of one step (held over it).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GuidanceInputs {
    /// Downward beam's slant range [m] and whether it has an echo.
    pub down: (f64, bool),
    /// Forward beam's slant range [m] and whether it has an echo.
    pub forward: (f64, bool),
    /// Measured depth [m].
    pub z: f64,
    /// Pitch (estimated or measured) [rad].
    pub theta: f64,
    /// Forward speed [m/s].
    pub u: f64,
}

/// The outputs.
#[derive(Clone, Copy, Debug, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct GuidanceOutput {
    /// Depth reference [m].
    pub z_ref: f64,
    /// Its rate [m/s].
    pub z_ref_dot: f64,
    /// Its acceleration [m/s^2].
    pub z_ref_ddot: f64,
    /// Estimated seabed depth under the vehicle [m] (0 before the first
    /// echo).
    pub seabed_depth: f64,
    /// Estimated seabed slope, positive = rising ahead [rad].
    pub seabed_slope: f64,
    /// Estimated altitude [m] (0 before the first echo).
    pub altitude: f64,
}

/// A seabed point seen by a beam: its depth and how far ahead it is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SeabedPoint {
    /// Depth [m].
    pub depth: f64,
    /// Horizontal distance ahead of the vehicle [m].
    pub ahead: f64,
}

/// The seabed point of a first return at range `r` from a seabed rising
/// `g` per metre (item 1 of the module documentation): from the direction
/// inside the cone closest to the seabed's normal.
pub fn seabed_point(beam: &BeamGeometry, r: f64, z: f64, theta: f64, g: f64) -> SeabedPoint {
    let psi = beam.angle + theta;
    let normal = g.atan();
    let seen = normal.clamp(psi - beam.half_width, psi + beam.half_width);
    SeabedPoint {
        depth: z + r * seen.cos(),
        ahead: r * seen.sin(),
    }
}

/// A forward point off the predicted plane on this many consecutive pings
/// is real, not a multipath spike (spikes are single pings: at 5 % of the
/// pings, two in a row off the same plane are one ping in 400).
pub const FORWARD_CONFIRM_PINGS: u32 = 2;

/// The follower's state.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Guidance {
    p: GuidanceParams,
    /// Seabed depth under the vehicle and rise per metre; `None` before the
    /// first echo.
    estimate: Option<(f64, f64)>,
    /// Time since the last accepted echo [s].
    since_echo: f64,
    /// How long the measurements have been rejected [s].
    rejected_for: f64,
    /// Consecutive forward pings off the predicted plane, and the last
    /// forward range (a new ping is a new value).
    forward_off: u32,
    forward_range: Option<f64>,
    mode: GuidanceMode,
    out: GuidanceOutput,
}

impl Guidance {
    /// A follower starting at depth `z` with the reference at rest there.
    pub fn new(p: GuidanceParams, z: f64) -> Result<Guidance, GuidanceError> {
        p.validate()?;
        Ok(Guidance {
            p,
            estimate: None,
            since_echo: 0.0,
            rejected_for: 0.0,
            forward_off: 0,
            forward_range: None,
            mode: GuidanceMode::Holding,
            out: GuidanceOutput {
                z_ref: z,
                ..GuidanceOutput::default()
            },
        })
    }

    /// The outputs.
    pub fn output(&self) -> GuidanceOutput {
        self.out
    }

    /// The mode.
    pub fn mode(&self) -> GuidanceMode {
        self.mode
    }

    /// The beam's seabed point for the slope `g`, if it has an echo in
    /// the valid range.
    fn point(
        &self,
        i: usize,
        (r, valid): (f64, bool),
        inp: &GuidanceInputs,
        g: f64,
    ) -> Option<SeabedPoint> {
        let p = &self.p;
        let usable = valid && r.is_finite() && r > p.range_valid_min && r < p.range_valid_max;
        usable.then(|| seabed_point(&p.beams[i], r, inp.z, inp.theta, g))
    }

    /// Advance over a step of `h` with the inputs held (items 2-4).
    pub fn step(&mut self, h: f64, inp: &GuidanceInputs) {
        let p = self.p;
        let x_dot = inp.u * inp.theta.cos();
        // Predict, then correct with the accepted measurement.
        let predicted = self.estimate.map(|(d, g)| (d - g * x_dot * h, g));
        let g_now = predicted.map_or(0.0, |(_, g)| g);
        let down = self.point(0, inp.down, inp, g_now);
        let forward = if p.use_forward {
            let seen = self.point(1, inp.forward, inp, g_now);
            self.gate_forward(seen, inp.forward.0, predicted)
        } else {
            None
        };
        let measured = down.or(forward).map(|pt| pt.depth + g_now * pt.ahead);
        let (accepted, restart) = self.gate(predicted, measured, h);
        let predicted = if restart { None } else { predicted };
        self.estimate = match (predicted, accepted) {
            (None, Some(d)) => Some((d, 0.0)),
            (Some((d, g)), Some(dm)) => {
                let e = dm - d;
                let gmax = p.slope_max.tan();
                let (g, k) = match (down, forward) {
                    (Some(a), Some(b)) if b.ahead - a.ahead > 1.0 => {
                        let gm = (a.depth - b.depth) / (b.ahead - a.ahead);
                        (g + (p.k_slope * h).min(1.0) * (gm - g), p.k_depth)
                    }
                    // One beam: the slope from the depth's innovation along
                    // the path (critically damped in distance).
                    _ => (
                        g - p.k_path * p.k_path / (4.0 * x_dot.max(0.5)) * h * e,
                        p.k_path,
                    ),
                };
                Some((d + (k * h).min(1.0) * e, g.clamp(-gmax, gmax)))
            }
            (estimate, None) => estimate,
        };
        self.since_echo = if accepted.is_some() {
            0.0
        } else {
            self.since_echo + h
        };
        self.mode = if accepted.is_some() {
            GuidanceMode::Following
        } else if self.since_echo < p.dropout_timeout && self.mode != GuidanceMode::Climbing {
            GuidanceMode::Holding
        } else {
            GuidanceMode::Climbing
        };
        let (r, r_dot) = self.target(forward, x_dot);
        self.advance_reference(h, r, r_dot);
        // Before the first echo there is no estimate: 0 (mode Holding).
        let (d, g, a) = match self.estimate {
            Some((d, g)) => (d, g, d - inp.z),
            None => (0.0, 0.0, 0.0),
        };
        self.out.seabed_depth = d;
        self.out.seabed_slope = g.atan();
        self.out.altitude = a;
    }

    /// The gate (item 2): the measurement if it is near the prediction, or
    /// after `gate_time` of rejections, with `true`: the estimate restarts
    /// at it.
    fn gate(
        &mut self,
        predicted: Option<(f64, f64)>,
        measured: Option<f64>,
        h: f64,
    ) -> (Option<f64>, bool) {
        let (Some((d, _)), Some(dm)) = (predicted, measured) else {
            self.rejected_for = 0.0;
            return (measured, false);
        };
        if (dm - d).abs() <= self.p.gate {
            self.rejected_for = 0.0;
            return (Some(dm), false);
        }
        self.rejected_for += h;
        if self.rejected_for >= self.p.gate_time - 1e-9 {
            self.rejected_for = 0.0;
            return (Some(dm), true);
        }
        (None, false)
    }

    /// The forward beam's point for the slope and the preview (item 2): a
    /// point off the predicted plane by more than `gate` is taken for a
    /// multipath spike on its first ping and for real (rough seabed, an
    /// obstacle ahead) from the [`FORWARD_CONFIRM_PINGS`]th consecutive
    /// ping off the plane; a ping is a change of the range (the input is
    /// held between pings).
    fn gate_forward(
        &mut self,
        forward: Option<SeabedPoint>,
        range: f64,
        predicted: Option<(f64, f64)>,
    ) -> Option<SeabedPoint> {
        let (Some(pt), Some((d, g))) = (forward, predicted) else {
            self.forward_off = 0;
            return forward;
        };
        if (pt.depth + g * pt.ahead - d).abs() <= self.p.gate {
            self.forward_off = 0;
            return Some(pt);
        }
        if self.forward_range != Some(range) {
            self.forward_off = self.forward_off.saturating_add(1);
        }
        self.forward_range = Some(range);
        (self.forward_off >= FORWARD_CONFIRM_PINGS).then_some(pt)
    }

    /// The target depth and rate (item 3).
    fn target(&self, forward: Option<SeabedPoint>, x_dot: f64) -> (f64, f64) {
        let p = &self.p;
        let (r, r_dot) = match (self.mode, self.estimate) {
            (GuidanceMode::Following, Some((d, g))) => {
                let mut r = d - p.altitude_ref;
                if let Some(ahead) = forward {
                    // The seabed ahead carried back along the slope: on a
                    // plane it is `d`; an obstacle rising above the slope
                    // makes the target climb before the vehicle is over it.
                    r = r
                        .min(ahead.depth + g * ahead.ahead - p.altitude_ref + p.preview_margin)
                        .min(ahead.depth - p.altitude_min);
                }
                (r, -g * x_dot)
            }
            (GuidanceMode::Climbing, _) => (p.depth_safe, 0.0),
            _ => (self.out.z_ref, 0.0),
        };
        (r.clamp(0.0_f64.min(p.depth_safe), p.depth_max), r_dot)
    }

    /// The rate- and acceleration-bounded second-order reference (item 4).
    fn advance_reference(&mut self, h: f64, r: f64, r_dot: f64) {
        let p = &self.p;
        let o = &mut self.out;
        let w = p.bandwidth;
        let a = (w * w * (r - o.z_ref) + 2.0 * w * (r_dot - o.z_ref_dot))
            .clamp(-p.accel_max, p.accel_max);
        let v = (o.z_ref_dot + a * h).clamp(-p.rate_max, p.rate_max);
        o.z_ref += 0.5 * (o.z_ref_dot + v) * h;
        o.z_ref_ddot = (v - o.z_ref_dot) / h;
        o.z_ref_dot = v;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn level(down: f64, forward: f64, z: f64) -> GuidanceInputs {
        GuidanceInputs {
            down: (down, true),
            forward: (forward, true),
            z,
            theta: 0.0,
            u: 2.0,
        }
    }

    /// A flat seabed at 25 m seen from 20 m with the default beams: the
    /// points are at 25 m, the forward one 5 tan(42 deg) ahead.
    #[test]
    fn seabed_points_from_the_cone_edge() {
        let p = GuidanceParams::DEFAULT;
        let w = p.beams[1].half_width;
        let r_f = 5.0 / (std::f64::consts::FRAC_PI_4 - w).cos();
        let pt = seabed_point(&p.beams[1], r_f, 20.0, 0.0, 0.0);
        assert!((pt.depth - 25.0).abs() < 1e-12);
        assert!((pt.ahead - 5.0 * (std::f64::consts::FRAC_PI_4 - w).tan()).abs() < 1e-12);
        let pt = seabed_point(&p.beams[0], 5.0, 20.0, 0.02, 0.0);
        assert_eq!(
            (pt.depth, pt.ahead),
            (25.0, 0.0),
            "inside the cone: vertical"
        );
    }

    /// Over a flat seabed the reference settles at seabed - altitude_ref
    /// with its rate and acceleration within their bounds.
    #[test]
    fn flat_seabed_reference_settles_within_its_bounds() {
        let p = GuidanceParams::DEFAULT;
        let mut g = Guidance::new(p, 0.0).unwrap();
        let h = 0.01;
        let mut z = 0.0;
        for _ in 0..6000 {
            let a = 25.0 - z;
            let f = a / (std::f64::consts::FRAC_PI_4 - p.beams[1].half_width).cos();
            g.step(h, &level(a, f, z));
            let o = g.output();
            assert!(o.z_ref_dot.abs() <= p.rate_max + 1e-12);
            assert!(o.z_ref_ddot.abs() <= p.accel_max + 1e-9);
            z = o.z_ref; // a vehicle that follows the reference exactly
        }
        let o = g.output();
        assert!((o.z_ref - 20.0).abs() < 1e-6, "{o:?}");
        assert!((o.seabed_depth - 25.0).abs() < 1e-9 && o.seabed_slope.abs() < 1e-9);
        assert_eq!(g.mode(), GuidanceMode::Following);
    }

    /// A 10 deg slope rising ahead: the slope is estimated from the two
    /// beams and fed forward, so the reference follows the ramp at the
    /// altitude with no lag.
    #[test]
    fn a_ramp_is_followed_without_lag() {
        let p = GuidanceParams::DEFAULT;
        let t = 10f64.to_radians().tan();
        let seabed = |x: f64| 25.0 - t * x;
        let mut g = Guidance::new(p, 20.0).unwrap();
        let (h, u) = (0.01, 2.0);
        let mut z = 20.0;
        let n = 3000;
        for k in 0..n {
            let x = u * k as f64 * h;
            // The first return from the plane: the direction in the cone
            // closest to its normal (at atan t), at the perpendicular
            // distance over the cosine of the angle between them.
            let range = |beam: &BeamGeometry| {
                let a = t.atan();
                let seen = a.clamp(beam.angle - beam.half_width, beam.angle + beam.half_width);
                (seabed(x) - z) * a.cos() / (seen - a).cos()
            };
            let inp = GuidanceInputs {
                down: (range(&p.beams[0]), true),
                forward: (range(&p.beams[1]), true),
                z,
                theta: 0.0,
                u,
            };
            g.step(h, &inp);
            z = g.output().z_ref;
        }
        let x = u * n as f64 * h;
        let o = g.output();
        assert!((o.seabed_slope - 10f64.to_radians()).abs() < 1e-3, "{o:?}");
        assert!(
            (seabed(x) - o.z_ref - 5.0).abs() < 0.05,
            "altitude {}",
            seabed(x) - o.z_ref
        );
    }

    /// An isolated spike is rejected; a lasting change (a step of the
    /// seabed) is accepted after gate_time.
    #[test]
    fn gating_rejects_spikes_and_accepts_steps() {
        let p = GuidanceParams::DEFAULT;
        let mut g = Guidance::new(p, 20.0).unwrap();
        let f = |a: f64| a / (std::f64::consts::FRAC_PI_4 - p.beams[1].half_width).cos();
        for _ in 0..100 {
            g.step(0.01, &level(5.0, f(5.0), 20.0));
        }
        for _ in 0..10 {
            g.step(0.01, &level(8.0, f(5.0), 20.0)); // a 0.1 s spike of +3 m
        }
        assert!((g.output().seabed_depth - 25.0).abs() < 1e-9);
        for _ in 0..100 {
            g.step(0.01, &level(2.0, f(2.0), 20.0)); // the seabed 3 m higher
        }
        assert!(
            (g.output().seabed_depth - 22.0).abs() < 0.01,
            "{:?}",
            g.output()
        );
    }

    /// A multipath spike on the forward beam (a return 1.5 m short for one
    /// ping) moves neither the slope estimate nor the target: the forward
    /// point is gated as the downward one is.
    #[test]
    fn forward_spikes_move_neither_slope_nor_target() {
        let p = GuidanceParams::DEFAULT;
        let mut g = Guidance::new(p, 20.0).unwrap();
        let f = |a: f64| a / (std::f64::consts::FRAC_PI_4 - p.beams[1].half_width).cos();
        for _ in 0..3000 {
            g.step(0.01, &level(5.0, f(5.0), 20.0));
        }
        let before = g.output();
        assert!((before.z_ref - 20.0).abs() < 1e-6, "{before:?}");
        for _ in 0..10 {
            g.step(0.01, &level(5.0, f(5.0) - 1.5, 20.0));
        }
        let after = g.output();
        assert_eq!(after.seabed_slope, before.seabed_slope, "{after:?}");
        assert!((after.z_ref - before.z_ref).abs() < 1e-9, "{after:?}");
    }

    /// An obstacle ahead that lasts (the forward beam 3 m short from now
    /// on, the range changing from ping to ping) is real from its second
    /// ping: the target climbs before the vehicle is over it.
    #[test]
    fn a_lasting_obstacle_ahead_is_previewed_from_its_second_ping() {
        let p = GuidanceParams::DEFAULT;
        let mut g = Guidance::new(p, 20.0).unwrap();
        let f = |a: f64| a / (std::f64::consts::FRAC_PI_4 - p.beams[1].half_width).cos();
        for _ in 0..3000 {
            g.step(0.01, &level(5.0, f(5.0), 20.0));
        }
        for _ in 0..10 {
            g.step(0.01, &level(5.0, f(2.0), 20.0)); // first ping: a spike?
        }
        assert!((g.output().z_ref - 20.0).abs() < 1e-6, "{:?}", g.output());
        for _ in 0..10 {
            g.step(0.01, &level(5.0, f(2.0) + 0.01, 20.0)); // second ping
        }
        assert!(g.output().z_ref_dot < 0.0, "{:?}", g.output());
    }

    /// One beam (`use_forward = false`, as a single-beam altimeter): the
    /// slope comes from the depth's innovation along the path, with the
    /// observer's bandwidth `k_path`.
    #[test]
    fn one_beam_follows_a_ramp_with_its_own_bandwidth() {
        let p = GuidanceParams {
            use_forward: false,
            ..GuidanceParams::DEFAULT
        };
        let t = 10f64.to_radians().tan();
        let mut g = Guidance::new(p, 20.0).unwrap();
        let (h, u) = (0.01, 2.0);
        let mut z = 20.0;
        for k in 0..4000 {
            let x = u * k as f64 * h;
            let a = t.atan();
            let range = (25.0 - t * x - z) * a.cos() / (a - p.beams[0].half_width).cos();
            g.step(
                h,
                &GuidanceInputs {
                    down: (range, true),
                    forward: (0.0, false),
                    z,
                    theta: 0.0,
                    u,
                },
            );
            z = g.output().z_ref;
        }
        let o = g.output();
        assert!((o.seabed_slope - 10f64.to_radians()).abs() < 1e-3, "{o:?}");
    }

    /// Echo lost: hold, then after the timeout climb to the safe depth.
    #[test]
    fn lost_echo_holds_then_climbs() {
        let p = GuidanceParams::DEFAULT;
        let mut g = Guidance::new(p, 20.0).unwrap();
        let f = 5.0 / (std::f64::consts::FRAC_PI_4 - p.beams[1].half_width).cos();
        for _ in 0..100 {
            g.step(0.01, &level(5.0, f, 20.0));
        }
        let none = GuidanceInputs {
            down: (0.0, false),
            forward: (0.0, false),
            ..level(0.0, 0.0, 20.0)
        };
        for _ in 0..500 {
            g.step(0.01, &none);
        }
        assert_eq!(g.mode(), GuidanceMode::Holding);
        assert!((g.output().z_ref - 20.0).abs() < 1e-6);
        for _ in 0..6000 {
            g.step(0.01, &none);
        }
        assert_eq!(g.mode(), GuidanceMode::Climbing);
        assert!(
            (g.output().z_ref - p.depth_safe).abs() < 0.01,
            "{:?}",
            g.output()
        );
        // an altimeter that reports 0 or its maximum for no echo, flags on
        let zero = GuidanceInputs {
            down: (0.0, true),
            forward: (50.0, true),
            ..none
        };
        g.step(0.01, &zero);
        assert_eq!(g.mode(), GuidanceMode::Climbing);
    }

    #[test]
    fn bad_settings_are_named() {
        let mut p = GuidanceParams::DEFAULT;
        p.altitude_min = 6.0;
        assert!(
            p.validate()
                .unwrap_err()
                .to_string()
                .contains("altitude_min = 6")
        );
        let mut p = GuidanceParams::DEFAULT;
        p.rate_max = 0.0;
        assert!(p.validate().unwrap_err().to_string().contains("rate_max"));
    }
}
