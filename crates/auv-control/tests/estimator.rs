//! The extended state estimator (`auv_control::estimator`, docs/controller.md
//! §3): its model pieces against the internal model, its discretisation
//! against the exact exponential, latency compensation against a filter
//! that gets the same measurements on time, the stationary resolution
//! against the running covariance, and the sample clock.

use auv_control::estimator::{
    Channel, Commands, DesignPoint, DisturbanceModel, Estimator, EstimatorParams, Ix, N, Sensor,
    Start, Vector, discretise, jacobian, rates,
};
use auv_control::{ControllerParams, InternalModel};
use auv_dynamics::{Inputs, Integrator, State, Vehicle, VehicleParams, level_trim};
use nalgebra::SMatrix;

fn model() -> InternalModel {
    InternalModel::new(VehicleParams::REMUS).expect("model")
}

const DM: DisturbanceModel = ControllerParams::DEFAULT.estimator.disturbance;

/// The level trim at 2 m/s as a state of the twelve, and its commands.
fn trim() -> (Vector, Commands) {
    let m = model();
    let t = level_trim(m.vehicle(), 2.0, 0.0, 0.0).expect("trim");
    let mut x = Vector::zeros();
    x[Ix::U as usize] = 2.0;
    x[Ix::W as usize] = t.w;
    x[Ix::Theta as usize] = t.theta;
    (
        x,
        Commands {
            delta: t.delta,
            f_p: t.f_p,
        },
    )
}

/// The vehicle rows of the estimator's rates are the plant's eq. (1) plus
/// the lumped disturbances, which enter w' and q' as accelerations, with
/// the model-error state's `Z_uw (1 + e_Zuw)` in the plant.
#[test]
fn rates_are_the_plant_equations_plus_the_lumped_disturbances() {
    let m = model();
    let mut x = Vector::zeros();
    x.copy_from_slice(&[
        1.8, 0.05, -0.02, -0.1, 12.0, 0.003, 0.004, -0.006, 0.002, 0.01, -0.003, 0.02, 0.15,
    ]);
    // The model-error state is a relative error of Z_uw: the plant with
    // Z_uw (1 + e_Zuw) has the model's rates.
    let v = Vehicle::new(VehicleParams {
        z_uw: VehicleParams::REMUS.z_uw * (1.0 + x[Ix::Zuw as usize]),
        ..VehicleParams::REMUS
    })
    .expect("vehicle");
    let c = Commands {
        delta: 0.07,
        f_p: 4.0,
    };
    let r = rates(&m, &DM, &x, c);
    let s = State {
        u: x[0],
        w: x[1],
        q: x[2],
        theta: x[3],
        z: x[4],
        x: 0.0,
    };
    let d = v.derivatives(
        &s,
        &Inputs {
            f_p: c.f_p,
            delta: c.delta,
            z_h: 0.0,
            m_p: 0.0,
        },
    );
    let on = |o: f64| if o > 0.0 { 1.0 } else { 0.0 };
    let d_w = x[Ix::Bw as usize] + on(DM.omega[0]) * x[Ix::Ow1 as usize];
    let d_q = x[Ix::Bq as usize] + on(DM.omega[1]) * x[Ix::Oq1 as usize];
    for (got, want) in [
        (r[0], d.u + x[Ix::Du as usize]),
        (r[1], d.w + d_w),
        (r[2], d.q + d_q),
        (r[3], d.theta),
        (r[4], d.z),
    ] {
        assert!(
            (got - want).abs() <= 1e-12 * want.abs().max(1.0),
            "{got} vs {want}"
        );
    }
    // The oscillators: x1' = x2, x2' = -omega^2 x1 - 2 zeta omega x2.
    let (o1, o2) = (x[Ix::Oq1 as usize], x[Ix::Oq2 as usize]);
    let om = DM.omega[1];
    assert!((r[Ix::Oq1 as usize] - o2).abs() < 1e-15);
    assert!((r[Ix::Oq2 as usize] + om * om * o1 + 2.0 * DM.zeta * om * o2).abs() < 1e-15);
}

/// The Jacobian (differences in the vehicle states, exact elsewhere)
/// against central differences of the rates in every state (to 1e-4: the
/// drag terms `q|q|`, `w|w|` have kinks at 0, where differences of other
/// steps differ in the step size's order).
#[test]
fn jacobian_matches_finite_differences_in_every_state() {
    let m = model();
    let (x, c) = trim();
    let a = jacobian(&m, &DM, &x, c);
    for k in 0..N {
        let step = 1e-7;
        let (mut xp, mut xm) = (x, x);
        xp[k] += step;
        xm[k] -= step;
        let col = (rates(&m, &DM, &xp, c) - rates(&m, &DM, &xm, c)) / (2.0 * step);
        for i in 0..N {
            assert!(
                (a[(i, k)] - col[i]).abs() < 1e-4 * col[i].abs().max(1.0),
                "A[{i}][{k}] = {} vs {}",
                a[(i, k)],
                col[i]
            );
        }
    }
}

