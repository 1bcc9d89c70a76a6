//! Bottom following (`docs/guidance.md`): from an altimeter's downward and
//! forward-down slant ranges to a depth reference `z_ref`, `z_ref'`,
//! `z_ref''` that keeps the vehicle at `altitude_ref` above the seabed and
//! that the depth law can track (bounded rate and acceleration).
//!
//! 1. A ping is a change of a beam's input; it is taken with the vehicle's
//!    pose of that step (a held range stays the same seabed point while
//!    the vehicle moves on). Each valid return becomes a seabed point: a
//!    cone's first return from a locally planar seabed rising `g` per
//!    metre comes from the direction inside the cone closest to the
//!    seabed's normal `atan g`: `psi' = clamp(atan g, psi - w, psi + w)`
//!    (`psi = angle + theta`), at `depth = z + r cos psi'`, `r sin psi'`
//!    ahead of where the vehicle was.
//! 2. An estimator of the seabed depth under the vehicle `d` and its rise
//!    per metre `g` (slope `atan g`): `d' = -g x'` with `x' = u cos theta`,
//!    corrected toward each measurement: with both beams at `k_depth`, the
//!    slope measured from the two beams' points at `k_slope`; with one beam
//!    the path observer of [`path_observer_gains`], whose poles stay at
//!    `k_path / (2 x')` per metre wherever the point lands (ahead of or
//!    behind the vehicle, at any pitch and mounting tilt). A measurement
//!    farther than `gate` from the prediction is rejected, unless the
//!    rejections last `gate_time` (a real step of the seabed: the estimate
//!    restarts there); a forward point that far off the predicted plane (in
//!    range) is used from its second consecutive ping (a spike is one ping;
//!    rough seabed and obstacles last).
//! 3. The accepted returns are kept as a short along-track profile
//!    ([`profile`]): the seabed the beams have seen, ahead of and behind the
//!    vehicle.
//! 4. The reference is planned over `preview_horizon` ([`planner`]): the
//!    block accelerations within `+/-accel_max` that minimise the LQ cost
//!    for the target `r(tau)` = the profile's depth `x' tau` ahead less
//!    `altitude_ref` (continued along the slope beyond what has been seen;
//!    critically damped when nothing ahead is known), re-planned at every
//!    ping, every mode change and once the plan's first block (one sample)
//!    has been flown, that block flown in between; then braking in time for the end of the horizon
//!    ([`brake_in_time`]), `altitude_min` above every previewed point
//!    (hard), `|z_ref'| <= rate_max`, integrated per step (trapezoid for the
//!    position, so `z_ref'` is the derivative of `z_ref`). Echo lost: hold
//!    the depth; lost longer than `dropout_timeout`: climb to
//!    `depth_safe`.
//! 5. While following, beyond the farthest return seen the seabed may
//!    rise at up to `slope_unseen`: the reference stays able to brake at
//!    `accel_max` and keep `altitude_min` above such a seabed
//!    ([`UnseenRise`], hard), so that no turn of the seabed the beams have
//!    not yet seen can bring the reference closer than `altitude_min` (one
//!    beam: over the seabed under the vehicle, which it sees only as it
//!    passes), as long as the reference can outclimb it (`tan(slope_unseen)
//!    u cos(theta) <= rate_max`). An echo lost: item 4's hold and climb.

pub mod clearance;
pub mod planner;
pub mod profile;

