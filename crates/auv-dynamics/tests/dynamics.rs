//! Checks of the plant model against facts computed outside the project and
//! against the structure of eq. (1).

use auv_dynamics::{
    ActuatorLimits, Inputs, Integrator, State, StepError, Vehicle, VehicleParams, eigenvalues,
    level_trim, state_jacobian,
};

fn remus() -> Vehicle {
    Vehicle::new(VehicleParams::REMUS).expect("Table 1 is a valid parameter set")
}

/// The level-flight trim at u = 2 m/s, computed independently (docs/plant-model.md):
/// w = -0.063426 m/s, theta = -1.81641 deg, delta = -6.61822 deg, F_P = 0.032719 N.
#[test]
fn trim_at_two_metres_per_second_matches_independent_values() {
    let t = level_trim(&remus(), 2.0, 0.0, 0.0).expect("trim exists at 2 m/s");
    assert!((t.w - -0.063426).abs() < 5e-7, "w = {}", t.w);
    assert!(
        (t.theta.to_degrees() - -1.81641).abs() < 5e-6,
        "theta = {}",
        t.theta.to_degrees()
    );
    assert!(
        (t.delta.to_degrees() - -6.61822).abs() < 5e-6,
        "delta = {}",
        t.delta.to_degrees()
    );
    assert!((t.f_p - 0.032719).abs() < 5e-7, "F_P = {}", t.f_p);
}

/// Open-loop eigenvalues at that trim: 0, -3.068, +0.832, 0.140 +/- 0.118j.
#[test]
fn linearisation_at_trim_has_the_independent_eigenvalues() {
    let v = remus();
    let t = level_trim(&v, 2.0, 0.0, 0.0).expect("trim");
    let s = State {
        u: 2.0,
        w: t.w,
        q: 0.0,
        theta: t.theta,
        z: 0.0,
        x: 0.0,
    };
    let i = Inputs {
        f_p: t.f_p,
        delta: t.delta,
        ..Inputs::default()
    };
    let ev = eigenvalues(&state_jacobian(&v, &s, &i));
    let expected = [
        (-3.068, 0.0),
        (0.0, 0.0),
        (0.140, -0.118),
        (0.140, 0.118),
        (0.832, 0.0),
    ];
    assert_eq!(ev.len(), 5);
    for ((re, im), (ere, eim)) in ev.iter().zip(expected) {
        assert!((re - ere).abs() < 6e-4 && (im - eim).abs() < 6e-4, "{ev:?}");
    }
}

/// Every term of eq. (1) with its corrected regressor: the force changes by
/// exactly `regressor * d(coefficient)` when one coefficient is perturbed.
/// This pins the typo fixes `Z_uq u q + Z_uw u w` and the drag terms
/// `Z_w|w| w|w|`, `Z_q|q| q|q|`, `M_w|w| w|w|`, `M_q|q| q|q|`.
#[test]
fn every_force_term_has_the_documented_regressor() {
    let s = State {
        u: 1.7,
        w: -0.3,
        q: 0.25,
        theta: 0.2,
        z: 3.0,
        x: 1.0,
    };
    let i = Inputs {
        f_p: 4.0,
        delta: -0.15,
        z_h: 0.0,
        m_p: 0.0,
    };
    let (u, w, q, d) = (s.u, s.w, s.q, i.delta);
    type Field = fn(&mut VehicleParams) -> &mut f64;
    let cases: [(&str, Field, usize, f64); 20] = [
        ("X_qq", |p| &mut p.x_qq, 0, q * q),
        ("X_wq", |p| &mut p.x_wq, 0, w * q),
        ("X_qdelta", |p| &mut p.x_qdelta, 0, u * q * d),
        ("X_ww", |p| &mut p.x_ww, 0, w * w),
        ("X_wdelta", |p| &mut p.x_wdelta, 0, u * w * d),
        ("X_deltadelta", |p| &mut p.x_deltadelta, 0, u * u * d * d),
        ("X_uabsu", |p| &mut p.x_uabsu, 0, u * u.abs()),
        ("Z_uq", |p| &mut p.z_uq, 1, u * q),
        ("Z_uw", |p| &mut p.z_uw, 1, u * w),
        ("Z_uudelta", |p| &mut p.z_uudelta, 1, u * u * d),
        ("Z_wabsw", |p| &mut p.z_wabsw, 1, w * w.abs()),
        ("Z_qabsq", |p| &mut p.z_qabsq, 1, q * q.abs()),
        ("M_uq", |p| &mut p.m_uq, 2, u * q),
        ("M_uw", |p| &mut p.m_uw, 2, u * w),
        ("M_uudelta", |p| &mut p.m_uudelta, 2, u * u * d),
        ("M_wabsw", |p| &mut p.m_wabsw, 2, w * w.abs()),
        ("M_qabsq", |p| &mut p.m_qabsq, 2, q * q.abs()),
        ("zB", |p| &mut p.z_b, 2, p_b_sin(&s)),
        (
            "xB",
            |p| &mut p.x_b,
            2,
            VehicleParams::REMUS.buoyancy * s.theta.cos(),
        ),
        ("W", |p| &mut p.weight, 1, s.theta.cos()),
    ];
    let base = remus().forces(&s, &i);
    for (name, field, row, regressor) in cases {
        let mut p = VehicleParams::REMUS;
        *field(&mut p) += 0.5;
        let f = Vehicle::new(p).expect("valid").forces(&s, &i);
        let change = f - base;
        assert!(
            (change[row] - 0.5 * regressor).abs() < 1e-12,
            "{name}: change {change:?}, expected {} in row {row}",
            0.5 * regressor
        );
        for other in (0..3).filter(|r| *r != row && name != "W") {
            assert!(change[other].abs() < 1e-12, "{name} leaks into row {other}");
        }
    }
}

