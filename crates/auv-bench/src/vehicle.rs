//! The four-FMU vehicle (AuvController -> AuvThruster -> AuvPlant ->
//! AuvDepthSensor -> AuvController) natively on the libraries, stepped
//! exactly as the fmpy runner steps the FMUs (Gauss-Seidel in that order,
//! 10 ms): for tuning sweeps over many seeds and cases in milliseconds, and
//! for the Rust tests of the controller with realistic devices. The
//! packaged FMUs are held to the same targets through fmpy in
//! `tests/test_vehicle_system.py` (the same cases, not compared number for
//! number).

use auv_control::{Controller, ControllerParams, Measurements, Output, References};
use auv_devices::sensor::{Channel, ChannelParams};
use auv_devices::thruster::{Thruster, ThrusterParams};
use auv_dynamics::{Inputs, Integrator, State, Vehicle, VehicleParams};
use serde_json::Value;

/// The sensor's noise streams (as `fmu-sensor`): depth, speed, pitch, pitch rate.
pub const STREAMS: [u64; 4] = [1, 2, 3, 4];

/// A run of the vehicle.
#[derive(Clone, Debug)]
pub struct VehicleCase {
    /// The plant's parameters.
    pub plant: VehicleParams,
    /// The paper's disturbances `Z_H = a sin(t + p)`, `M_P = b cos(1.5 t + q)`
    /// as `(a, p, b, q)`.
    pub disturbance: (f64, f64, f64, f64),
    /// Depth, speed, pitch and pitch-rate channels of the sensor, `None`:
    /// ideal (the true value).
    pub sensor: [Option<ChannelParams>; 4],
    /// Sensor noise seed.
    pub seed: u64,
    /// The thruster, `None`: ideal (the demand passes through).
    pub thruster: Option<ThrusterParams>,
    /// The controller.
    pub controller: ControllerParams,
    /// References.
    pub refs: References,
    /// Duration [s].
    pub duration: f64,
    /// Communication step [s].
    pub h: f64,
}

impl VehicleCase {
    /// The paper's scenario with the default devices (AuvThruster,
    /// AuvDepthSensor; pitch and pitch rate from an AHRS of 0.1 deg and
    /// 0.05 deg/s at 50 Hz) and the controller's defaults.
    pub fn realistic(seed: u64) -> VehicleCase {
        VehicleCase {
            plant: VehicleParams::REMUS,
            disturbance: (0.3, 0.0, 0.2, 0.0),
            sensor: [
                Some(ChannelParams::PRESSURE_DEPTH),
                Some(ChannelParams::DVL_SPEED),
                Some(ChannelParams::AHRS_PITCH),
                Some(ChannelParams::AHRS_PITCH_RATE),
            ],
            seed,
            thruster: Some(ThrusterParams::REMUS),
            controller: ControllerParams::DEFAULT,
            refs: References {
                u: 2.0,
                z: 20.0,
                ..References::default()
            },
            duration: 90.0,
            h: 0.01,
        }
    }
}

/// What a run records at every communication point (index `k` is the
/// state at `t_k` and the command computed at `t_k`).
#[derive(Clone, Debug, Default)]
pub struct Trace {
    /// Time [s].
    pub t: Vec<f64>,
    /// True depth [m].
    pub z: Vec<f64>,
    /// True forward speed [m/s].
    pub u: Vec<f64>,
    /// True pitch [rad].
    pub theta: Vec<f64>,
    /// True pitch rate [rad/s].
    pub q: Vec<f64>,
    /// Delivered thrust [N].
    pub thrust: Vec<f64>,
    /// The controller's output at `t_k` (commands for `[t_k, t_k + h]`,
    /// estimates propagated to `t_k + h`).
    pub out: Vec<Output>,
    /// Fin command [rad].
    pub delta: Vec<f64>,
    /// Depth error over its funnel width.
    pub proximity_z: Vec<f64>,
    /// Funnel breaches so far.
    pub breaches: Vec<u32>,
    /// Estimated pitch minus true pitch at `t_k + h` [rad].
    pub theta_error: Vec<f64>,
    /// Estimated pitch rate minus true pitch rate at `t_k + h` [rad/s].
    pub q_error: Vec<f64>,
    /// The controller could not be built or the plant failed: why.
    pub failed: Option<String>,
}