use clearance::Clearance;
use planner::{BLOCKS, Blocks, Bound, PREVIEW_SAMPLES, PreviewPlanner};
use profile::SeabedProfile;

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
                /// Bandwidth `w` of the planned reference [rad/s]: the weights of
                /// its rate error and acceleration in the planner's cost, `2 / w^2`
                /// and `1 / w^4` (critically damped at `w` when nothing ahead is
                /// known).
                bandwidth: f64 = 0.7 => real bandwidth "Bandwidth w of the planned reference: rate-error weight 2/w^2 and acceleration weight 1/w^4 in the planner's cost (critically damped at w when nothing ahead is known)" .unit("1/s").range(1e-3, 100.0);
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
                /// How far ahead in time the planner looks: the seabed profile over
                /// `u cos(theta) preview_horizon` ahead, extrapolated along the
                /// estimated slope beyond what the beams have seen [s].
                preview_horizon: f64 = 6.0 => real preview_horizon "How far ahead the reference is planned: the seabed profile over u cos(theta) preview_horizon ahead, extrapolated along the estimated slope beyond what the beams have seen" .unit("s").range(0.05, 600.0);
                /// Where the seen seabed departs from the estimated plane by less
                /// than this it is taken for the plane (departures are shrunk by it):
                /// about three standard deviations of the profile's noise, so that
                /// the pings' noise does not move the reference [m].
                preview_deadband: f64 = 0.03 => real preview_deadband "Departures of the seen seabed from the estimated plane are shrunk by this (about 3 standard deviations of the profile's noise), so that ping noise does not move the reference" .unit("m").range(0.0, 1e3);
                /// Ranges at or below this are no echo (an altimeter reporting 0) [m].
                range_valid_min: f64 = 0.01 => real range_valid_min "Ranges at or below this are no echo (an altimeter that reports 0)" .unit("m").range(0.0, 1e4);
                /// Ranges at or above this are no echo (one reporting its maximum) [m].
                range_valid_max: f64 = 50.0 => real range_valid_max "Ranges at or above this are no echo (one that reports its maximum range)" .unit("m").range(1e-3, 1e5);
                // --- the seabed estimate -------------------------------------------
                /// Uncertainty of the pitch input [rad]: a return `l` metres off the
                /// vehicle horizontally is off by about `l` times it in depth, so it
                /// weighs `1 / (1 + (l pitch_uncertainty / 0.05 m)^2)` in the depth
                /// estimate.
                pitch_uncertainty: f64 = 0.017_453_292_519_943_295 => real pitch_uncertainty "Uncertainty of the pitch input: a return l metres off the vehicle weighs 1 / (1 + (l pitch_uncertainty / 0.05 m)^2) in the depth estimate" .unit("rad").display("deg").range(0.0, 1.0);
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
                /// Steepest rise the seabed may have beyond the farthest return
                /// seen: the reference is always able to brake at `accel_max` and
                /// stay `altitude_min` above such a seabed (item 5) [rad].
                slope_unseen: f64 = 0.349_065_850_398_865_9 => real slope_unseen "Steepest rise the seabed may have beyond the farthest return seen: the reference can always brake at accel_max to stay altitude_min above such a seabed" .unit("rad").display("deg").range(0.0, 1.5);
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
            ("preview_horizon", self.preview_horizon),
        ];
        for (name, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(GuidanceError::NotPositive { name, value });
            }
        }
        for (name, value) in [
            ("altitude_min", self.altitude_min),
            ("gate_time", self.gate_time),
            ("pitch_uncertainty", self.pitch_uncertainty),
            ("preview_deadband", self.preview_deadband),
            ("k_slope", self.k_slope),
            ("range_valid_min", self.range_valid_min),
            ("slope_max", self.slope_max),
            ("slope_unseen", self.slope_unseen),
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
    /// Horizontal distance from the vehicle when the ping was made, `r sin
    /// psi'` [m]: the lever of a pitch error on the point's depth.
    pub lever: f64,
}

/// The seabed point of a first return at range `r` from a seabed rising
/// `g` per metre (item 1 of the module documentation): from the direction
/// inside the cone closest to the seabed's normal.
pub fn seabed_point(beam: &BeamGeometry, r: f64, z: f64, theta: f64, g: f64) -> SeabedPoint {
    seabed_point_at_normal(beam, r, z, theta, g.atan())
}

/// [`seabed_point`] with the seabed's normal `atan g` given (one `atan`
/// per step for both beams).
pub fn seabed_point_at_normal(
    beam: &BeamGeometry,
    r: f64,
    z: f64,
    theta: f64,
    normal: f64,
) -> SeabedPoint {
    let seen = seen_direction(beam, theta, normal);
    seabed_point_seen(r, z, seen.sin_cos())
}

/// The direction of [`seabed_point_at_normal`]'s return: inside the cone,
/// closest to the seabed's normal [rad from straight down, positive ahead].
pub fn seen_direction(beam: &BeamGeometry, theta: f64, normal: f64) -> f64 {
    let psi = beam.angle + theta;
    normal.clamp(psi - beam.half_width, psi + beam.half_width)
}

