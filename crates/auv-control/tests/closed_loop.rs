//! The controller in closed loop with the plant library (no FMI): the
//! metrics of docs/controller.md §12 at the default settings, and the paper's printed forms
//! failing as `docs/controller.md` says. The same scenarios run through the
//! packaged FMUs in `tests/test_closed_loop.py`.

use auv_control::{Controller, ControllerParams, Measurements, Output, ReachingLaw, References};
use auv_dynamics::{Inputs, Integrator, State, Vehicle, VehicleParams};

struct Run {
    t: Vec<f64>,
    x: Vec<State>,
    out: Vec<Output>,
}

/// What changes over a run: references, sensor dropouts, extra loads.
struct Events {
    /// References at `t`.
    refs: fn(f64) -> References,
    /// `(u_valid, z_valid)` at `t`.
    valid: fn(f64) -> (bool, bool),
    /// Extra `(Z_H, M_P)` at `t` on top of the paper's disturbances.
    load: fn(f64) -> (f64, f64),
}

const PAPER_REFS: fn(f64) -> References = |_| References {
    u: 2.0,
    z: 20.0,
    ..References::default()
};

const NOMINAL: Events = Events {
    refs: PAPER_REFS,
    valid: |_| (true, true),
    load: |_| (0.0, 0.0),
};

fn simulate(plant: VehicleParams, disturbed: bool, ctrl: ControllerParams, t_end: f64) -> Run {
    simulate_events(plant, disturbed, ctrl, t_end, &NOMINAL)
}

fn simulate_events(
    plant: VehicleParams,
    disturbed: bool,
    ctrl: ControllerParams,
    t_end: f64,
    events: &Events,
) -> Run {
    let h = 0.01;
    let vehicle = Vehicle::new(plant).expect("plant parameters");
    let integrator = Integrator::default();
    let mut s = State {
        u: 1.0,
        ..State::default()
    };
    let meas = |s: &State| Measurements::new(s.u, s.z, s.theta, s.q);
    let mut c = Controller::new(ctrl, &meas(&s), &(events.refs)(0.0), 0.0).expect("controller");
    let mut run = Run {
        t: vec![],
        x: vec![],
        out: vec![],
    };
    let n = (t_end / h).round() as usize;
    for k in 0..n {
        let t = k as f64 * h;
        let (u_valid, z_valid) = (events.valid)(t);
        // A missing measurement carries garbage; the controller must not read it.
        let mut m = meas(&s);
        (m.u_valid, m.z_valid) = (u_valid, z_valid);
        if !u_valid {
            m.u = f64::NAN;
        }
        if !z_valid {
            m.z = f64::NAN;
        }
        let o = c.step(t, h, &m, &(events.refs)(t));
        run.t.push(t);
        run.x.push(s);
        run.out.push(o);
        let (z_extra, m_extra) = (events.load)(t);
        let inputs = Inputs {
            f_p: o.f_p,
            delta: o.delta,
            z_h: z_extra + if disturbed { 0.3 * t.sin() } else { 0.0 },
            m_p: m_extra
                + if disturbed {
                    0.2 * (1.5 * t).cos()
                } else {
                    0.0
                },
        };
        match integrator.step(&vehicle, &s, &inputs, h) {
            Ok(next) => s = next,
            Err(_) => break,
        }
    }
    run
}

/// The paper's setting: exact measurements at every communication point
/// (`ideal_sensors`), the default parameters otherwise.
const PAPER: ControllerParams = {
    let mut p = ControllerParams::DEFAULT;
    p.estimator.ideal = true;
    p
};

/// Every command finite and within the actuator limits.
fn commands_sane(run: &Run, p: &ControllerParams, name: &str) {
    for (t, o) in run.t.iter().zip(&run.out) {
        let values = [
            o.f_p,
            o.delta,
            o.w_hat,
            o.q_hat,
            o.theta_hat,
            o.z_dot_hat,
            o.e_z,
            o.e_u,
        ];
        assert!(
            values.iter().all(|v| v.is_finite()),
            "{name}: t = {t}: {o:?}"
        );
        assert!(
            o.delta.abs() <= p.limits.delta_max,
            "{name}: t = {t}: delta {}",
            o.delta
        );
        assert!(
            o.f_p >= p.limits.f_p_min && o.f_p <= p.limits.f_p_max,
            "{name}: t = {t}: F_P {}",
            o.f_p
        );
    }
}

