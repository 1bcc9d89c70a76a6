//! Finite-difference and Lyapunov checks of every analytic formula the
//! control laws use (docs/controller.md §1).

use auv_control::{
    Funnel, FunnelShape, InternalModel, ReachingLaw, Shaper, ShaperParams, implicit_magnitude,
    reach, transform, z_ddot, z_dot,
};
use auv_dynamics::{Inputs, State, Vehicle, VehicleParams};

const SHAPE: FunnelShape = FunnelShape {
    gamma0: 2.0,
    gamma_inf: 0.1,
    a0: 0.3,
};

/// Central difference of `f` at `t`.
fn d(f: impl Fn(f64) -> f64, t: f64) -> f64 {
    let h = 1e-5;
    (f(t + h) - f(t - h)) / (2.0 * h)
}

#[test]
fn funnel_derivatives_match_finite_differences() {
    let f = Funnel::armed(SHAPE, 1.0, 0.5, 0.8);
    for t in [1.0, 2.5, 10.0] {
        let v = f.eval(t);
        assert!((v.fd - d(|s| f.eval(s).f, t)).abs() < 1e-8);
        assert!((v.fdd - d(|s| f.eval(s).fd, t)).abs() < 1e-8);
    }
    assert!(
        (f.eval(1.0).f - 2.1).abs() < 1e-15,
        "armed at t0 with the nominal width"
    );
    let wide = Funnel::armed(SHAPE, 0.0, -20.0, 0.8);
    assert!(
        (wide.eval(0.0).f - 25.0).abs() < 1e-12,
        "re-armed so |e| = 0.8 F"
    );
    assert!((wide.eval(1e3).f - SHAPE.gamma_inf).abs() < 1e-12);
}

/// sigma' = Phi (F e' - F' e) (eq. 36/58), Phi' and sigma'' = F Phi e'' + Gamma
/// (eq. 60 with the chain-rule Gamma), along e(t) = 0.3 sin(t) - 0.05 inside
/// the funnel, for both signs of e.
#[test]
fn transformation_derivatives_match_finite_differences() {
    let funnel = Funnel::armed(SHAPE, 0.0, 0.0, 0.8);
    let e = |t: f64| 0.3 * t.sin() - 0.05;
    let e_d = |t: f64| 0.3 * t.cos();
    let e_dd = |t: f64| -0.3 * t.sin();
    let tr = |t: f64| transform(e(t), e_d(t), funnel.eval(t)).expect("inside");
    for t in [0.3, 1.0, 2.0, 3.5, 4.5] {
        let x = tr(t);
        let sigma_dot_fd = d(|s| tr(s).sigma, t);
        let phi_dot_fd = d(|s| tr(s).phi, t);
        let sigma_ddot_fd = d(|s| tr(s).sigma_dot, t);
        assert!(
            (x.sigma_dot - sigma_dot_fd).abs() < 1e-7 * (1.0 + x.sigma_dot.abs()),
            "t {t}"
        );
        assert!(
            (x.phi_dot - phi_dot_fd).abs() < 1e-6 * (1.0 + x.phi_dot.abs()),
            "t {t}"
        );
        let sigma_ddot = x.f_phi * e_dd(t) + x.gamma;
        assert!(
            (sigma_ddot - sigma_ddot_fd).abs() < 1e-6 * (1.0 + sigma_ddot.abs()),
            "t {t}"
        );
        assert!(x.proximity < 1.0 && (x.f_phi - funnel.eval(t).f * x.phi).abs() < 1e-12);
    }
    assert!(
        transform(2.2, 0.0, funnel.eval(0.0)).is_none(),
        "outside the funnel"
    );
}