/// `exp(M)` by scaling and squaring with a 16-term Taylor series: the
/// reference for the estimator's discretisation.
fn expm<const K: usize>(m: &SMatrix<f64, K, K>) -> SMatrix<f64, K, K> {
    let norm = m.abs().row_sum().max();
    let squarings = if norm > 0.25 {
        (norm / 0.25).log2().ceil() as i32
    } else {
        0
    };
    let scaled = m / 2f64.powi(squarings);
    let mut term = SMatrix::<f64, K, K>::identity();
    let mut sum = term;
    for k in 1..=16 {
        term = term * scaled / k as f64;
        sum += term;
    }
    for _ in 0..squarings {
        sum = sum * sum;
    }
    sum
}

/// Van Loan's exact discretisation: `(exp(A h), int_0^h exp(A s) Q exp(A' s) ds)`.
fn van_loan(
    a: &SMatrix<f64, N, N>,
    q: &Vector,
    h: f64,
) -> (SMatrix<f64, N, N>, SMatrix<f64, N, N>) {
    const N2: usize = 2 * N;
    let mut big = SMatrix::<f64, N2, N2>::zeros();
    big.fixed_view_mut::<N, N>(0, 0).copy_from(&(-a * h));
    big.fixed_view_mut::<N, N>(0, N)
        .copy_from(&(SMatrix::<f64, N, N>::from_diagonal(q) * h));
    big.fixed_view_mut::<N, N>(N, N)
        .copy_from(&(a.transpose() * h));
    let e = expm(&big);
    let ad = e.fixed_view::<N, N>(N, N).transpose();
    (ad, ad * e.fixed_view::<N, N>(0, N))
}

/// The estimator's discretisation (fourth-order series and trapezoidal
/// noise over pieces of at most 10 ms, composed by doubling) against Van
/// Loan's exact one, at the 10 ms step and at a long step of 0.5 s.
#[test]
fn discretisation_matches_van_loan() {
    let m = model();
    let (x, c) = trim();
    let a = jacobian(&m, &DM, &x, c);
    let mut q = Vector::zeros();
    q.iter_mut()
        .enumerate()
        .for_each(|(i, v)| *v = 1e-4 * (1.0 + i as f64));
    for h in [0.01, 0.5] {
        let fast = discretise(&a, &q, h);
        let (ad, qd) = van_loan(&a, &q, h);
        let e_ad = (fast.ad - ad).abs().max();
        let e_qd = (fast.qd - qd).abs().max() / qd.abs().max();
        println!("h = {h}: transition {e_ad:e}, noise {e_qd:e} (relative)");
        assert!(e_ad < 1e-6, "h = {h}: transition {e_ad:e}");
        assert!(e_qd < 1e-3, "h = {h}: noise {e_qd:e}");
    }
}

/// Depth only, 10 Hz, as AuvDepthSensor's default channel; `latency` and
/// the sample clock's start `t0` set by the caller.
fn params(latency: f64) -> EstimatorParams {
    let mut p = ControllerParams::DEFAULT.estimator;
    p.channels[Sensor::Depth as usize] = Channel {
        sigma: 0.01,
        resolution: 0.01,
        rate: 10.0,
        latency,
    };
    // speed on time at every step, so that only the depth channel differs
    p.channels[Sensor::Speed as usize] = Channel {
        sigma: 0.005,
        resolution: 0.0,
        rate: 0.0,
        latency: 0.0,
    };
    p
}

/// An estimator with `p`, designed at the trim for 10 ms steps, started at
/// depth `z` and 2 m/s with its sample clocks at `t0`.
fn estimator_at_trim(p: EstimatorParams, t0: f64, z: f64) -> Estimator {
    let (op, c0) = trim();
    Estimator::new(
        p,
        &model(),
        DesignPoint {
            x: op,
            commands: c0,
        },
        0.01,
        Start { t0, z, u: 2.0 },
    )
    .expect("estimator")
}