/// Run `case`.
pub fn simulate(case: &VehicleCase) -> Trace {
    let mut tr = Trace::default();
    let Ok(vehicle) = Vehicle::new(case.plant) else {
        tr.failed = Some("plant parameters".into());
        return tr;
    };
    let integrator = Integrator::default();
    let h = case.h;
    let mut s = State {
        u: 1.0,
        ..State::default()
    };
    let truth = |s: &State| [s.z, s.u, s.theta, s.q];
    let mut channels: Vec<Option<Channel>> = case
        .sensor
        .iter()
        .zip(STREAMS)
        .zip(truth(&s))
        .map(|((p, stream), x0)| p.map(|p| Channel::new(p, case.seed, stream, 0.0, x0)))
        .collect();
    let read = |channels: &[Option<Channel>], s: &State| -> [f64; 4] {
        let x = truth(s);
        std::array::from_fn(|i| channels[i].as_ref().map_or(x[i], Channel::output))
    };
    let mut thruster = case.thruster.map(|p| (p, Thruster::new(&p, 0.0, s.u)));
    let y = read(&channels, &s);
    let m0 = Measurements::new(y[1], y[0], y[2], y[3]);
    let mut c = match Controller::new(case.controller, &m0, &case.refs, 0.0) {
        Ok(c) => c,
        Err(e) => {
            tr.failed = Some(e.to_string());
            return tr;
        }
    };
    let (a, p, b, q) = case.disturbance;
    let n = (case.duration / h).round() as usize;
    for k in 0..n {
        let t = k as f64 * h;
        let y = read(&channels, &s);
        let o = c.step(t, h, &Measurements::new(y[1], y[0], y[2], y[3]), &case.refs);
        tr.t.push(t);
        tr.z.push(s.z);
        tr.u.push(s.u);
        tr.theta.push(s.theta);
        tr.q.push(s.q);
        tr.out.push(o);
        tr.delta.push(o.delta);
        tr.proximity_z.push(o.e_z.abs() / o.funnel_z);
        tr.breaches.push(o.breaches);
        let thrust = match thruster.as_mut() {
            Some((tp, th)) => {
                th.step(tp, o.f_p, s.u, h);
                th.thrust
            }
            None => o.f_p,
        };
        tr.thrust.push(thrust);
        let inputs = Inputs {
            f_p: thrust,
            delta: o.delta,
            z_h: a * (t + p).sin(),
            m_p: b * (1.5 * t + q).cos(),
        };
        match integrator.step(&vehicle, &s, &inputs, h) {
            Ok(next) => s = next,
            Err(e) => {
                tr.failed = Some(format!("t = {t}: {e}"));
                return tr;
            }
        }
        tr.theta_error.push(o.theta_hat - s.theta);
        tr.q_error.push(o.q_hat - s.q);
        let x = truth(&s);
        for (ch, xi) in channels.iter_mut().zip(x) {
            if let Some(Err(e)) = ch.as_mut().map(|ch| ch.step(t + h, xi)) {
                tr.failed = Some(e.to_string());
                return tr;
            }
        }
    }
    tr
}

/// The metrics of docs/controller.md §13 for a run to a constant depth `z_ref`.
#[derive(Clone, Copy, Debug, Default, serde::Serialize)]
pub struct Metrics {
    /// Largest `|z - z_ref|` over the last 10 s [m].
    pub last_10s: f64,
    /// RMS of `z - z_ref` over 60-90 s (or the last third) [m].
    pub rms_60_90: f64,
    /// Standard deviation of the fin after 40 s [rad].
    pub fin_std: f64,
    /// RMS of the fin's step-to-step increments after 10 s [rad].
    pub fin_increments: f64,
    /// RMS of the fin's deviation from its centred 1 s moving average
    /// after 40 s [rad].
    pub fin_dev_ma: f64,
    /// Funnel breaches.
    pub breaches: u32,
    /// Largest depth error over its funnel width after the first step.
    pub closest_z: f64,
    /// First time after which `|z - z_ref| <= 2 %` of `z_ref` [s].
    pub settle_2pct: f64,
    /// Largest depth overshoot [m].
    pub overshoot: f64,
    /// RMS of `u - u_ref` after 40 s [m/s].
    pub u_rms: f64,
    /// RMS of the thrust command's step-to-step increments after 10 s [N].
    pub f_p_increments: f64,
    /// RMS pitch estimation error after 5 s [rad].
    pub theta_error_rms: f64,
    /// RMS pitch-rate estimation error after 5 s [rad/s].
    pub q_error_rms: f64,
}