#[test]
fn implicit_reaching_solves_its_equation_and_decreases_the_lyapunov_function() {
    for &(b, a, rho) in &[
        (1.0, 0.5, 0.6),
        (1e-6, 3.0, 0.6),
        (5.0, 1e3, 0.2),
        (0.3, 0.1, 5.0 / 3.0),
        (2.0, 0.7, 1.0),
    ] {
        let x = implicit_magnitude(b, a, rho);
        assert!(x > 0.0 && x <= b);
        assert!(
            (x + a * x.powf(rho) - b).abs() < 1e-12 * (1.0 + b),
            "{b} {a} {rho}"
        );
    }
    // V = S^2/2 strictly decreases, S never changes sign, and with kappa = 1
    // the implicit law reaches 0 to machine precision in finitely many steps.
    let (h, c, rho) = (0.01, 2.0, 0.6);
    let mut s = 0.8_f64;
    for _ in 0..200 {
        let next = s + h * reach(s, c, rho, h, 1.0);
        assert!(next >= 0.0 && next * next < s * s || s == 0.0);
        s = next;
    }
    assert!(
        s < 1e-12,
        "finite-time convergence of the discrete law, S = {s}"
    );
    // The cap keeps at least 1 - kappa of S per step.
    let s1 = 0.5 + 0.01 * reach(0.5, 1e6, 0.6, 0.01, 0.1);
    assert!((s1 - 0.45).abs() < 1e-12);
}

#[test]
fn robust_gain_grows_at_the_boundary_and_equals_k_at_the_centre() {
    let f = 0.5;
    let phi_centre = 1.0 / (f * f);
    assert!((ReachingLaw::Robust.gain(3.0, f, phi_centre) - 3.0).abs() < 1e-12);
    assert_eq!(ReachingLaw::Paper.gain(3.0, f, 1e9), 3.0);
    let near = 1.0 / (0.01 * 0.01); // |e| = 0.49 of F = 0.5
    let g = ReachingLaw::Robust.gain(3.0, f, near);
    // the corrective term in the physical channel: c / (F Phi)
    assert!(g / (f * near) > 1e3 * (ReachingLaw::Paper.gain(3.0, f, near) / (f * near)));
}

fn remus_model() -> InternalModel {
    InternalModel::new(VehicleParams::REMUS).expect("Table 1")
}

#[test]
fn internal_model_splits_the_plant_equations_exactly() {
    let m = remus_model();
    let v = Vehicle::new(VehicleParams::REMUS).expect("Table 1");
    let s = State {
        u: 1.8,
        w: -0.12,
        q: 0.07,
        theta: -0.3,
        z: 4.0,
        x: 0.0,
    };
    for delta in [-0.3, 0.0, 0.2] {
        for f_p in [0.0, 12.0] {
            let d = v.derivatives(
                &s,
                &Inputs {
                    f_p,
                    delta,
                    z_h: 0.0,
                    m_p: 0.0,
                },
            );
            let hp = m.heave_pitch(s.u, s.w, s.q, s.theta);
            let u_dot = m.f_u(s.u, s.w, s.q, s.theta, delta) + m.g_u() * f_p;
            assert!((u_dot - d.u).abs() < 1e-13, "eq. 26");
            assert!((hp.f_w + hp.g_w * delta - d.w).abs() < 1e-13);
            assert!((hp.f_q + hp.g_q * delta - d.q).abs() < 1e-13);
            assert!((z_dot(s.u, s.w, s.theta) - d.z).abs() < 1e-15);
        }
    }
    // g terms are the delta-derivatives (finite difference)
    let hp = m.heave_pitch(s.u, s.w, s.q, s.theta);
    let acc = |delta: f64| {
        v.derivatives(
            &s,
            &Inputs {
                delta,
                ..Inputs::default()
            },
        )
    };
    assert!((hp.g_w - d(|x| acc(x).w, 0.1)).abs() < 1e-8);
    assert!((hp.g_q - d(|x| acc(x).q, 0.1)).abs() < 1e-8);
    assert!(
        (m.g_u()
            - d(
                |f| v
                    .derivatives(
                        &s,
                        &Inputs {
                            f_p: f,
                            ..Inputs::default()
                        }
                    )
                    .u,
                1.0
            ))
        .abs()
            < 1e-10
    );
}