fn max_over(run: &Run, from: f64, to: f64, value: impl Fn(&State) -> f64) -> f64 {
    run.t
        .iter()
        .zip(&run.x)
        .filter(|(t, _)| **t >= from && **t < to)
        .map(|(_, s)| value(s).abs())
        .fold(0.0, f64::max)
}

/// The depth funnel of the first design (0.07/0.03/0.1), tighter than the
/// default: the paper's forms are shown to fail against the funnel they were
/// compared with (docs/controller.md).
fn tight_depth_funnel(mut p: ControllerParams) -> ControllerParams {
    p.depth.funnel = auv_control::funnel::FunnelShape {
        gamma0: 0.07,
        gamma_inf: 0.03,
        a0: 0.1,
    };
    p
}

fn settle(run: &Run, value: impl Fn(&State) -> f64, target: f64, tol: f64) -> f64 {
    let last_bad = run.x.iter().rposition(|s| (value(s) - target).abs() > tol);
    match last_bad {
        None => 0.0,
        Some(i) if i + 1 < run.t.len() => run.t[i + 1],
        Some(_) => f64::INFINITY,
    }
}

fn closest_approach(run: &Run) -> (f64, f64) {
    let fz = run
        .out
        .iter()
        .map(|o| o.e_z.abs() / o.funnel_z)
        .fold(0.0, f64::max);
    let fu = run
        .out
        .iter()
        .map(|o| o.e_u.abs() / o.funnel_u)
        .fold(0.0, f64::max);
    (fu, fz)
}

#[test]
fn nominal_meets_issue_3_metrics() {
    let run = simulate(VehicleParams::REMUS, false, PAPER, 90.0);
    let u_settle = settle(&run, |s| s.u, 2.0, 0.04);
    let z_settle = settle(&run, |s| s.z, 20.0, 0.4);
    let overshoot = run.x.iter().map(|s| s.z - 20.0).fold(0.0, f64::max);
    let last = run.x.last().expect("ran");
    let (fu, fz) = closest_approach(&run);
    let breaches = run.out.last().expect("ran").breaches;
    let after5: Vec<usize> = (0..run.t.len()).filter(|&i| run.t[i] >= 5.0).collect();
    let obs_theta = after5
        .iter()
        .map(|&i| (run.out[i].theta_hat - run.x[i].theta).abs())
        .fold(0.0, f64::max);
    let obs_q = after5
        .iter()
        .map(|&i| (run.out[i].q_hat - run.x[i].q).abs())
        .fold(0.0, f64::max);
    let obs_w = after5
        .iter()
        .map(|&i| (run.out[i].w_hat - run.x[i].w).abs())
        .fold(0.0, f64::max);
    let delta_max = run.out.iter().map(|o| o.delta.abs()).fold(0.0, f64::max);
    println!(
        "u_settle {u_settle} z_settle {z_settle} overshoot {overshoot:e} final {:e} fu {fu} fz {fz} \
         obs theta {} deg q {} deg/s w {obs_w} delta_max {} deg",
        (last.z - 20.0).abs(),
        obs_theta.to_degrees(),
        obs_q.to_degrees(),
        delta_max.to_degrees()
    );
    // The paper's transient (its Figure 2): with exact measurements the
    // speed loop takes k_u_exact (1.7 s; 4.5 s with the sampled sensors'
    // k_u, which keeps the DVL's noise from the thrust).
    assert!(u_settle <= 2.0, "{u_settle}");
    assert!(z_settle <= 45.0);
    assert!(overshoot <= 0.02);
    assert!((last.z - 20.0).abs() <= 0.005);
    assert_eq!(breaches, 0);
    assert!(fu < 1.0 && fz < 1.0);
    assert!(obs_theta.to_degrees() <= 1.0 && obs_q.to_degrees() <= 1.5 && obs_w <= 0.03);
    assert!(delta_max <= PAPER.limits.delta_max);
}

fn hydro(f: f64) -> VehicleParams {
    VehicleParams::REMUS.scale_hydrodynamics(f)
}