fn rms(x: impl Iterator<Item = f64>) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for v in x {
        s += v * v;
        n += 1;
    }
    if n == 0 { 0.0 } else { (s / n as f64).sqrt() }
}

/// The metrics of `tr` against the constant references `z_ref`, `u_ref`.
pub fn metrics(tr: &Trace, z_ref: f64, u_ref: f64) -> Metrics {
    let t_end = tr.t.last().copied().unwrap_or(0.0) + tr.t.get(1).copied().unwrap_or(0.0);
    let pick = |from: f64, to: f64| {
        tr.t.iter()
            .enumerate()
            .filter(move |(_, t)| **t >= from - 1e-9 && **t <= to + 1e-9)
            .map(|(i, _)| i)
    };
    let last_10s = pick(t_end - 10.0, t_end)
        .map(|i| (tr.z[i] - z_ref).abs())
        .fold(0.0, f64::max);
    let rms_60_90 = rms(pick(60.0, 90.0).map(|i| tr.z[i] - z_ref));
    let after40: Vec<usize> = pick(40.0, t_end).collect();
    let mean = after40.iter().map(|&i| tr.delta[i]).sum::<f64>() / after40.len().max(1) as f64;
    let fin_std = rms(after40.iter().map(|&i| tr.delta[i] - mean));
    let inc: Vec<usize> = pick(10.0, t_end).collect();
    let fin_increments = rms(inc.windows(2).map(|w| tr.delta[w[1]] - tr.delta[w[0]]));
    let half = 50usize;
    let fin_dev_ma = rms(after40
        .iter()
        .filter(|&&i| i >= half && i + half < tr.delta.len())
        .map(|&i| {
            let window = &tr.delta[i - half..i + half];
            tr.delta[i] - window.iter().sum::<f64>() / window.len() as f64
        }));
    let settle =
        tr.z.iter()
            .rposition(|z| (z - z_ref).abs() > 0.02 * z_ref.abs())
            .map_or(0.0, |i| tr.t.get(i + 1).copied().unwrap_or(f64::INFINITY));
    Metrics {
        last_10s,
        rms_60_90,
        fin_std,
        fin_increments,
        fin_dev_ma,
        breaches: tr.breaches.last().copied().unwrap_or(0),
        closest_z: tr.proximity_z.iter().skip(1).copied().fold(0.0, f64::max),
        settle_2pct: settle,
        overshoot: tr.z.iter().map(|z| z - z_ref).fold(0.0, f64::max),
        u_rms: rms(after40.iter().map(|&i| tr.u[i] - u_ref)),
        f_p_increments: rms(inc.windows(2).map(|w| tr.out[w[1]].f_p - tr.out[w[0]].f_p)),
        theta_error_rms: rms(pick(5.0, t_end).map(|i| tr.theta_error[i])),
        q_error_rms: rms(pick(5.0, t_end).map(|i| tr.q_error[i])),
    }
}

/// Apply tuning overrides from a JSON object (controller and sensor
/// settings by short names; see `examples/tune.rs`).
pub fn apply_overrides(case: &mut VehicleCase, v: &Value) {
    let c = &mut case.controller.clone();
    apply_controller(c, v);
    case.controller = *c;
    apply_sensor(case, v);
    apply_plant(case, v);
}

fn apply_controller(c: &mut auv_control::ControllerParams, v: &Value) {
    let e = &mut c.estimator;
    let d = &mut e.disturbance;
    let f = |k: &str| v.get(k).and_then(Value::as_f64);
    macro_rules! set {
        ($key:literal, $field:expr) => {
            if let Some(x) = f($key) {
                $field = x;
            }
        };
    }
    set!("k_z", c.depth.k);
    set!("rho_z", c.depth.rho);
    set!("alpha_z", c.depth.alpha);
    set!("gamma0_z", c.depth.funnel.gamma0);
    set!("gamma_inf_z", c.depth.funnel.gamma_inf);
    set!("a0_z", c.depth.funnel.a0);
    set!("lookahead", c.depth.lookahead);
    set!("ki_z", c.depth.integral_gain);
    set!("k_u", c.speed.k);
    set!("k_u_exact", c.speed.k_exact);
    set!("gamma_inf_u", c.speed.funnel.gamma_inf);
    set!("a0_u", c.speed.funnel.a0);
    set!("rho_u", c.speed.rho);
    set!("gamma0_u", c.speed.funnel.gamma0);
    set!("kappa", c.kappa);
    set!("fin_bandwidth", c.fin_bandwidth);
    set!("funnel_sigma", c.resolution.funnel_sigma);
    set!("layer_sigma", c.resolution.layer_sigma);
    set!("bias_u", d.bias[0]);
    set!("bias_w", d.bias[1]);
    set!("bias_q", d.bias[2]);
    set!("omega_w", d.omega[0]);
    set!("omega_q", d.omega[1]);
    set!("zeta", d.zeta);
    set!("amp_w", d.amplitude[0]);
    set!("amp_q", d.amplitude[1]);
    set!("proc_u", d.process[0]);
    set!("proc_w", d.process[1]);
    set!("proc_q", d.process[2]);
    set!("model_uncertainty", d.model_uncertainty);
    set!("lift_error_std", d.lift_error_std);
    set!("lift_error_walk", d.lift_error_walk);
}