/// A delayed sample applied at the step it belongs to and re-predicted
/// gives the estimate of a filter that had the same sample on time, once
/// both have seen it (the re-filtering repeats the same operations).
#[test]
fn latency_compensation_equals_the_filter_that_got_the_sample_on_time() {
    let m = model();
    let (op, c0) = trim();
    let h = 0.01;
    let latency = 0.05;
    // A vehicle near trim, diving slowly: a reference trajectory.
    let v = Vehicle::new(VehicleParams::REMUS).expect("vehicle");
    let integ = Integrator::default();
    let mut s = State {
        u: 2.0,
        w: op[1],
        theta: op[3],
        z: 10.0,
        ..State::default()
    };
    let mut truth = Vec::new();
    for k in 0..600 {
        let t = k as f64 * h;
        let delta = c0.delta + 0.02 * (0.7 * t).sin();
        truth.push((s, delta));
        s = integ
            .step(
                &v,
                &s,
                &Inputs {
                    f_p: c0.f_p,
                    delta,
                    ..Inputs::default()
                },
                h,
            )
            .expect("plant");
    }
    let noise = |k: usize| 0.004 * ((k as f64 * 1.7).sin() + (k as f64 * 0.31).cos());
    // Delayed: samples at t_k = 0.1 k carry the depth at t_k - 0.05.
    let mut late = estimator_at_trim(params(latency), 0.0, 10.0);
    // On time: samples at 0.1 k - 0.05 (sample clock started at -0.05)
    // carry the depth at that instant.
    let mut on_time = estimator_at_trim(params(0.0), -latency, 10.0);
    let lag = (latency / h).round() as usize;
    let mut compared = 0;
    for k in 0..truth.len() {
        let t = k as f64 * h;
        let (s_now, delta) = truth[k];
        let delayed = truth[k.saturating_sub(lag)].0;
        late.update(
            &m,
            t,
            [
                Some(delayed.z + noise(k.saturating_sub(lag))),
                Some(s_now.u),
                None,
                None,
            ],
        );
        on_time.update(&m, t, [Some(s_now.z + noise(k)), Some(s_now.u), None, None]);
        // Both have the same information at every sample instant of the
        // delayed sensor (0.1 k): compare there.
        if k >= 2 * lag && k % 10 == 0 {
            let d = (late.state() - on_time.state()).abs().max();
            assert!(
                d < 1e-9,
                "t = {t}: {d}\n{}\n{}",
                late.state(),
                on_time.state()
            );
            compared += 1;
        }
        let c = Commands { delta, f_p: c0.f_p };
        late.propagate(&m, c, h);
        on_time.propagate(&m, c, h);
    }
    assert!(compared > 50);
}

/// A channel's variance is the noise plus uniform quantisation, floored.
#[test]
fn measurement_variance_is_noise_plus_quantisation() {
    let c = Channel {
        sigma: 0.01,
        resolution: 0.01,
        rate: 10.0,
        latency: 0.05,
    };
    assert!((c.variance(0.0) - (1e-4 + 1e-4 / 12.0)).abs() < 1e-18);
    assert_eq!(Channel::EXACT.variance(1e-4), 1e-8);
}

/// The stationary resolution (the covariance recursion run at
/// initialisation) is what the running filter's covariance settles to.
#[test]
fn stationary_resolution_is_the_running_filters_covariance() {
    let m = model();
    let (_, c0) = trim();
    let h = 0.01;
    let p = params(0.0);
    let mut e = estimator_at_trim(p, 0.0, 0.0);
    let mut row = Vector::zeros();
    row[Ix::Z as usize] = 1.0;
    let [std_z] = e.stationary_std(&[row], h, 30.0);
    let mut worst = 0.0f64;
    for k in 0..3000 {
        let t = k as f64 * h;
        e.update(&m, t, [Some(0.0), Some(2.0), None, None]);
        if t >= 29.0 {
            worst = worst.max(e.covariance()[(Ix::Z as usize, Ix::Z as usize)].sqrt());
        }
        e.propagate(&m, c0, h);
    }
    // The running filter linearises at its estimate, the design run at the
    // trim: the same to within a few per cent near the trim.
    assert!(
        (worst / std_z - 1.0).abs() < 0.05,
        "running {worst} vs stationary {std_z}"
    );
    assert!(std_z > 0.002 && std_z < 0.01, "{std_z}");
}

/// Samples are taken on the sensor's clock `t0 + k / rate` only: between
/// them the estimate is a pure prediction.
#[test]
fn samples_are_taken_on_the_sensors_clock() {
    let m = model();
    let (_, c0) = trim();
    let h = 0.01;
    let mut e = estimator_at_trim(params(0.0), 0.0, 0.0);
    let mut updated = Vec::new();
    for k in 0..50 {
        let t = k as f64 * h;
        let before = e.covariance()[(Ix::Z as usize, Ix::Z as usize)];
        e.update(&m, t, [Some(0.0), None, None, None]);
        let after = e.covariance()[(Ix::Z as usize, Ix::Z as usize)];
        if after < before {
            updated.push(k);
        }
        e.propagate(&m, c0, h);
    }
    assert_eq!(updated, vec![0, 10, 20, 30, 40]);
}