#[test]
fn robustness_cases_settle_without_breach() {
    let cases = [
        ("disturbances", VehicleParams::REMUS),
        ("hydro x0.8", hydro(0.8)),
        ("hydro x1.2", hydro(1.2)),
        ("all x0.8", VehicleParams::REMUS.scale_all(0.8)),
        ("all x1.2", VehicleParams::REMUS.scale_all(1.2)),
    ];
    for (name, plant) in cases {
        let run = simulate(plant, true, PAPER, 90.0);
        let z_settle = settle(&run, |s| s.z, 20.0, 0.4);
        let last10 = run
            .t
            .iter()
            .zip(&run.x)
            .filter(|(t, _)| **t >= 80.0)
            .map(|(_, s)| (s.z - 20.0).abs())
            .fold(0.0, f64::max);
        let (fu, fz) = closest_approach(&run);
        let breaches = run.out.last().expect("ran").breaches;
        println!("{name}: z_settle {z_settle} last10 {last10} fu {fu} fz {fz} breaches {breaches}");
        assert!(z_settle <= 60.0, "{name}");
        assert!(last10 <= 0.03, "{name}");
        assert_eq!(breaches, 0, "{name}");
    }
}

/// The paper's depth output y = z (look-ahead l = 0) is non-minimum phase
/// (zero at +14.1 1/s): its exact inversion diverges within seconds.
#[test]
fn paper_output_without_lookahead_diverges() {
    let mut p = PAPER;
    p.depth.lookahead = 0.0;
    let run = simulate(VehicleParams::REMUS, false, p, 10.0);
    let worst_pitch = run.x.iter().map(|s| s.theta.abs()).fold(0.0, f64::max);
    let t_diverge = run
        .t
        .iter()
        .zip(&run.x)
        .find(|(_, s)| s.theta.abs() > 1.0)
        .map(|(t, _)| *t);
    println!(
        "l = 0: |theta| max {} deg, |theta| > 57 deg at t = {t_diverge:?}",
        worst_pitch.to_degrees()
    );
    assert!(worst_pitch > 1.0, "pitch beyond 57 deg");
    assert!(t_diverge.is_some_and(|t| t < 5.0));
}

/// The printed reaching law (corrective term divided by F Phi), all else
/// equal, lets the depth error leave its funnel under +/-20 % model error
/// in more cases than the robust form (multiplied by F Phi), and the
/// robust form in none where the printed one keeps inside; with the speed
/// loop of the sampled sensors (`k_u_exact = k_u`: a long acceleration
/// while the depth loop dives; with the paper's fast speed transient
/// neither form breaches in these four cases). The robust form's one case
/// is every parameter x0.8, at the funnel's edge (0.992 of it before the
/// speed law's disturbance filter of docs/controller.md §8).
#[test]
fn paper_reaching_law_breaches_the_funnel_under_model_error() {
    let cases = [
        hydro(0.8),
        hydro(1.2),
        VehicleParams::REMUS.scale_all(0.8),
        VehicleParams::REMUS.scale_all(1.2),
    ];
    let breached = |law: ReachingLaw| {
        let mut p = tight_depth_funnel(PAPER);
        p.law = law;
        p.speed.k_exact = p.speed.k;
        cases
            .iter()
            .map(|plant| {
                simulate(*plant, true, p, 90.0)
                    .out
                    .last()
                    .expect("ran")
                    .breaches
                    > 0
            })
            .collect::<Vec<bool>>()
    };
    let (paper, robust) = (breached(ReachingLaw::Paper), breached(ReachingLaw::Robust));
    let count = |b: &[bool]| b.iter().filter(|x| **x).count();
    println!(
        "of 4 parameter-error cases, the paper's reaching law breaches the funnel in {:?}, the robust one in {:?}",
        paper, robust
    );
    assert!(count(&paper) >= 2 && count(&robust) < count(&paper));
    assert!(
        robust.iter().zip(&paper).all(|(r, p)| !r || *p),
        "the robust form breaches alone"
    );
}

