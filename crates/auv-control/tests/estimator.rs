//! The extended state estimator (`auv_control::estimator`, docs/controller.md
//! §3): its model pieces against the internal model, its discretisation
//! against the exact exponential, latency compensation against a filter
//! that gets the same measurements on time, the stationary resolution
//! against the running covariance, and the sample clock.

use auv_control::covariance::{Sparse, Transition, predict_covariance};
use auv_control::estimator::{
    Channel, Commands, DesignPoint, DisturbanceModel, Estimator, EstimatorParams, Ix, Matrix, N,
    Sensor, Start, Vector, jacobian, predict_state, rates,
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

/// The covariance prediction (the series of the Lyapunov equation's
/// solution, summed over pieces of at most 100 ms) and the constant model's
/// transition against Van Loan's exact discretisation, at the trims of 2
/// and 3 m/s, from a full covariance, over one step, a sample gap and a
/// long step.
#[test]
fn covariance_prediction_matches_van_loan() {
    let m = model();
    let mut q = Vector::zeros();
    q.iter_mut()
        .enumerate()
        .for_each(|(i, v)| *v = 1e-4 * (1.0 + i as f64));
    // a full, positive definite covariance
    let l = Matrix::from_fn(|i, j| {
        if i >= j {
            0.1 / (1.0 + (i + 2 * j) as f64)
        } else {
            0.0
        }
    });
    let p0 = l * l.transpose() + Matrix::identity() * 1e-3;
    for u in [2.0, 3.0] {
        let t = level_trim(m.vehicle(), u, 0.0, 0.0).expect("trim");
        let mut x = Vector::zeros();
        x[Ix::U as usize] = u;
        x[Ix::W as usize] = t.w;
        x[Ix::Theta as usize] = t.theta;
        let c = Commands {
            delta: t.delta,
            f_p: t.f_p,
        };
        let a = jacobian(&m, &DM, &x, c);
        let sparse = Sparse::of(&a);
        assert_eq!(sparse.entries().len(), 29, "structural non-zeros of A");
        for h in [0.01, 0.05, 0.1, 0.5] {
            let (ad, qd) = van_loan(&a, &q, h);
            let exact = ad * p0 * ad.transpose() + qd;
            let series = predict_covariance(&sparse, &q, &p0, h);
            let e_p = (series - exact).abs().max() / exact.abs().max();
            let tr = Transition::new(&sparse, &q, h).apply(&p0);
            let e_t = (tr - exact).abs().max() / exact.abs().max();
            println!("u = {u}, h = {h}: series {e_p:e}, transition {e_t:e} (relative)");
            assert!(e_p < 1e-8, "u = {u}, h = {h}: series {e_p:e}");
            assert!(e_t < 1e-8, "u = {u}, h = {h}: transition {e_t:e}");
        }
    }
}

/// The sparse product `X S'` (row-grouped accumulation) against nalgebra's
/// dense product, on a matrix with the Jacobian's kind of pattern (whole
/// zero rows and columns, a zero first row) and on the identity.
#[test]
fn sparse_product_matches_the_dense_product() {
    let s = Matrix::from_fn(|i, j| {
        if i == 0 || j == 4 || (i + 2 * j) % 5 == 0 {
            0.0
        } else {
            (1.0 + i as f64 - 0.3 * j as f64) / 7.0
        }
    });
    let x = Matrix::from_fn(|i, j| (0.5 + (3 * i + j) as f64).sin());
    for (m, what) in [(s, "patterned"), (Matrix::identity(), "identity")] {
        let sparse = Sparse::of(&m);
        let nnz = m.iter().filter(|v| **v != 0.0).count();
        assert_eq!(sparse.entries().len(), nnz, "{what}: non-zeros");
        let e = (sparse.mul_transposed_right(&x) - x * m.transpose())
            .abs()
            .max();
        assert!(e <= 1e-14, "{what}: largest difference {e:e}");
        let row_sums = m.abs().column_sum().max();
        assert_eq!(sparse.norm_inf(), row_sums, "{what}: infinity norm");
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

/// The plant's states and fin angles over `steps` 10 ms steps from the
/// level trim at 2 m/s and 10 m depth, the fin `fin(t)`, the trim thrust.
fn plant_run(steps: usize, fin: impl Fn(f64) -> f64) -> Vec<(State, f64)> {
    let (op, c0) = trim();
    let v = Vehicle::new(VehicleParams::REMUS).expect("vehicle");
    let integ = Integrator::default();
    let mut s = State {
        u: 2.0,
        w: op[1],
        theta: op[3],
        z: 10.0,
        ..State::default()
    };
    let mut truth = Vec::with_capacity(steps);
    for k in 0..steps {
        let delta = fin(k as f64 * 0.01);
        truth.push((s, delta));
        let inputs = Inputs {
            f_p: c0.f_p,
            delta,
            ..Inputs::default()
        };
        s = integ.step(&v, &s, &inputs, 0.01).expect("plant");
    }
    truth
}

/// A delayed sample applied at the step it belongs to and re-predicted
/// gives the estimate of a filter that had the same sample on time, once
/// both have seen it (the re-filtering repeats the same operations).
#[test]
fn latency_compensation_equals_the_filter_that_got_the_sample_on_time() {
    let m = model();
    let (_, c0) = trim();
    let h = 0.01;
    let latency = 0.05;
    // A vehicle near trim, diving slowly: a reference trajectory.
    let truth = plant_run(600, |t| c0.delta + 0.02 * (0.7 * t).sin());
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
            worst = worst.max(e.covariance(&m)[(Ix::Z as usize, Ix::Z as usize)].sqrt());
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
        let before = e.covariance(&m)[(Ix::Z as usize, Ix::Z as usize)];
        e.update(&m, t, [Some(0.0), None, None, None]);
        let after = e.covariance(&m)[(Ix::Z as usize, Ix::Z as usize)];
        if after < before {
            updated.push(k);
        }
        e.propagate(&m, c0, h);
    }
    assert_eq!(updated, vec![0, 10, 20, 30, 40]);
}

/// The extended Kalman filter as `docs/controller.md` §3 writes it, done
/// the slow way: the covariance through the Jacobian at the estimate held
/// over `1 / fine` of each step (1: at every step, as the estimator did
/// before; 10: every millisecond, near the continuous-time filter), the
/// exact discrete prediction; the state by RK4 with 1 ms substeps; latency
/// by re-filtering every step. The reference for the estimator's
/// structural shortcuts (the covariance only to the steps a measurement
/// belongs to, the Jacobian held over pieces of up to 100 ms, Heun's method
/// at the step).
/// One step of the reference's history: (t, prior, prior covariance,
/// measurements, commands, h).
type Step = (f64, Vector, Matrix, [Option<f64>; 4], Commands, f64);

struct ReferenceFilter {
    p: EstimatorParams,
    fine: usize,
    x: Vector,
    cov: Matrix,
    clocks: [f64; 4],
    history: Vec<Step>,
}

impl ReferenceFilter {
    fn new(p: EstimatorParams, fine: usize, z: f64, u: f64) -> ReferenceFilter {
        let mut x = Vector::zeros();
        x[Ix::U as usize] = u;
        x[Ix::Z as usize] = z;
        let mut d = Vector::from([
            1.0, 0.05, 0.02, 0.02, 1.0, 0.02, 0.02, 0.02, 0.01, 0.01, 0.03, 0.03, 0.0,
        ]);
        d[Ix::Zuw as usize] = p.disturbance.lift_error_std;
        ReferenceFilter {
            p,
            fine,
            x,
            cov: Matrix::from_diagonal(&d.component_mul(&d)),
            clocks: [-1.0; 4],
            history: Vec::new(),
        }
    }

    fn predicted(
        &self,
        m: &InternalModel,
        x: &Vector,
        p: &Matrix,
        c: Commands,
        h: f64,
    ) -> (Vector, Matrix) {
        let dm = &self.p.disturbance;
        let q = auv_control::estimator::noise_intensities(dm);
        let (mut xn, mut pn) = (*x, *p);
        let hs = h / 10.0;
        for k in 0..10 {
            if k % (10 / self.fine) == 0 {
                let a = Sparse::of(&jacobian(m, dm, &xn, c));
                pn = predict_covariance(&a, &q, &pn, h / self.fine as f64);
            }
            let k1 = rates(m, dm, &xn, c);
            let k2 = rates(m, dm, &(xn + k1 * (hs / 2.0)), c);
            let k3 = rates(m, dm, &(xn + k2 * (hs / 2.0)), c);
            let k4 = rates(m, dm, &(xn + k3 * hs), c);
            xn += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (hs / 6.0);
        }
        (xn, pn)
    }

    fn update(&mut self, m: &InternalModel, t: f64, values: [Option<f64>; 4]) {
        self.history
            .push((t, self.x, self.cov, [None; 4], Commands::default(), 0.0));
        let mut from = self.history.len() - 1;
        for s in Sensor::ALL {
            let ch = self.p.channel(s);
            let k = (t * ch.rate + 1e-9).floor();
            if !self.p.uses(s) || k <= self.clocks[s as usize] {
                continue;
            }
            self.clocks[s as usize] = k;
            let tau = k / ch.rate - ch.latency;
            if let Some(y) = values[s as usize] {
                let j = self
                    .history
                    .iter()
                    .rposition(|e| e.0 <= tau + 1e-9)
                    .unwrap_or(0);
                self.history[j].3[s as usize] = Some(y);
                from = from.min(j);
            }
        }
        let (mut x, mut p) = (self.history[from].1, self.history[from].2);
        let last = self.history.len() - 1;
        for j in from..=last {
            if j > from {
                self.history[j].1 = x;
                self.history[j].2 = p;
            }
            for s in Sensor::ALL {
                if let Some(y) = self.history[j].3[s as usize] {
                    let r = self.p.channel(s).variance(s.floor());
                    let i = s.state() as usize;
                    let pc: Vector = p.column(i).into_owned();
                    let k = pc / (pc[i] + r);
                    x += k * (y - x[i]);
                    p -= k * pc.transpose();
                    p = (p + p.transpose()) * 0.5;
                }
            }
            if j < last {
                let (c, h) = (self.history[j].4, self.history[j].5);
                (x, p) = self.predicted(m, &x, &p, c, h);
            }
        }
        (self.x, self.cov) = (x, p);
    }

    fn propagate(&mut self, m: &InternalModel, c: Commands, h: f64) {
        if let Some(e) = self.history.last_mut() {
            e.4 = c;
            e.5 = h;
        }
        (self.x, self.cov) = self.predicted(m, &self.x, &self.cov, c, h);
    }
}

/// The largest differences over `t >= 1 s` of the estimator at its default
/// sensors (depth 10 Hz, 50 ms late; speed 5 Hz, 100 ms late) and the
/// reference filter with `fine`, over a 20 s manoeuvre of the plant (a dive
/// and a pull-up, noisy quantised samples): of `u, w, q, theta, z` in the
/// reference's standard deviations, and of those standard deviations,
/// relative.
fn against_reference(fine: usize) -> ([f64; 5], f64) {
    let m = model();
    let (_, c0) = trim();
    let h = 0.01;
    let p = ControllerParams::DEFAULT.estimator;
    // A dive and a pull-up.
    let truth = plant_run(2000, |t| {
        c0.delta
            + match t {
                t if (4.0..9.0).contains(&t) => -0.12,
                t if (9.0..13.0).contains(&t) => 0.1,
                _ => 0.0,
            }
    });
    let noise = |k: usize, a: f64| 0.01 * ((k as f64 * 1.7 + a).sin() + (k as f64 * 0.31).cos());
    let quantise = |v: f64, r: f64| (v / r).round() * r;
    let mut e = estimator_at_trim(p, 0.0, 10.0);
    let mut r = ReferenceFilter::new(p, fine, 10.0, 2.0);
    let mut worst = [0.0f64; 5];
    let mut worst_std = 0.0f64;
    for k in 0..truth.len() {
        let t = k as f64 * h;
        let delta = truth[k].1;
        let zs = truth[k.saturating_sub(5)].0.z + noise(k, 0.0);
        let us = truth[k.saturating_sub(10)].0.u + 0.5 * noise(k, 1.0);
        let y = [
            Some(quantise(zs, 0.01)),
            Some(quantise(us, 0.001)),
            None,
            None,
        ];
        e.update(&m, t, y);
        r.update(&m, t, y);
        if t >= 1.0 {
            let pe = e.covariance(&m);
            for (i, w) in worst.iter_mut().enumerate() {
                let std = r.cov[(i, i)].sqrt();
                *w = w.max((e.state()[i] - r.x[i]).abs() / std);
                worst_std = worst_std.max((pe[(i, i)].sqrt() / std - 1.0).abs());
            }
        }
        let c = Commands { delta, f_p: c0.f_p };
        e.propagate(&m, c, h);
        r.propagate(&m, c, h);
    }
    (worst, worst_std)
}

/// The estimator against the filter it replaces (the Jacobian and the
/// covariance at every step) and against the near-continuous one (every
/// millisecond): its estimates within 2 % of a standard deviation, its
/// standard deviations within 3 %, throughout (measured: 1.3 % and 2.7 %
/// with the Jacobian held over pieces of 100 ms, 0.9 % and 1.3 % over
/// 50 ms; docs/controller.md §3 says why the pieces are 100 ms).
#[test]
fn the_filter_matches_a_per_step_reference_filter() {
    for fine in [1, 10] {
        let (worst, worst_std) = against_reference(fine);
        println!(
            "reference with the Jacobian {fine}x per step: states (u, w, q, theta, z) \
             {worst:.4?} sigma, standard deviations {worst_std:.2e}"
        );
        assert!(worst.iter().all(|w| *w < 0.02), "{worst:?}");
        assert!(worst_std < 0.03, "{worst_std:e}");
    }
}

/// Heun's method at the 10 ms step (the state prediction, two evaluations
/// of the rates) against RK4 at 0.1 ms, one step at a time along a 20 s
/// manoeuvre and free-running over it: more accurate than the explicit
/// Euler with 1 ms substeps it replaced (ten evaluations).
#[test]
fn the_state_prediction_is_more_accurate_than_euler_at_1_ms() {
    let m = model();
    let (op, c0) = trim();
    let mut x0 = op;
    x0[Ix::Ow1 as usize] = 0.02;
    x0[Ix::Oq1 as usize] = 0.03;
    x0[Ix::Zuw as usize] = 0.1;
    let h = 0.01;
    let rk4 = |x: &Vector, c: Commands, h: f64| {
        let k1 = rates(&m, &DM, x, c);
        let k2 = rates(&m, &DM, &(x + k1 * (h / 2.0)), c);
        let k3 = rates(&m, &DM, &(x + k2 * (h / 2.0)), c);
        let k4 = rates(&m, &DM, &(x + k3 * h), c);
        x + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0)
    };
    let euler = |x: &Vector, c: Commands| {
        let mut x = *x;
        for _ in 0..10 {
            x += rates(&m, &DM, &x, c) * (h / 10.0);
        }
        x
    };
    let command = |k: usize| Commands {
        delta: c0.delta
            + if (k / 300).is_multiple_of(2) {
                -0.15 * (k as f64 * 0.013).sin()
            } else {
                0.2
            },
        f_p: c0.f_p + 5.0 * (k as f64 * 0.007).cos(),
    };
    let (mut truth, mut heun, mut eul) = (x0, x0, x0);
    let (mut step_heun, mut step_euler) = (0.0f64, 0.0f64);
    for k in 0..2000 {
        let c = command(k);
        let mut next = truth;
        for _ in 0..100 {
            next = rk4(&next, c, h / 100.0);
        }
        step_heun = step_heun.max((predict_state(&m, &DM, &truth, c, h, h) - next).abs().max());
        step_euler = step_euler.max((euler(&truth, c) - next).abs().max());
        heun = predict_state(&m, &DM, &heun, c, h, h);
        eul = euler(&eul, c);
        truth = next;
    }
    let (free_heun, free_euler) = ((heun - truth).abs().max(), (eul - truth).abs().max());
    println!(
        "one step: Heun {step_heun:.2e}, Euler 1 ms {step_euler:.2e}; 20 s: {free_heun:.2e}, {free_euler:.2e}"
    );
    assert!(step_heun < step_euler && free_heun < 0.1 * free_euler);
    assert!(step_heun < 2e-5 && free_heun < 2e-5);
}