/// The seabed point at range `r` from depth `z` along the direction whose
/// `(sin, cos)` is given.
pub fn seabed_point_seen(r: f64, z: f64, (sin, cos): (f64, f64)) -> SeabedPoint {
    SeabedPoint {
        depth: z + r * cos,
        ahead: r * sin,
        lever: r * sin,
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
    /// Consecutive forward pings off the predicted plane.
    forward_off: u32,
    /// Each beam's last ping (a ping is a change of its input) with the
    /// vehicle's pose when it came.
    pings: [Option<Ping>; 2],
    mode: GuidanceMode,
    /// Time since the start [s] and distance along the track [m].
    time: f64,
    track: f64,
    /// The accepted returns along the track (item 3).
    profile: SeabedProfile,
    /// The farthest of them along the track: its track position and depth
    /// [m] (item 5; `None` before the first).
    farthest: Option<(f64, f64)>,
    /// `tan(slope_unseen)`, the worst rise per metre beyond it.
    rise_unseen: f64,
    /// `tan(slope_max)`, the largest rise per metre the estimate takes.
    rise_max: f64,
    /// Each beam's last seen direction's sine and cosine (a beam held at
    /// its cone's edge sees the same direction until its next ping).
    beam_trig: [SinCos; 2],
    /// The reference's planner (item 4).
    planner: PreviewPlanner,
    /// The last plan: its block accelerations, active bounds, targets
    /// (`PREVIEW_SAMPLES + 1`, from the plan's time) and their rate beyond
    /// the horizon, its age (`None` before the first) and the mode it was
    /// made in.
    plan: Blocks,
    active: [Bound; BLOCKS],
    targets: Vec<f64>,
    /// The targets' [`clearance::group_floors`].
    target_floors: [f64; clearance::GROUPS],
    target_rate: f64,
    plan_age: Option<f64>,
    plan_mode: GuidanceMode,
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
            pings: [None; 2],
            mode: GuidanceMode::Holding,
            time: 0.0,
            track: 0.0,
            profile: SeabedProfile::default(),
            farthest: None,
            rise_unseen: p.slope_unseen.tan(),
            rise_max: p.slope_max.tan(),
            beam_trig: [SinCos::default(); 2],
            planner: PreviewPlanner::new(p.bandwidth, p.preview_horizon),
            plan: [0.0; BLOCKS],
            active: [Bound::Free; BLOCKS],
            targets: vec![z; PREVIEW_SAMPLES + 1],
            target_floors: [z; clearance::GROUPS],
            target_rate: 0.0,
            plan_age: None,
            plan_mode: GuidanceMode::Holding,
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

    /// Note the beams' inputs: a change is a new ping, taken with the
    /// vehicle's pose of this step; `true` for a beam that pinged.
    fn note_pings(&mut self, inp: &GuidanceInputs) -> [bool; 2] {
        let mut fresh = [false; 2];
        for (i, input) in [inp.down, inp.forward].into_iter().enumerate() {
            if self.pings[i].is_none_or(|ping| ping.input != input) {
                fresh[i] = true;
                self.pings[i] = Some(Ping {
                    input,
                    z: inp.z,
                    theta: inp.theta,
                    track: self.track,
                });
            }
        }
        fresh
    }

    /// Beam `i`'s last ping as a seabed point for the slope `g` (item 1),
    /// if it is an echo in the valid range: placed from the pose of the
    /// ping, its `ahead` measured from where the vehicle is now (a held
    /// range stays the same seabed point as the vehicle moves on).
    fn point(&mut self, i: usize, normal: f64) -> Option<SeabedPoint> {
        let p = &self.p;
        let ping = self.pings[i]?;
        let (r, valid) = ping.input;
        let usable = valid && r.is_finite() && r > p.range_valid_min && r < p.range_valid_max;
        if !usable {
            return None;
        }
        let seen = seen_direction(&p.beams[i], ping.theta, normal);
        let pt = seabed_point_seen(r, ping.z, self.beam_trig[i].of(seen));
        Some(SeabedPoint {
            ahead: ping.track + pt.ahead - self.track,
            ..pt
        })
    }

    /// Advance over a step of `h` with the inputs held (items 2-4).
    pub fn step(&mut self, h: f64, inp: &GuidanceInputs) {
        let p = self.p;
        let x_dot = inp.u * inp.theta.cos();
        // Predict, then correct with the accepted measurement.
        let predicted = self.estimate.map(|(d, g)| (d - g * x_dot * h, g));
        let g_now = predicted.map_or(0.0, |(_, g)| g);
        let fresh = self.note_pings(inp);
        let normal = g_now.atan();
        let down = self.point(0, normal);
        let forward = if p.use_forward {
            let seen = self.point(1, normal);
            self.gate_forward(seen, fresh[1], predicted)
        } else {
            None
        };
        let seen = Seen { down, forward };
        let measured = seen.used().map(|pt| pt.depth + g_now * pt.ahead);
        let (accepted, restart) = self.gate(predicted, measured, h);
        let predicted = if restart { None } else { predicted };
        self.estimate = self.correct(predicted, accepted, seen, x_dot, h);
        self.remember(seen, accepted.is_some(), fresh);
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
        self.advance_reference(h, x_dot, fresh[0] || fresh[1]);
        self.track += x_dot * h;
        self.time += h;
        // Before the first echo there is no estimate: 0 (mode Holding).
        let (d, g, a) = match self.estimate {
            Some((d, g)) => (d, g, d - inp.z),
            None => (0.0, 0.0, 0.0),
        };
        self.out.seabed_depth = d;
        self.out.seabed_slope = g.atan();
        self.out.altitude = a;
    }

    /// The estimate corrected by the accepted measurement `dm` (item 2):
    /// with both beams the slope from their points at `k_slope` and the
    /// depth at `k_depth`; with one, the path observer of
    /// [`path_observer_gains`] for the point's offset ahead.
    fn correct(
        &self,
        predicted: Option<(f64, f64)>,
        accepted: Option<f64>,
        seen: Seen,
        x_dot: f64,
        h: f64,
    ) -> Option<(f64, f64)> {
        let p = &self.p;
        match (predicted, accepted) {
            (None, Some(d)) => Some((d, 0.0)),
            (Some((d, g)), Some(dm)) => {
                let e = dm - d;
                let gmax = self.rise_max;
                let used = seen.used();
                let w = used.map_or(1.0, |pt| lever_weight(pt.lever, p.pitch_uncertainty));
                let (g, k_d) = match (seen.down, seen.forward) {
                    (Some(a), Some(b)) if b.ahead - a.ahead > 1.0 => {
                        let gm = (a.depth - b.depth) / (b.ahead - a.ahead);
                        (g + (p.k_slope * h).min(1.0) * (gm - g), p.k_depth)
                    }
                    _ => {
                        let ahead = used.map_or(0.0, |pt| pt.ahead);
                        let (k_d, k_g) = path_observer_gains(p.k_path, x_dot, ahead);
                        (g + k_g * h * w * e, k_d)
                    }
                };
                Some((d + (k_d * h * w).clamp(-1.0, 1.0) * e, g.clamp(-gmax, gmax)))
            }
            (estimate, None) => estimate,
        }
    }

    /// Put the new pings' accepted returns into the along-track profile
    /// (item 3), once per ping: the downward (or only) beam's when it
    /// measured the depth and the gate took it, the forward beam's when it
    /// passed its own gate; the farthest of them is kept for item 5.
    fn remember(&mut self, seen: Seen, accepted: bool, fresh: [bool; 2]) {
        let measured = seen.down.is_some() && seen.used() == seen.down;
        let down = seen.down.filter(|_| fresh[0] && accepted && measured);
        let forward = seen.forward.filter(|_| fresh[1]);
        if let Some(pt) = down {
            self.remember_point(pt);
        }
        if let Some(pt) = forward {
            self.remember_point(pt);
        }
    }

    /// One return into the profile and, if it is the farthest yet, as the
    /// farthest (item 5).
    fn remember_point(&mut self, pt: SeabedPoint) {
        let at = self.track + pt.ahead;
        self.profile.add(at, pt.depth, self.time);
        if self.farthest.is_none_or(|(s, _)| at >= s) {
            self.farthest = Some((at, pt.depth));
        }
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
    /// point off the predicted plane by more than `gate` in range is taken for a
    /// multipath spike on its first ping and for real (rough seabed, an
    /// obstacle ahead) from the [`FORWARD_CONFIRM_PINGS`]th consecutive
    /// ping off the plane (`fresh`: this step brought a new ping).
    fn gate_forward(
        &mut self,
        forward: Option<SeabedPoint>,
        fresh: bool,
        predicted: Option<(f64, f64)>,
    ) -> Option<SeabedPoint> {
        let (Some(pt), Some((d, g))) = (forward, predicted) else {
            self.forward_off = 0;
            return forward;
        };
        // Off the plane by `dz` vertically is off by `dz r / (r cos psi')` in
        // range: the gate is on the range, as on the downward beam.
        let (range, vertical) =
            self.pings[1].map_or((1.0, 1.0), |ping| (ping.input.0, pt.depth - ping.z));
        let off = (pt.depth + g * pt.ahead - d) * range / vertical.max(1e-3);
        if off.abs() <= self.p.gate {
            self.forward_off = 0;
            return Some(pt);
        }
        if fresh {
            self.forward_off = self.forward_off.saturating_add(1);
        }
        (self.forward_off >= FORWARD_CONFIRM_PINGS).then_some(pt)
    }

    /// The target over the horizon (item 4): `r[k]` at `tau = k dt`,
    /// following: the profile's depth `u cos(theta) tau` ahead (its
    /// departure from the estimated plane shrunk by `preview_deadband`) less
    /// `altitude_ref`, continued from the last point seen along the
    /// estimated slope (from the plane under the vehicle before any), and
    /// the rate beyond the horizon `-g x'`; holding: the current reference;
    /// climbing: `depth_safe`; bounded to `[0, depth_max]`.
    fn targets(&self, r: &mut [f64], x_dot: f64) -> f64 {
        let p = &self.p;
        let (lo, hi) = (0.0_f64.min(p.depth_safe), p.depth_max);
        let (fill, rate) = match (self.mode, self.estimate) {
            (GuidanceMode::Following, Some((d, g))) => {
                let step = x_dot * self.planner.dt();
                let reach = step * PREVIEW_SAMPLES as f64;
                let profile = self.profile.stretch(
                    self.track + reach.min(0.0),
                    self.track + reach.max(0.0),
                    self.time,
                );
                let mut last = None;
                r[0] = (d - p.altitude_ref).clamp(lo, hi);
                for (k, rk) in r.iter_mut().enumerate().skip(1) {
                    let ahead = step * k as f64;
                    let plane = d - g * ahead;
                    let depth = match profile.depth_at(self.track + ahead, g) {
                        Some(seen) => {
                            let depth = plane + shrink(seen - plane, p.preview_deadband);
                            last = Some((ahead, depth));
                            depth
                        }
                        None => last.map_or(d, |(a0, d0)| d0 + g * a0) - g * ahead,
                    };
                    *rk = (depth - p.altitude_ref).clamp(lo, hi);
                }
                return -g * x_dot;
            }
            (GuidanceMode::Climbing, _) => (p.depth_safe, 0.0),
            _ => (self.out.z_ref, 0.0),
        };
        r.fill(fill.clamp(lo, hi));
        rate
    }

    /// The largest acceleration that, held, keeps the reference
    /// `altitude_min` above every previewed point of the plan made `age`
    /// seconds ago (`p + v tau + a tau^2 / 2 <= r[k] + altitude_ref -
    /// altitude_min`, `tau = k dt - age`), and never a climb harder than
    /// `accel_max`: the hard clearance of item 4 ([`Clearance::bound`]).
    fn clear_ahead(&self, a: f64, age: f64) -> f64 {
        let check = Clearance {
            targets: &self.targets,
            floors: &self.target_floors,
            dt: self.planner.dt(),
            margin: self.p.altitude_ref - self.p.altitude_min,
        };
        check
            .bound(self.out.z_ref, self.out.z_ref_dot, age, a)
            .max(-self.p.accel_max)
    }

    /// The largest acceleration over the next step of `h` that the
    /// unseen-rise bound allows (item 5, [`UnseenRise`]): the worst case
    /// starts at the farthest return if it is ahead of the vehicle, else at
    /// the estimate under it (a held range is not a new return); none
    /// before the first estimate.
    fn unseen_bound(&self, h: f64, x_dot: f64) -> f64 {
        let Some((d, _)) = self.estimate else {
            return f64::INFINITY;
        };
        let (ahead, depth) = match self.farthest {
            Some((s, depth)) if s > self.track => (s - self.track, depth),
            _ => (0.0, d),
        };
        let unseen = UnseenRise {
            floor: depth - self.p.altitude_min,
            ahead,
            rise: self.rise_unseen,
            x_dot,
        };
        unseen.accel_bound(self.out.z_ref, self.out.z_ref_dot, h, self.p.accel_max)
    }

    /// Plan again (item 4): at a new ping (`fresh`), a change of mode, a
    /// plan whose first block has been flown, or the first step.
    fn replan(&mut self, x_dot: f64, fresh: bool) {
        let stale = self
            .plan_age
            .is_none_or(|age| self.planner.block_at(age) > 0);
        if !(fresh || stale || self.plan_mode != self.mode) {
            return;
        }
        let mut r = std::mem::take(&mut self.targets);
        r.resize(PREVIEW_SAMPLES + 1, 0.0);
        self.target_rate = self.targets(&mut r, x_dot);
        let o = &self.out;
        self.plan = self
            .planner
            .plan(o.z_ref, o.z_ref_dot, &r, self.p.accel_max, &mut self.active);
        self.target_floors = clearance::group_floors(&r);
        self.targets = r;
        self.plan_age = Some(0.0);
        self.plan_mode = self.mode;
    }

    /// The planned reference (item 4): the plan's acceleration for its
    /// current block, braking in time, and while following the clearance
    /// and the unseen-rise bound (item 5), the rate within `+/-rate_max`,
    /// integrated over the step (trapezoid for the position, so that
    /// `z_ref'` is the derivative of `z_ref`).
    fn advance_reference(&mut self, h: f64, x_dot: f64, fresh: bool) {
        self.replan(x_dot, fresh);
        let age = self.plan_age.unwrap_or(0.0);
        let block = self.planner.block_at(age);
        let p = &self.p;
        let o = &self.out;
        let a = brake_in_time(
            self.plan[block],
            o.z_ref_dot - self.target_rate,
            self.targets[PREVIEW_SAMPLES] - o.z_ref,
            p.accel_max,
        );
        let a = if self.mode == GuidanceMode::Following {
            let a = self.clear_ahead(a, age);
            a.min(self.unseen_bound(h, x_dot)).max(-p.accel_max)
        } else {
            a
        };
        let o = &mut self.out;
        let v = (o.z_ref_dot + a * h).clamp(-p.rate_max, p.rate_max);
        o.z_ref += 0.5 * (o.z_ref_dot + v) * h;
        o.z_ref_ddot = (v - o.z_ref_dot) / h;
        o.z_ref_dot = v;
        self.plan_age = Some(age + h);
    }
}

/// The depth error of a return against which a pitch error's is weighed
/// in [`lever_weight`]: about a ping's own noise (2 cm + 0.2 % of range for
/// AuvSonar) [m].
pub const PING_DEPTH_SIGMA: f64 = 0.05;

/// The weight of a return in the depth estimate (item 2): `1 / (1 +
/// (lever sigma_theta / PING_DEPTH_SIGMA)^2)`, the scalar Kalman gain's
/// ratio for a pitch error `sigma_theta` on a point `lever` metres off the
/// vehicle (its depth error `lever sigma_theta`): 1 under the vehicle, 0.06
/// for a hull-fixed beam 13 m behind in a 28 deg dive from 25 m, where a
/// 3 deg error of the estimated pitch puts the point 0.7 m off.
pub fn lever_weight(lever: f64, sigma_theta: f64) -> f64 {
    let r = lever * sigma_theta / PING_DEPTH_SIGMA;
    1.0 / (1.0 + r * r)
}

/// `x` shrunk toward 0 by `by` (soft threshold): what the profile shows
/// beyond the plane's noise.
pub fn shrink(x: f64, by: f64) -> f64 {
    x.signum() * (x.abs() - by).max(0.0)
}

/// The acceleration `a`, or the hardest braking `-accel_max sign(v)` when
/// the reference closes on the target at the end of the horizon, `e`
/// away, at a relative rate `v` it can no longer shed within `accel_max`
/// (`v^2 >= 2 accel_max |e|`, the time-optimal braking curve): without it
/// the acceleration-bounded planner overshoots a long dive (the linear
/// law starts braking at `|e| = 2 |v| / w`, not at `v^2 / (2
/// accel_max)`). In following, `v` is near 0 and this never acts.
pub fn brake_in_time(a: f64, v: f64, e: f64, accel_max: f64) -> f64 {
    if v * e > 0.0 && v * v >= 2.0 * accel_max * e.abs() {
        -accel_max * v.signum()
    } else {
        a
    }
}

/// The seabed beyond the farthest return seen, as the worst case the
/// reference must survive (item 5): at the return's depth and rising from
/// there at up to `rise` per metre, seen from a vehicle moving at `x_dot`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UnseenRise {
    /// The depth the reference must stay above at the return:
    /// its depth less `altitude_min` [m].
    pub floor: f64,
    /// The return's distance ahead of the vehicle [m] (the guidance passes
    /// 0 for the estimate under the vehicle; negative, behind, is allowed).
    pub ahead: f64,
    /// The steepest rise, `tan(slope_unseen)` [m/m].
    pub rise: f64,
    /// The vehicle's speed along the track [m/s].
    pub x_dot: f64,
}

impl UnseenRise {
    /// The largest acceleration of a reference at depth `z`, rate `v` over
    /// the next step of `h` after which it can still brake at `accel_max`
    /// and stay above the worst-case seabed (`docs/guidance.md` item 5).
    ///
    /// With `c = v + rise x_dot` (the closing rate on a seabed rising at
    /// `rise`) and the margin `C = floor + rise ahead - z`, braking from now
    /// at `accel_max` keeps the reference above the worst case for all time
    /// iff `c^2 <= 2 accel_max C` (the minimum of the gap `C - c tau +
    /// accel_max tau^2 / 2`, at `tau = c / accel_max`), not needed for a
    /// return ahead while that minimum lies before it (`c x_dot <= accel_max
    /// ahead`: the profile's clearance holds there). The braking climb must
    /// be able to outclimb the worst case: the guarantee needs `rise x_dot
    /// <= rate_max` (at 2 m/s and 0.8 m/s, `slope_unseen` up to 21.8 deg);
    /// beyond it no margin suffices for an unbounded rise. After a step with the
    /// trapezoid of `advance_reference` (`C_1 = C - rise x_dot h - h (v +
    /// v_1) / 2`) the condition reads `y^2 + accel_max h y <= accel_max (2
    /// C - h c)` for `y = v_1 + rise x_dot`: the largest `v_1` from its
    /// positive root, the acceleration `(v_1 - v) / h`; `-inf` if no rate
    /// satisfies it (the caller climbs at `accel_max`), `+inf` where the
    /// condition is not needed.
    pub fn accel_bound(&self, z: f64, v: f64, h: f64, accel_max: f64) -> f64 {
        let x_dot = self.x_dot.max(0.0);
        let rate = self.rise * x_dot;
        let c = v + rate;
        if self.ahead > 0.0 && c * x_dot <= accel_max * self.ahead {
            return f64::INFINITY;
        }
        let margin = self.floor + self.rise * self.ahead - z;
        let q = 0.5 * accel_max * h;
        let r = 2.0 * accel_max * margin - accel_max * h * c + q * q;
        if r < 0.0 {
            return f64::NEG_INFINITY;
        }
        let v1 = r.sqrt() - q - rate;
        (v1 - v) / h
    }
}

/// The one-beam observer of the seabed depth `d` under the vehicle and its
/// rise per metre `g` along the path (item 2), for a return `ahead` metres
/// ahead of the vehicle (negative: behind; a hull-fixed beam's point moves
/// with the pitch): its innovation is `e = y - (d - g ahead)`, and in
/// distance the errors obey `e_d' = -e_g - L1 e`, `e_g' = -L2 e`, whose
/// characteristic polynomial is `s^2 + (L1 - ahead L2) s - L2`. Placing both
/// poles at `w_s = k_path / (2 x')` per metre (critically damped) gives
/// `L2 = -w_s^2`, `L1 = 2 w_s - ahead w_s^2`: per second, the depth gain
/// `x' L1` and the slope gain `x' L2`, returned as `(depth, slope)`. With
/// `ahead = 0` the depth gain is `k_path` and the slope's `-k_path^2 / (4
/// x')`; the first version used these gains for every point, which makes
/// the observer unstable for points more than `2 / w_s` behind the vehicle
/// (4 m at 2 m/s: a hull-fixed beam in a nose-down dive high above the
/// seabed). `x'` is taken at least 0.5 m/s.
pub fn path_observer_gains(k_path: f64, x_dot: f64, ahead: f64) -> (f64, f64) {
    let x_dot = x_dot.max(0.5);
    let ws = k_path / (2.0 * x_dot);
    (x_dot * ws * (2.0 - ahead * ws), -x_dot * ws * ws)
}

/// `sin_cos` of the last angle asked for, kept while the angle stays the
/// same (compared bit for bit: the same values as computing them).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
struct SinCos {
    last: Option<(f64, (f64, f64))>,
}

impl SinCos {
    /// `angle.sin_cos()`.
    fn of(&mut self, angle: f64) -> (f64, f64) {
        match self.last {
            Some((a, trig)) if a.to_bits() == angle.to_bits() => trig,
            _ => {
                let trig = angle.sin_cos();
                self.last = Some((angle, trig));
                trig
            }
        }
    }
}

/// A beam's ping: its input and the vehicle's pose when it changed.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
struct Ping {
    /// Range [m] and echo flag.
    input: (f64, bool),
    /// Depth [m] and pitch [rad] of the vehicle, and its track position [m].
    z: f64,
    theta: f64,
    track: f64,
}

/// The beams' usable points of one step (item 1).
#[derive(Clone, Copy, Debug)]
struct Seen {
    down: Option<SeabedPoint>,
    forward: Option<SeabedPoint>,
}

impl Seen {
    /// The point that measures the depth: of the two, the one nearer the
    /// vehicle along the track (the downward beam's on a tie or alone): the
    /// shortest carry along the estimated slope, and the shortest lever of
    /// a pitch error. In level flight that is the downward beam; in a steep
    /// dive a hull-fixed downward beam looks behind and the forward one
    /// comes under the vehicle (a DVL's Janus pair: each in turn).
    fn used(&self) -> Option<SeabedPoint> {
        match (self.down, self.forward) {
            (Some(a), Some(b)) if b.ahead.abs() < a.ahead.abs() => Some(b),
            (down, forward) => down.or(forward),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One downward beam (no forward echo), level at 2 m/s.
    fn one_beam(range: f64, z: f64) -> GuidanceInputs {
        GuidanceInputs {
            forward: (0.0, false),
            ..level(range, 0.0, z)
        }
    }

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
        for _ in 0..9000 {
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
            g.step(h, &one_beam(range, z));
            z = g.output().z_ref;
        }
        let o = g.output();
        assert!((o.seabed_slope - 10f64.to_radians()).abs() < 1e-3, "{o:?}");
    }

    /// A reference diving as hard as it may toward a seabed that, beyond
    /// the return `ahead` metres ahead, rises at `slope_unseen`: flown
    /// with the bound of [`UnseenRise`] (then within `+/-accel_max`, as
    /// `advance_reference` does), the closest gap to that seabed; the worst
    /// case is realised.
    fn closest_gap_to_the_worst_case(bounded: bool, v0: f64, ahead: f64) -> f64 {
        let (h, x_dot, am, vm): (f64, f64, f64, f64) = (0.01, 2.0, 0.15, 0.8);
        let rise = 20f64.to_radians().tan();
        let (floor, return_at) = (23.0, ahead); // the return's depth less altitude_min, at x = ahead
        let worst = |x: f64| floor - rise * (x - return_at).max(0.0);
        let (mut z, mut v, mut x, mut closest) = (12.0, v0, 0.0, f64::INFINITY);
        for _ in 0..6000 {
            let unseen = UnseenRise {
                floor,
                ahead: return_at - x,
                rise,
                x_dot,
            };
            let mut a = am; // a plan diving as hard as the bound lets it
            if bounded {
                a = a.min(unseen.accel_bound(z, v, h, am)).max(-am);
            }
            let v1 = (v + a * h).clamp(-vm, vm);
            z += 0.5 * (v + v1) * h;
            v = v1;
            x += x_dot * h;
            closest = closest.min(worst(x) - z);
        }
        closest
    }

    /// The bound of item 5 keeps a reference that dives as hard as it may
    /// above the worst-case seabed (to rounding) from any start that allows
    /// it, whether the return is under, behind or ahead of the vehicle;
    /// without it the same dive goes metres through that seabed.
    #[test]
    fn the_unseen_rise_bound_keeps_the_floor_in_the_worst_case() {
        for v0 in [0.0, 0.4, 0.8] {
            for ahead in [-2.0, 0.0, 5.0, 12.0] {
                let gap = closest_gap_to_the_worst_case(true, v0, ahead);
                assert!(gap > -1e-9, "v0 {v0}, ahead {ahead}: {gap}");
                // It is tight: braking is what keeps the floor, not distance.
                assert!(gap < 1e-3, "v0 {v0}, ahead {ahead}: {gap}");
                assert!(closest_gap_to_the_worst_case(false, v0, ahead) < -1.0);
            }
        }
    }

    /// The bound is the braking curve: `+inf` while the gap's minimum lies
    /// before the return, and where it binds the next state sits on the
    /// curve `c^2 = 2 accel_max C`.
    #[test]
    fn the_unseen_rise_bound_is_the_braking_curve() {
        let (h, am) = (0.01, 0.15);
        let unseen = UnseenRise {
            floor: 23.0,
            ahead: 12.0,
            rise: 0.3,
            x_dot: 2.0,
        };
        // Level, closing on the worst case at 0.6 m/s: the gap's minimum
        // would come 4 s (8 m) on, before the return 12 m ahead.
        assert_eq!(unseen.accel_bound(18.0, 0.0, h, am), f64::INFINITY);
        let near = UnseenRise {
            ahead: 1.0,
            ..unseen
        };
        let (z, v) = (19.0, 0.6);
        let a = near.accel_bound(z, v, h, am);
        assert!(a.is_finite() && a < am, "{a}");
        let v1 = v + a * h;
        let z1 = z + 0.5 * (v + v1) * h;
        let after = UnseenRise {
            ahead: near.ahead - near.x_dot * h,
            ..near
        };
        let c1 = v1 + after.rise * after.x_dot;
        let margin = after.floor + after.rise * after.ahead - z1;
        assert!((c1 * c1 - 2.0 * am * margin).abs() < 1e-12, "{c1} {margin}");
        // Already past the curve: climb as hard as allowed.
        assert_eq!(near.accel_bound(23.5, 0.8, h, am), f64::NEG_INFINITY);
    }

    /// One beam over a seabed falling at 15 deg that turns to rise at
    /// 15 deg (the random seabeds' steepest): with the default
    /// `slope_unseen` the reference stays above `altitude_min`, where
    /// without the bound (`slope_unseen` 0, a flat worst case) it closes to
    /// under 1 m.
    #[test]
    fn one_beam_keeps_altitude_min_where_a_descent_turns_into_a_rise() {
        let closest = |slope_unseen: f64| {
            let p = GuidanceParams {
                use_forward: false,
                slope_unseen,
                ..GuidanceParams::DEFAULT
            };
            let t = 15f64.to_radians().tan();
            let seabed =
                |x: f64| 25.0 + t * (x - 40.0).clamp(0.0, 60.0) - t * (x - 100.0).clamp(0.0, 60.0);
            let mut g = Guidance::new(p, 20.0).unwrap();
            let (h, u) = (0.01, 2.0);
            let (mut z, mut range, mut closest) = (20.0, 5.0, f64::INFINITY);
            for k in 0..9000 {
                let x = u * k as f64 * h;
                if k % 20 == 0 {
                    // A ping every 0.2 s, a narrow vertical beam over the
                    // seabed under the vehicle.
                    range = seabed(x) - z;
                }
                g.step(h, &one_beam(range, z));
                z = g.output().z_ref;
                closest = closest.min(seabed(x + u * h) - z);
            }
            closest
        };
        let bounded = closest(GuidanceParams::DEFAULT.slope_unseen);
        let unbounded = closest(0.0);
        assert!(bounded >= 2.0, "{bounded}");
        assert!(unbounded < 1.0, "{unbounded}");
    }

    /// A DVL's Janus pair (hull-fixed at -30 and +30 deg, narrow) pitched
    /// 20 deg nose-down over a sinusoidal seabed (3 m, 60 m wavelength,
    /// slopes to 17 deg): the aft beam then looks 50 deg behind and the
    /// fore one 10 deg ahead, so the depth is measured by the fore beam's
    /// point, the nearer one, and the estimate under the vehicle stays
    /// within 0.3 m (0.26 m; taking the aft beam's point, 5 m and more
    /// behind, carried along a lagging slope, it was 3.9 m off).
    #[test]
    fn a_janus_pair_measures_the_depth_with_the_beam_nearer_the_vehicle() {
        let deg = 1f64.to_radians();
        let mut p = GuidanceParams::DEFAULT;
        p.beams = [
            BeamGeometry {
                angle: -30.0 * deg,
                half_width: 0.0,
            },
            BeamGeometry {
                angle: 30.0 * deg,
                half_width: 0.0,
            },
        ];
        let seabed = |x: f64| 25.0 + 3.0 * (2.0 * std::f64::consts::PI * x / 60.0).sin();
        // The range along a ray from (x, z) at `psi` from the downward
        // vertical: the first crossing of the seabed, by bisection.
        let ray = |x: f64, z: f64, psi: f64| {
            let below = |r: f64| z + r * psi.cos() >= seabed(x + r * psi.sin());
            let (mut lo, mut hi) = (0.0, 1.0);
            while !below(hi) {
                (lo, hi) = (hi, 2.0 * hi);
            }
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if below(mid) { hi = mid } else { lo = mid }
            }
            hi
        };
        let (theta, u, z, h) = (-20.0 * deg, 2.0, 17.0, 0.01);
        let mut g = Guidance::new(p, z).unwrap();
        let mut ranges = (0.0, 0.0);
        let mut worst = 0.0_f64;
        for k in 0..6000 {
            let x = u * theta.cos() * k as f64 * h;
            if k % 20 == 0 {
                ranges = (
                    ray(x, z, p.beams[0].angle + theta),
                    ray(x, z, p.beams[1].angle + theta),
                );
            }
            g.step(
                h,
                &GuidanceInputs {
                    down: (ranges.0, true),
                    forward: (ranges.1, true),
                    z,
                    theta,
                    u,
                },
            );
            if k >= 1000 {
                let x_next = x + u * theta.cos() * h;
                worst = worst.max((g.output().seabed_depth - seabed(x_next)).abs());
            }
        }
        assert!(worst < 0.3, "{worst}");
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