/// z'' of eq. (55), corrected with -u' sin(theta), against the finite
/// difference of z' along a trajectory of the plant; and the look-ahead
/// output's y'' = f_y + g_y delta against the finite difference of y'.
#[test]
fn depth_accelerations_match_finite_differences_along_a_trajectory() {
    let v = Vehicle::new(VehicleParams::REMUS).expect("Table 1");
    let m = remus_model();
    let inputs = Inputs {
        f_p: 20.0,
        delta: 0.15,
        z_h: 0.0,
        m_p: 0.0,
    };
    let s0 = State {
        u: 1.2,
        w: 0.05,
        q: -0.1,
        theta: 0.4,
        z: 3.0,
        x: 0.0,
    };
    // dense RK4 trajectory
    let traj = |t: f64| {
        let n = 2000;
        let hs = t / n as f64;
        let mut s = s0;
        for _ in 0..n {
            s = auv_dynamics::rk4(&v, &s, &inputs, hs);
        }
        s
    };
    let t = 0.7;
    let s = traj(t);
    let dd = v.derivatives(&s, &inputs);
    let zdd = z_ddot(s.u, dd.u, s.w, dd.w, s.q, s.theta);
    let zd_fd = d(
        |x| {
            let st = traj(x);
            z_dot(st.u, st.w, st.theta)
        },
        t,
    );
    assert!((zdd - zd_fd).abs() < 1e-6, "{zdd} vs {zd_fd}");
    let without_udot = zdd + dd.u * s.theta.sin();
    assert!(
        (without_udot - zd_fd).abs() > 1e-2,
        "the -u' sin(theta) term of eq. 55 matters here"
    );

    let l = 1.5;
    let y_dot = |st: &State| z_dot(st.u, st.w, st.theta) - l * st.theta.cos() * st.q;
    let hp = m.heave_pitch(s.u, s.w, s.q, s.theta);
    let f_y = z_ddot(s.u, dd.u, s.w, hp.f_w, s.q, s.theta)
        - l * (s.theta.cos() * hp.f_q - s.theta.sin() * s.q * s.q);
    let g_y = s.theta.cos() * (hp.g_w - l * hp.g_q);
    let ydd_fd = d(|x| y_dot(&traj(x)), t);
    assert!((f_y + g_y * inputs.delta - ydd_fd).abs() < 1e-6);
    assert!(
        g_y > 0.0 && s.theta.cos() * hp.g_w < 0.0,
        "look-ahead flips the sign of the fin's direct effect"
    );
}

#[test]
fn shaper_output_is_feasible_and_its_derivatives_are_consistent() {
    let p = ShaperParams {
        rate_max: 0.8,
        omega: 0.8,
    };
    let mut s = Shaper::new(p, 0.0);
    let h = 0.01;
    let mut prev = s.value();
    let mut max_rate: f64 = 0.0;
    for k in 0..6000 {
        s.advance(20.0, h);
        let v = s.value();
        max_rate = max_rate.max(v.z_dot.abs());
        // trapezoidal consistency of z, z', z'' over the step
        assert!(
            (v.z - prev.z - 0.5 * h * (v.z_dot + prev.z_dot)).abs() < 1e-5,
            "step {k}"
        );
        assert!((v.z_dot - prev.z_dot - 0.5 * h * (v.z_ddot + prev.z_ddot)).abs() < 1e-5);
        assert!((v.z_ddot - prev.z_ddot - 0.5 * h * (v.z_dddot + prev.z_dddot)).abs() < 1e-5);
        prev = v;
    }
    assert!(max_rate <= 0.8 + 1e-9, "rate limit {max_rate}");
    assert!(
        (prev.z - 20.0).abs() < 1e-6 && prev.z - 20.0 <= 1e-9,
        "no overshoot"
    );
}