/// Without reference shaping the funnel must contain the 20 m step error;
/// the implied demand e' ~ -a0 e exceeds what the vehicle can dive.
#[test]
fn unshaped_step_saturates_and_pitches_steeply() {
    let mut p = tight_depth_funnel(PAPER);
    p.shape_reference = false;
    let run = simulate(VehicleParams::REMUS, false, p, 90.0);
    let worst_pitch = run.x.iter().map(|s| s.theta.abs()).fold(0.0, f64::max);
    let saturated = run
        .out
        .iter()
        .filter(|o| (o.delta.abs() - p.limits.delta_max).abs() < 1e-12)
        .count();
    let overshoot = run.x.iter().map(|s| s.z - 20.0).fold(0.0, f64::max);
    let (_, fz) = closest_approach(&run);
    println!(
        "unshaped: pitch {} deg, {saturated} saturated steps, overshoot {overshoot}, closest approach {fz}",
        worst_pitch.to_degrees()
    );
    assert!(worst_pitch.to_degrees() > 50.0 && saturated > 100 && overshoot > 0.02 && fz > 0.8);
}

/// At any speed the outputs stay finite and within the limits; below the
/// threshold the fin is held at 0.
#[test]
fn low_speed_is_safe() {
    let p = PAPER;
    for u in [0.0, 0.2, 0.49, -0.5] {
        let m = Measurements::new(u, 3.0, 0.0, 0.0);
        let r = References {
            u: 0.0,
            z: 20.0,
            ..References::default()
        };
        let mut c = Controller::new(p, &m, &r, 0.0).expect("controller");
        for k in 0..500 {
            let o = c.step(k as f64 * 0.01, 0.01, &m, &r);
            assert!(
                [
                    o.f_p,
                    o.delta,
                    o.w_hat,
                    o.q_hat,
                    o.theta_hat,
                    o.z_dot_hat,
                    o.e_z,
                    o.funnel_z
                ]
                .iter()
                .all(|x| x.is_finite())
            );
            assert_eq!(o.delta, 0.0, "u = {u}");
            assert!(!o.depth_active);
            assert!(o.f_p >= p.limits.f_p_min && o.f_p <= p.limits.f_p_max);
        }
    }
}

struct DropoutRun {
    /// Largest `|z - 20|` from the start of the dropout to 10 s after it.
    z_dev: f64,
    /// Largest `|u - 2|` over the same window.
    u_dev: f64,
    /// Largest `|z - 20|` over the last 5 s (90-95 s).
    last: f64,
    breaches: u32,
}

fn dropout(valid: fn(f64) -> (bool, bool), from: f64, name: &str) -> DropoutRun {
    let p = PAPER;
    let events = Events { valid, ..NOMINAL };
    let run = simulate_events(VehicleParams::REMUS, true, p, 95.0, &events);
    commands_sane(&run, &p, name);

    let r = DropoutRun {
        z_dev: max_over(&run, from, from + 10.0, |s| s.z - 20.0),
        u_dev: max_over(&run, from, from + 10.0, |s| s.u - 2.0),
        last: max_over(&run, 90.0, 95.0, |s| s.z - 20.0),
        breaches: run.out.last().expect("ran").breaches,
    };
    println!(
        "{name}: max |z - 20| {} m, max |u - 2| {} m/s over the 10 s from the dropout, last 5 s \
         {} m, breaches {}",
        r.z_dev, r.u_dev, r.last, r.breaches
    );
    r
}

/// Short dropouts (1 s of depth at t = 50 s, 3 s of speed at t = 70 s; the
/// readings are NaN and flagged invalid; the estimator predicts): the loop rides through on prediction, stays at depth and
/// inside its funnels.
#[test]
fn short_sensor_dropouts_are_bridged_by_prediction() {
    let depth = dropout(
        |t| (true, !(50.0..51.0).contains(&t)),
        50.0,
        "1 s depth dropout",
    );
    let speed = dropout(
        |t| (!(70.0..73.0).contains(&t), true),
        70.0,
        "3 s speed dropout",
    );
    for r in [&depth, &speed] {
        assert!(r.z_dev <= 0.05 && r.u_dev <= 0.02 && r.last <= 0.03 && r.breaches == 0);
    }
}