/// `"plant": {"M_uw": 19.2, ...}` (AuvPlant's parameter names) and
/// `"disturbance": [a, p, b, q]` set the plant and its disturbances.
fn apply_plant(case: &mut VehicleCase, v: &Value) {
    use vehicle_params::VEHICLE_PARAMETERS as T;
    if let Some(map) = v.get("plant").and_then(Value::as_object) {
        let mut values: Vec<f64> = T
            .iter()
            .map(|var| match var.ty {
                model_description::VarType::Real { start, .. } => start.unwrap_or(0.0),
                _ => 0.0,
            })
            .collect();
        for (name, x) in map {
            if let (Some(i), Some(x)) = (T.iter().position(|var| var.name == name), x.as_f64()) {
                values[i] = x;
            }
        }
        if let Ok(p) = vehicle_params::vehicle_params(&T, |vr| values[vr as usize]) {
            case.plant = p;
        }
    }
    if let Some(a) = v.get("disturbance").and_then(Value::as_array) {
        let x: Vec<f64> = a.iter().filter_map(Value::as_f64).collect();
        if x.len() == 4 {
            case.disturbance = (x[0], x[1], x[2], x[3]);
        }
    }
}

fn apply_sensor(case: &mut VehicleCase, v: &Value) {
    // Sensor overrides: "sensor_z": [sigma, resolution, rate, latency] sets
    // the true sensor and the controller's description of it.
    for (i, key) in ["sensor_z", "sensor_u", "sensor_theta", "sensor_q"]
        .iter()
        .enumerate()
    {
        if let Some(a) = v.get(*key).and_then(Value::as_array) {
            let x: Vec<f64> = a.iter().filter_map(Value::as_f64).collect();
            if x.len() == 4 {
                if let Some(ch) = case.sensor[i].as_mut() {
                    (ch.sigma, ch.resolution, ch.rate, ch.latency) = (x[0], x[1], x[2], x[3]);
                }
                let d = &mut case.controller.estimator.channels[i];
                (d.sigma, d.resolution, d.rate, d.latency) = (x[0], x[1], x[2], x[3]);
            }
        }
    }
    if let Some(b) = v.get("compensate_drift").and_then(Value::as_bool) {
        case.controller.compensate_drift = b;
    }
}

/// A named case of the tuning sweeps: `+`-joined parts of `nominal`,
/// `hydro-0.8`, `hydro-1.2`, `all-0.8`, `all-1.2` (the plant's parameters
/// scaled), `ahrs` (the controller uses pitch and pitch rate), `ideal`
/// (ideal devices, `ideal_sensors`), `exact` (ideal devices, the
/// controller at its defaults), `calm` (no disturbances), e.g.
/// `ideal+hydro-0.8`.
pub fn named_case(name: &str, seed: u64) -> VehicleCase {
    let mut c = VehicleCase::realistic(seed);
    let remus = VehicleParams::REMUS;
    for part in name.split('+') {
        match part {
            "hydro-0.8" => c.plant = remus.scale_hydrodynamics(0.8),
            "hydro-1.2" => c.plant = remus.scale_hydrodynamics(1.2),
            "all-0.8" => c.plant = remus.scale_all(0.8),
            "all-1.2" => c.plant = remus.scale_all(1.2),
            "ahrs" => c.controller.estimator.attitude = true,
            "calm" => c.disturbance = (0.0, 0.0, 0.0, 0.0),
            // exact measurements and thrust, the controller not told so
            "exact" => {
                c.sensor = [None; 4];
                c.thruster = None;
            }
            "ideal" => {
                c.sensor = [None; 4];
                c.thruster = None;
                c.controller.estimator.ideal = true;
            }
            _ => {}
        }
    }
    c
}
