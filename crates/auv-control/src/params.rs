//! Every controller setting, declared once: [`controller_parameter_table!`](crate::controller_parameter_table)
//! is the one table of [`ControllerParams`] and the structs it holds (each
//! field with its documentation, type, default and FMI row). It is expanded
//! here into the structs and [`ControllerParams::DEFAULT`]
//! (`parameter_tree::parameter_structs!`), and in `fmu-tables` into
//! AuvController's parameters, their value references, reader and writer
//! (`model_description::parameter_tree!`). Adding a setting is one row.
//!
//! The funnel shape and the sensor channel appear more than once, with
//! other defaults and names: they are declared in their modules
//! ([`FunnelShape`], [`Channel`]) and each use gives all their fields. The
//! internal vehicle model is `vehicle-params`' table (an opaque field here).

use auv_dynamics::VehicleParams;

use crate::estimator::Channel;
use crate::funnel::FunnelShape;
use crate::reaching::ReachingLaw;

/// The one declaration of the controller's settings, as an X-macro:
/// `controller_parameter_table!(callback! { head })` expands to
/// `callback! { { head } tree }` (the grammar of the `parameter-tree`
/// crate). The FMI rows are in modelDescription order; the defaults are
/// the tuned ones of `docs/controller.md` §11 and the default sensors.
#[macro_export]
#[rustfmt::skip]
macro_rules! controller_parameter_table {
    ($callback:path, { $($head:tt)* }) => {
        $callback! { { $($head)* }
            /// Every controller setting.
            #[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
            pub struct ControllerParams {
                /// The internal vehicle model.
                vehicle: VehicleParams = VehicleParams::REMUS;
                /// Speed loop.
                speed: /// Speed-loop settings (eq. 25-40).
                    #[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
                    struct SpeedParams {
                    /// Reaching gain `k = 1/beta` [1/s].
                    k: f64 = 0.1 => real k_u "Speed reaching gain k = 1/beta (eq. 39)" .min(0.0);
                    /// Reaching exponent `rho = p/q` (finite time for `0 < rho < 1`).
                    rho: f64 = 0.6 => real rho_u "Speed reaching exponent p/q (eq. 39; < 1 for finite time, the paper prints q/p)" .range(0.01, 5.0);
                    /// Reaching gain with exact measurements (`ideal_sensors`, or
                    /// every setting of the used channels 0) [1/s]: no measurement
                    /// noise to keep from the thrust, so the paper's transient
                    /// (`docs/controller.md` §11).
                    k_exact: f64 = 1.0 => real k_u_exact "Speed reaching gain k = 1/beta with exact measurements (ideal_sensors, or every setting of the used channels 0; eq. 39)" .min(0.0);
                    /// Funnel on `sigma = u - u_d` [m/s].
                    funnel: FunnelShape {
                        gamma0 = 1.45 => real gamma0_u "Speed funnel gamma_0 (eq. 35)" .unit("m/s").min(0.0);
                        gamma_inf = 0.02 => real gamma_inf_u "Speed funnel gamma_inf (eq. 35)" .unit("m/s").min(1e-9);
                        a0 = 0.3 => real a0_u "Speed funnel decay a_0 (eq. 35)" .unit("1/s").min(0.0);
                    }
                }
                /// Depth loop.
                depth: /// Depth-loop settings (eq. 54-67).
                    #[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
                    struct DepthParams {
                    /// Reaching gain `k = 1/beta_2` [1/s^(2-rho)].
                    k: f64 = 0.88 => real k_z "Depth reaching gain k = 1/beta_2 (eq. 66)" .min(0.0);
                    /// Reaching exponent `rho = p_2/q_2`.
                    rho: f64 = 0.6 => real rho_z "Depth reaching exponent p_2/q_2 (eq. 66)" .range(0.01, 5.0);
                    /// Sliding-surface coefficient `alpha_2` of eq. (56) [1/s].
                    alpha: f64 = 3.0 => real alpha_z "Sliding surface s_2 = sigma_2' + alpha_2 sigma_2 (eq. 56)" .unit("1/s").min(0.0);
                    /// Funnel on the look-ahead depth error [m]. The floor
                    /// `gamma_inf` is raised to what the estimate resolves
                    /// ([`Resolution::funnel_sigma`]); `gamma0` leaves room
                    /// for the look-ahead trim term at the start
                    /// (`docs/controller.md` §6).
                    funnel: FunnelShape {
                        gamma0 = 0.3 => real gamma0_z "Depth funnel gamma_0 (eq. 35)" .unit("m").min(0.0);
                        gamma_inf = 0.05 => real gamma_inf_z "Depth funnel gamma_inf (eq. 35)" .unit("m").min(1e-9);
                        a0 = 0.05 => real a0_z "Depth funnel decay a_0 (eq. 35)" .unit("1/s").min(0.0);
                    }
                    /// Look-ahead distance `l` [m] of the output `y = z - l sin(theta)`;
                    /// `0` is the paper's `y = z` (non-minimum phase).
                    lookahead: f64 = 4.5 => real lookahead "Look-ahead l of the depth output y = z - l sin(theta); 0 = the paper's y = z (non-minimum phase)" .unit("m").range(0.0, 10.0);
                    /// Integral gain on the depth error [1/s] (removes the steady offset a
                    /// model error leaves in the look-ahead trim).
                    integral_gain: f64 = 0.026 => real ki_z "Integral gain on z - z_d (removes the offset model error leaves in the look-ahead trim)" .unit("1/s").min(0.0);
                    /// Bound on the integral correction [m].
                    integral_limit: f64 = 0.3 => real zeta_max "Bound on the integral correction" .unit("m").min(0.0);
                    /// The integral runs only while `|z - z_d|` is below this [m].
                    integral_band: f64 = 0.5 => real zeta_band "Integral runs only while |z - z_d| is below this" .unit("m").min(0.0);
                }
                /// Reaching-law form (both loops).
                law: ReachingLaw = ReachingLaw::Robust => integer reaching_law "0 = paper (eq. 40/67: corrective term divided by F Phi), 1 = robust (multiplied by F Phi)" .int_range(0, 1);
                /// Largest fraction of a sliding variable removed in one step.
                kappa: f64 = 0.022 => real kappa "Largest fraction of a sliding variable removed per step (bandwidth kappa/h)" .range(1e-6, 1.0);
                /// When a funnel is (re-)armed, the error starts at most this fraction of
                /// the way to the boundary.
                arm_margin: f64 = 0.8 => real arm_margin "A (re-)armed funnel starts with |e| <= arm_margin F" .range(0.01, 0.99);
                /// A jump of `u_ref` larger than this re-arms the speed funnel [m/s].
                rearm_threshold_u: f64 = 0.01 => real rearm_threshold_u "A jump of u_ref larger than this re-arms the speed funnel" .unit("m/s").min(0.0);
                /// A jump of `z_ref` larger than this re-arms the depth funnel [m]
                /// (only without reference shaping; a shaped reference is continuous).
                rearm_threshold_z: f64 = 0.01 => real rearm_threshold_z "A jump of z_ref larger than this re-arms the depth funnel (without shaping)" .unit("m").min(0.0);
                /// Shape the depth reference ([`ShaperParams`]); `false` (or a shaper
                /// bandwidth of 0, the same said with a Real for SSP files) to track
                /// `z_ref` (with `z_ref_dot`, `z_ref_ddot`) as given.
                shape_reference: bool = true => boolean shape_reference "Shape z_ref by a slew-rate limit and a 3rd-order filter (false, or shaper_bandwidth = 0: track z_ref, z_ref_dot, z_ref_ddot as given)";
                /// The depth reference shaper, used when `shape_reference`.
                shaper: /// Shaper settings ([`crate::reference::Shaper`]).
                    #[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
                    struct ShaperParams {
                    /// Largest depth rate of the shaped reference [m/s].
                    rate_max: f64 = 0.8 => real z_rate_max "Largest depth rate of the shaped reference" .unit("m/s").min(1e-6);
                    /// Bandwidth of the third-order filter [rad/s].
                    omega: f64 = 0.8 => real shaper_bandwidth "Bandwidth of the 3rd-order reference filter (integrated with omega h <= 0.5 per substep); 0: no shaping, as shape_reference = false (for SSP files, which carry Real values only)" .unit("1/s").range(0.0, 1e3);
                }
                /// The estimator (sensor description, disturbance model).
                estimator: /// Estimator settings ([`crate::estimator::Estimator`]).
                    #[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
                    struct EstimatorParams {
                    /// Depth, speed, pitch, pitch-rate channels, in
                    /// [`Sensor`](crate::estimator::Sensor) order: the default
                    /// AuvDepthSensor (pressure depth, DVL speed) and a
                    /// MEMS-class AHRS (`docs/devices.md`), with
                    /// AuvDepthSensor's names.
                    channels: [Channel; 4] {
                        [$crate::estimator::Sensor::Depth as usize] {
                            sigma = 0.01 => real sigma_z "Depth sensor: noise standard deviation per sample" .unit("m").range(0.0, 1e3);
                            resolution = 0.01 => real resolution_z "Depth sensor: quantisation step (0: none)" .unit("m").range(0.0, 1e3);
                            rate = 10.0 => real rate_z "Depth sensor: sample rate, samples at start time + k / rate (0: every communication point)" .unit("1/s").range(0.0, 1e6);
                            latency = 0.05 => real latency_z "Depth sensor: delay from the true depth to its measurement" .unit("s").range(0.0, 10.0);
                        }
                        [$crate::estimator::Sensor::Speed as usize] {
                            sigma = 0.005 => real sigma_u "Speed sensor (DVL): noise standard deviation per sample" .unit("m/s").range(0.0, 1e3);
                            resolution = 0.001 => real resolution_u "Speed sensor: quantisation step (0: none)" .unit("m/s").range(0.0, 1e3);
                            rate = 5.0 => real rate_u "Speed sensor: sample rate (0: every communication point)" .unit("1/s").range(0.0, 1e6);
                            latency = 0.1 => real latency_u "Speed sensor: delay" .unit("s").range(0.0, 10.0);
                        }
                        [$crate::estimator::Sensor::Pitch as usize] {
                            sigma = 0.001_745_329_251_994_329_5 /* 0.1 deg */ => real sigma_theta "Pitch sensor (AHRS): noise standard deviation per sample" .unit("rad").display("deg").range(0.0, 10.0);
                            resolution = 0.0 => real resolution_theta "Pitch sensor: quantisation step (0: none)" .unit("rad").display("deg").range(0.0, 10.0);
                            rate = 50.0 => real rate_theta "Pitch sensor: sample rate (0: every communication point)" .unit("1/s").range(0.0, 1e6);
                            latency = 0.0 => real latency_theta "Pitch sensor: delay" .unit("s").range(0.0, 10.0);
                        }
                        [$crate::estimator::Sensor::PitchRate as usize] {
                            sigma = 0.000_872_664_625_997_164_8 /* 0.05 deg/s */ => real sigma_q "Pitch-rate sensor (AHRS): noise standard deviation per sample" .unit("rad/s").display("deg/s").range(0.0, 10.0);
                            resolution = 0.0 => real resolution_q "Pitch-rate sensor: quantisation step (0: none)" .unit("rad/s").display("deg/s").range(0.0, 10.0);
                            rate = 50.0 => real rate_q "Pitch-rate sensor: sample rate (0: every communication point)" .unit("1/s").range(0.0, 1e6);
                            latency = 0.0 => real latency_q "Pitch-rate sensor: delay" .unit("s").range(0.0, 10.0);
                        }
                    }
                    /// Every channel exact and at every communication point (the paper's
                    /// setting): noise at the floor of
                    /// [`Sensor::floor`](crate::estimator::Sensor::floor), no latency.
                    ideal: bool = false => boolean ideal_sensors "Exact measurements at every communication point (the paper's setting): the sensor settings above are ignored";
                    /// Whether pitch and pitch rate are measured (an attitude sensor).
                    attitude: bool = false => boolean use_attitude_sensor "Measured pitch and pitch rate (theta_meas, q_meas) enter the estimator";
                    /// The lumped-disturbance model.
                    disturbance: /// The lumped-disturbance model (the extended states).
                        #[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
                        struct DisturbanceModel {
                        /// Random-walk intensities of `d_u`, `b_w`, `b_q`
                        /// [(m/s²)²/s, (m/s²)²/s, (rad/s²)²/s].
                        bias: [f64; 3] {
                            [0] = 0.02 => real dist_bias_u "Random-walk intensity of the lumped surge acceleration d_u" .unit("m2/s5").range(0.0, 1e6);
                            [1] = 2e-8 => real dist_bias_w "Random-walk intensity of the lumped heave acceleration bias b_w" .unit("m2/s5").range(0.0, 1e6);
                            [2] = 3.7e-4 => real dist_bias_q "Random-walk intensity of the lumped pitch acceleration bias b_q" .unit("rad2/s5").range(0.0, 1e6);
                        }
                        /// Oscillator frequencies for heave and pitch [rad/s]; 0 switches the
                        /// oscillator off.
                        omega: [f64; 2] {
                            [0] = 1.0 => real wave_omega_w "Heave disturbance oscillator frequency, rad/s (0: no oscillator)" .unit("1/s").range(0.0, 100.0);
                            [1] = 1.5 => real wave_omega_q "Pitch disturbance oscillator frequency, rad/s (0: no oscillator)" .unit("1/s").range(0.0, 100.0);
                        }
                        /// Relative damping of both oscillators.
                        zeta: f64 = 0.05 => real wave_zeta "Relative damping of both disturbance oscillators" .range(0.0, 10.0);
                        /// Stationary amplitude of the oscillators' acceleration [m/s², rad/s²]
                        /// (driving intensity `2 zeta omega^3 amplitude^2`).
                        amplitude: [f64; 2] {
                            [0] = 0.012 => real wave_amp_w "Heave oscillator: expected amplitude of the heave acceleration" .unit("m/s2").range(0.0, 1e3);
                            [1] = 0.046 => real wave_amp_q "Pitch oscillator: expected amplitude of the pitch acceleration" .unit("rad/s2").range(0.0, 1e3);
                        }
                        /// White-noise intensities on `u'`, `w'`, `q'` (unmodelled fast
                        /// dynamics) [(m/s²)²/s, (m/s²)²/s, (rad/s²)²/s].
                        process: [f64; 3] {
                            [0] = 1e-6 => real process_u "White-noise intensity on u' (unmodelled fast dynamics)" .unit("m2/s3").range(0.0, 1e6);
                            [1] = 1.7e-6 => real process_w "White-noise intensity on w'" .unit("m2/s3").range(0.0, 1e6);
                            [2] = 2.5e-5 => real process_q "White-noise intensity on q'" .unit("rad2/s3").range(0.0, 1e6);
                        }
                        /// Relative uncertainty `eps` of the internal model's coefficients:
                        /// each of `u'`, `w'`, `q'` gets the extra white-noise intensity
                        /// `(eps a)^2 tau`, with `a` the sum of the magnitudes of its
                        /// linearised terms away from the design point (`sum_j |A_ij (x_j -
                        /// x_op,j)| + |B_i (delta - delta_op)|`) and `tau` =
                        /// [`UNCERTAINTY_CORRELATION`](crate::estimator::UNCERTAINTY_CORRELATION):
                        /// a parameter error of that size acting on the present deviation
                        /// from trim. The filter then trusts its model less in a manoeuvre
                        /// than in steady flight.
                        model_uncertainty: f64 = 0.0 => real model_uncertainty "Relative uncertainty of the internal model's coefficients, as state-dependent process noise (0: none)" .range(0.0, 10.0);
                        /// Prior standard deviation of the relative error of the heave
                        /// lift `Z_uw`, the model-error state (`docs/controller.md` §3);
                        /// with `lift_error_walk` 0, 0 leaves it out.
                        lift_error_std: f64 = 0.1 => real lift_error_std "Prior standard deviation of the estimated relative error of the heave lift Z_uw (a model-error state; 0 with lift_error_walk = 0: not estimated)" .range(0.0, 10.0);
                        /// Random-walk intensity of that error [1/s]: it may drift,
                        /// so that it follows the manoeuvres after the dive.
                        lift_error_walk: f64 = 1e-3 => real lift_error_walk "Random-walk intensity of the estimated relative error of Z_uw (0: a constant error)" .unit("1/s").range(0.0, 1e3);
                    }
                    /// Largest prediction substep [s].
                    max_substep: f64 = 0.01 => real observer_max_substep "Largest substep of the estimator's state prediction (Heun's method)" .unit("s").range(1e-6, 1.0);
                }
                /// Communication step the estimator's resolution (funnel floors,
                /// boundary layers) is computed for [s].
                design_step: f64 = 0.01 => real observer_design_step "Communication step the estimator's resolution (funnel floors, boundary layers) is computed for" .unit("s").range(1e-5, 1.0);
                /// Feed the estimated lumped disturbances forward into both laws.
                compensate_drift: bool = true => boolean compensate_drift "Feed the estimated lumped disturbances forward into both laws";
                /// Funnels and boundary layers sized from what the estimate resolves.
                resolution: /// How the funnels and the reaching laws are sized from the
                    /// estimator's stationary error (`docs/controller.md` §5-6): the
                    /// funnel floor is at least `funnel_sigma` standard deviations of
                    /// the estimated error, the boundary layer `layer_sigma` standard
                    /// deviations of the estimated sliding variable.
                    #[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
                    struct Resolution {
                    /// Funnel floor in standard deviations of the error estimate.
                    funnel_sigma: f64 = 8.0 => real funnel_sigma "Each funnel floor is at least this many standard deviations of its error's estimate" .range(0.0, 1e3);
                    /// Boundary-layer half-width in standard deviations of the sliding
                    /// variable's estimate.
                    layer_sigma: f64 = 0.23 => real layer_sigma "Boundary layer of each reaching law: this many standard deviations of its sliding variable's estimate (0: none)" .range(0.0, 1e3);
                }
                /// Bandwidth of the first-order fin-command filter [rad/s] (0: none):
                /// the fin follows the law's command at this rate, so that a jump of
                /// the estimate at a new sample is spread over several steps.
                fin_bandwidth: f64 = 20.0 => real fin_bandwidth "Bandwidth of the first-order fin-command filter, rad/s (0: none; not used with exact measurements: ideal_sensors or all channel settings 0)" .unit("1/s").range(0.0, 1e4);
                /// Actuator limits.
                limits: /// Actuator limits the commands are clamped to.
                    #[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
                    struct Limits {
                    /// `|delta| <= delta_max` [rad].
                    delta_max: f64 = 0.436_332_312_998_582_4 /* 25 deg */ => real delta_max "Fin angle limit" .unit("rad").display("deg").range(1e-6, core::f64::consts::FRAC_PI_2);
                    /// Lowest thrust [N].
                    f_p_min: f64 = -30.0 => real F_P_min "Lowest thrust command" .unit("N");
                    /// Highest thrust [N].
                    f_p_max: f64 = 60.0 => real F_P_max "Highest thrust command" .unit("N");
                }
                /// Depth control is engaged only at `u >= u_min` [m/s] (the fin's
                /// authority scales with `u^2`; at `u = 0` the depth law is singular).
                u_min: f64 = 0.5 => real u_min "Depth control engages at u >= u_min (fin authority ~ u^2)" .unit("m/s").min(1e-3);
            }
            /// The tuned defaults (`docs/controller.md` §11) and the default
            /// sensors.
            pub const DEFAULT;
        }
    };
}

controller_parameter_table!(parameter_tree::parameter_structs, {});