/// `d(M)/d(z_B) = B sin(theta)` from `-(z_G W - z_B B) sin(theta)`.
fn p_b_sin(s: &State) -> f64 {
    VehicleParams::REMUS.buoyancy * s.theta.sin()
}

/// At rest and level, only the net buoyancy W - B = -7 N acts; the vehicle
/// accelerates upwards by M^-1 [0, -7, 0] (hand-solved 2x2 heave-pitch block).
#[test]
fn at_rest_only_net_buoyancy_acts() {
    let p = VehicleParams::REMUS;
    let d = remus().derivatives(&State::default(), &Inputs::default());
    let (a, b, c, e) = (p.mass - p.z_wdot, -p.z_qdot, -p.m_wdot, p.iyy - p.m_qdot);
    let det = a * e - b * c;
    let w_dot = e * (p.weight - p.buoyancy) / det;
    let q_dot = -c * (p.weight - p.buoyancy) / det;
    assert!((d.w - w_dot).abs() < 1e-14 && (d.q - q_dot).abs() < 1e-14);
    assert_eq!((d.u, d.theta, d.z, d.x), (0.0, 0.0, 0.0, 0.0));
    assert!(
        d.w < 0.0,
        "positively buoyant vehicle must rise (z positive down)"
    );
}

/// Kinematics: z_dot = -u sin(theta) + w cos(theta), x_dot = u cos(theta) + w sin(theta).
#[test]
fn kinematics_rotate_body_velocity_into_earth_frame() {
    let s = State {
        u: 2.0,
        w: 0.1,
        q: 0.0,
        theta: 0.3,
        z: 0.0,
        x: 0.0,
    };
    let d = remus().derivatives(&s, &Inputs::default());
    assert!((d.z - (-2.0 * 0.3f64.sin() + 0.1 * 0.3f64.cos())).abs() < 1e-15);
    assert!((d.x - (2.0 * 0.3f64.cos() + 0.1 * 0.3f64.sin())).abs() < 1e-15);
    assert_eq!(d.theta, s.q);
}

fn run(integrator: &Integrator, h: f64, t_end: f64) -> State {
    let v = remus();
    let mut s = State {
        u: 1.0,
        ..State::default()
    };
    let n = (t_end / h).round() as usize;
    for k in 0..n {
        let t = k as f64 * h;
        let i = Inputs {
            f_p: 5.0,
            delta: 0.1 * (0.5 * t).sin(),
            z_h: 0.3 * t.sin(),
            m_p: 0.2 * (1.5 * t).cos(),
        };
        s = integrator.step(&v, &s, &i, h).expect("bounded");
    }
    s
}