/// Depth dropouts of 3 s and 10 s at t = 50 s: the estimator predicts the
/// vehicle from its model with the applied commands; the open-loop pitch
/// mode (+0.83 1/s) and the unmeasured pitching moment make that
/// prediction drift, so a 3 s dropout moves the depth by centimetres and a
/// 10 s one by decimetres; the funnel is suspended during the dropout and
/// re-armed when the sensor returns (no breach after 3 s; after 10 s the
/// catch-up transient may breach the re-armed funnel, counted), and the
/// loop recovers.
/// Every command stays finite and within limits.
#[test]
fn long_depth_dropouts_drift_then_recover() {
    let three = dropout(
        |t| (true, !(50.0..53.0).contains(&t)),
        50.0,
        "3 s depth dropout",
    );
    assert!(three.z_dev <= 0.05 && three.last <= 0.03 && three.breaches == 0);
    let ten = dropout(
        |t| (true, !(50.0..60.0).contains(&t)),
        50.0,
        "10 s depth dropout",
    );
    assert!(
        ten.z_dev > three.z_dev,
        "a longer prediction drifts further"
    );
    assert!(ten.z_dev <= 1.0 && ten.last <= 0.05);
}

/// Reference steps after settling: depth 20 -> 30 m at t = 60 s and speed
/// 2 -> 1.5 m/s at t = 40 s; the funnels re-arm around the new errors (no
/// breach is counted), and both settle.
#[test]
fn reference_steps_rearm_and_settle() {
    let p = PAPER;
    let events = Events {
        refs: |t| References {
            u: if t < 40.0 { 2.0 } else { 1.5 },
            z: if t < 60.0 { 20.0 } else { 30.0 },
            ..References::default()
        },
        ..NOMINAL
    };
    let run = simulate_events(VehicleParams::REMUS, true, p, 120.0, &events);
    commands_sane(&run, &p, "reference steps");
    let u_end = max_over(&run, 50.0, 60.0, |s| s.u - 1.5);
    let z_end = max_over(&run, 110.0, 120.0, |s| s.z - 30.0);
    let overshoot = run.x.iter().map(|s| s.z - 30.0).fold(0.0, f64::max);
    let breaches = run.out.last().expect("ran").breaches;
    println!(
        "reference steps: |u - 1.5| over 50-60 s {u_end}, |z - 30| over 110-120 s {z_end}, \
         overshoot {overshoot}, breaches {breaches}"
    );
    assert!(u_end <= 0.02 && z_end <= 0.05 && overshoot <= 0.05);
    assert_eq!(breaches, 0);
}

/// A 2 s pitching-moment kick of 30 N.m (150 times the paper's disturbance)
/// at t = 60 s pushes the depth error out of its funnel: the controller
/// counts the breach, re-arms the funnel around the error and recovers,
/// with every command finite and within limits throughout.
#[test]
fn funnel_escape_is_counted_rearmed_and_recovered() {
    let p = PAPER;
    let events = Events {
        load: |t| (0.0, if (60.0..62.0).contains(&t) { 30.0 } else { 0.0 }),
        ..NOMINAL
    };
    let run = simulate_events(VehicleParams::REMUS, true, p, 120.0, &events);
    commands_sane(&run, &p, "kick");
    let breaches = run.out.last().expect("ran").breaches;
    let worst = max_over(&run, 60.0, 120.0, |s| s.z - 20.0);
    let last = max_over(&run, 110.0, 120.0, |s| s.z - 20.0);
    let last_breach = run
        .out
        .windows(2)
        .zip(&run.t[1..])
        .filter(|(w, _)| w[1].breaches > w[0].breaches)
        .map(|(_, t)| *t)
        .fold(f64::NAN, f64::max);
    println!(
        "kick: breaches {breaches}, last at t = {last_breach} s, max |z - 20| {worst} m, last \
         10 s {last} m"
    );
    assert!(
        breaches >= 1,
        "the kick must push the error out of the funnel"
    );
    assert!(
        last_breach < 80.0,
        "the funnel holds again within 20 s of the kick"
    );
    // The estimator's pitch oscillator (1.5 rad/s, zeta 0.05) rings after
    // the kick with a decay time 1/(zeta omega) of 13 s: 50 s later the
    // depth is back within 10 cm, and settling.
    assert!(worst > 0.1 && last <= 0.1);
}