/// Self-convergence: halving the substep shrinks the error by at least 8
/// (order >= 3; 16 for smooth RK4, less where w|w| changes sign).
#[test]
fn rk4_converges_with_substep() {
    let reference = run(&Integrator::new(0.01 / 64.0), 0.01, 10.0).to_vector();
    let e1 = (run(&Integrator::new(0.01), 0.01, 10.0).to_vector() - reference).amax();
    let e2 = (run(&Integrator::new(0.005), 0.01, 10.0).to_vector() - reference).amax();
    let e4 = (run(&Integrator::new(0.0025), 0.01, 10.0).to_vector() - reference).amax();
    assert!(
        e1 / e2 > 8.0 && e2 / e4 > 8.0,
        "errors {e1:e} {e2:e} {e4:e}"
    );
    assert!(e2 < 1e-8, "default substep error {e2:e}");
}

#[test]
fn substep_count_is_ceil_of_ratio() {
    let i = Integrator::new(0.005);
    assert_eq!(i.substeps(0.01), Ok(2));
    assert_eq!(i.substeps(0.005), Ok(1));
    assert_eq!(i.substeps(0.0051), Ok(2));
    assert_eq!(i.substeps(1e-300), Ok(1));
    assert!(matches!(
        i.substeps(1e300),
        Err(StepError::TooManySubsteps { .. })
    ));
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(i.substeps(bad), Err(StepError::BadStepSize(_))));
    }
}

#[test]
fn runaway_and_bad_input_are_reported_not_propagated() {
    let v = remus();
    let s = State {
        u: 1.0,
        ..State::default()
    };
    let huge = Inputs {
        f_p: 1e9,
        ..Inputs::default()
    };
    match Integrator::default().step(&v, &s, &huge, 1.0) {
        Err(StepError::Runaway { variable: "u", .. }) => {}
        other => panic!("expected runaway in u, got {other:?}"),
    }
    let nan = Inputs {
        delta: f64::NAN,
        ..Inputs::default()
    };
    match Integrator::default().step(&v, &s, &nan, 0.01) {
        Err(StepError::BadInput("delta", x)) if x.is_nan() => {}
        other => panic!("expected BadInput(delta), got {other:?}"),
    }
}

#[test]
fn invalid_inertia_is_rejected() {
    let mut p = VehicleParams::REMUS;
    p.x_udot = 40.0;
    assert!(Vehicle::new(p).is_err());
    let mut p = VehicleParams::REMUS;
    p.m_uw = f64::NAN;
    assert!(Vehicle::new(p).is_err());
}

#[test]
fn actuator_limits_clamp_only_when_enabled() {
    let i = Inputs {
        f_p: 100.0,
        delta: -1.0,
        z_h: 1.0,
        m_p: 2.0,
    };
    assert_eq!(ActuatorLimits::default().apply(&i), i);
    let lim = ActuatorLimits {
        delta_max: Some(0.4),
        thrust: Some((-10.0, 40.0)),
    };
    let o = lim.apply(&i);
    assert_eq!((o.f_p, o.delta, o.z_h, o.m_p), (40.0, -0.4, 1.0, 2.0));
}

#[test]
fn scaling_helpers_scale_what_they_say() {
    let p = VehicleParams::REMUS.scale_hydrodynamics(1.2);
    assert_eq!(p.mass, VehicleParams::REMUS.mass);
    assert!((p.m_qabsq - 1.2 * -188.0).abs() < 1e-12);
    let p = VehicleParams::REMUS.scale_all(0.8);
    assert!((p.mass - 0.8 * 30.48).abs() < 1e-12 && (p.z_b - 0.8 * -0.0196).abs() < 1e-15);
}

#[test]
fn fin_forces_are_the_difference_of_the_forces_at_full_and_zero_fin() {
    let v = remus();
    for k in 0..200 {
        let a = f64::from(k);
        let s = State {
            u: 3.0 * (0.37 * a).sin(),
            w: 0.5 * (0.91 * a).cos(),
            q: 0.4 * (1.3 * a).sin(),
            theta: 0.8 * (0.2 * a).cos(),
            ..State::default()
        };
        let at = |delta| {
            v.forces(
                &s,
                &Inputs {
                    delta,
                    ..Inputs::default()
                },
            )
        };
        let difference = at(1.0) - at(0.0);
        let direct = v.fin_forces(&s);
        for i in 0..3 {
            // The difference of two sums carries their rounding (~1e-16 of
            // the larger force); the direct terms do not.
            let scale = at(0.0)[i].abs().max(at(1.0)[i].abs()).max(1.0);
            assert!(
                (direct[i] - difference[i]).abs() <= 1e-14 * scale,
                "{s:?} row {i}: {} vs {}",
                direct[i],
                difference[i]
            );
        }
    }
}
