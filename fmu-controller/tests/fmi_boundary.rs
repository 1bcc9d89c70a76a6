//! AuvController through its exported `extern "C"` functions: the shared
//! FMI boundary checks (`fmi2_testkit::conformance`; this test build enables
//! `fault-injection`) and the controller's own behaviour.

use auv_control::{Controller, ControllerParams, Measurements, References};
use auv_controller::{GUID, vr};
use fmi2_testkit::{ERROR, Host, Instance, OK, Subject, api};

static API: fmi2_testkit::Api = api!(auv_controller);

fn subject() -> Subject<'static> {
    Subject {
        api: &API,
        guid: GUID,
        input: (vr::z, 3.0),
        other_input: (vr::u, 1.5),
        output: vr::F_P,
        fixed_parameter: (vr::k_z, 2.0),
        variables: auv_controller::variables::VARIABLES,
        output_bounds: Some(actuator_bounds),
    }
}

/// The commands stay within the actuator limits the instance is set to.
fn actuator_bounds(f: &Instance) -> Vec<(u32, f64, f64)> {
    let (_, l) = f.get_real(&[vr::delta_max, vr::F_P_min, vr::F_P_max]);
    vec![(vr::delta, -l[0], l[0]), (vr::F_P, l[1], l[2])]
}

// The FMI boundary checks shared by every FMU of the project.
fmi2_testkit::conformance_tests!(subject());

const OUTPUTS: [u32; 13] = [
    vr::F_P,
    vr::delta,
    vr::w_hat,
    vr::q_hat,
    vr::theta_hat,
    vr::z_dot_hat,
    vr::u_hat,
    vr::z_hat,
    vr::z_d,
    vr::e_u,
    vr::funnel_u,
    vr::e_z,
    vr::funnel_z,
];

fn flatten(o: &auv_control::Output) -> Vec<f64> {
    vec![
        o.f_p,
        o.delta,
        o.w_hat,
        o.q_hat,
        o.theta_hat,
        o.z_dot_hat,
        o.u_hat,
        o.z_hat,
        o.z_d,
        o.e_u,
        o.funnel_u,
        o.e_z,
        o.funnel_z,
    ]
}

/// The FMU is the library: outputs in Initialization Mode are the command
/// at t0, and every step's outputs equal `Controller::step` bit for bit.
#[test]
fn outputs_equal_the_library_controller_bit_for_bit() {
    let host = Host::new();
    let fmu = Instance::new(&API, &host, "ctrl", GUID);
    let m0 = Measurements::new(1.0, 0.0, 0.0, 0.0);
    let r = References {
        u: 2.0,
        z: 20.0,
        ..References::default()
    };
    assert_eq!(fmu.setup(0.0, None), OK);
    assert_eq!(fmu.enter_init(), OK);
    let mut lib = Controller::new(ControllerParams::DEFAULT, &m0, &r, 0.0).expect("controller");
    // The initial outputs are a command computed on a copy (the first
    // doStep takes the samples at t0 itself).
    let first = lib
        .clone()
        .command(0.0, ControllerParams::DEFAULT.design_step, &m0, &r);
    assert_eq!(
        fmu.get_real(&OUTPUTS),
        (OK, flatten(&first)),
        "initial outputs"
    );
    assert_eq!(fmu.exit_init(), OK);
    let h = 0.01;
    // The FMU's clock is the sum of the step sizes, not k h.
    let mut clock = 0.0;
    for k in 0..300 {
        let t = f64::from(k) * h;
        let m = Measurements::new(1.0 + 0.003 * f64::from(k), 0.01 * t * t, 0.0, 0.0);
        assert_eq!(fmu.set_real(&[vr::u, vr::z], &[m.u, m.z]), OK);
        assert_eq!(fmu.do_step(t, h), OK, "{}", host.dump());
        let o = lib.step(clock, h, &m, &r);
        clock += h;
        assert_eq!(fmu.get_real(&OUTPUTS), (OK, flatten(&o)), "step {k}");
        assert_eq!(
            fmu.get_boolean(&[vr::depth_active]),
            (OK, vec![i32::from(o.depth_active)])
        );
        assert_eq!(
            fmu.get_integer(&[vr::funnel_breaches]),
            (OK, vec![o.breaches as i32])
        );
    }
}

#[test]
fn initial_outputs_follow_inputs_set_in_initialization_mode() {
    let host = Host::new();
    let fmu = Instance::new(&API, &host, "init", GUID);
    fmu.setup(0.0, None);
    fmu.enter_init();
    assert_eq!(fmu.set_real(&[vr::u, vr::u_ref], &[1.0, 1.0]), OK);
    let (_, a) = fmu.get_real(&[vr::e_u]);
    assert_eq!(a, vec![0.0]);
    assert_eq!(fmu.set_real(&[vr::u_ref], &[2.5]), OK);
    assert_eq!(
        fmu.get_real(&[vr::e_u]),
        (OK, vec![-1.5]),
        "re-evaluated after a Set"
    );
}

#[test]
fn inconsistent_parameters_are_refused_at_the_end_of_initialisation() {
    let host = Host::new();
    let fmu = Instance::new(&API, &host, "limits", GUID);
    assert_eq!(
        fmu.set_real(&[vr::F_P_min, vr::F_P_max], &[10.0, -10.0]),
        OK
    );
    fmu.setup(0.0, None);
    fmu.enter_init();
    assert_eq!(fmu.exit_init(), ERROR);
    assert!(
        host.has(
            ERROR,
            &[
                "fmi2ExitInitializationMode",
                "F_P_min = 10",
                "F_P_max = -10"
            ]
        ),
        "{}",
        host.dump()
    );
    let fmu = Instance::new(&API, &host, "range", GUID);
    assert_eq!(fmu.set_real(&[vr::kappa], &[2.0]), ERROR);
    assert!(host.has(ERROR, &["'kappa'", "above its maximum"]));
    assert_eq!(fmu.reset(), OK);
    assert_eq!(fmu.set_integer(&[vr::reaching_law], &[2]), ERROR);
    assert!(
        host.has(ERROR, &["'reaching_law'", "outside [0, 1]"]),
        "{}",
        host.dump()
    );
}

#[test]
fn below_the_speed_threshold_the_fin_is_held_and_outputs_stay_finite() {
    let host = Host::new();
    let fmu = Instance::new(&API, &host, "slow", GUID);
    fmu.initialize();
    for k in 0..200 {
        let t = f64::from(k) * 0.01;
        fmu.set_real(&[vr::u, vr::z], &[0.1, 2.0]);
        assert_eq!(fmu.do_step(t, 0.01), OK);
        let (_, out) = fmu.get_real(&OUTPUTS);
        assert!(out.iter().all(|x| x.is_finite()));
        assert_eq!(out[1], 0.0, "delta held at 0");
        assert!(out[0] <= ControllerParams::DEFAULT.limits.f_p_max);
    }
    assert_eq!(fmu.get_boolean(&[vr::depth_active]), (OK, vec![0]));
}

/// Every input and parameter lands in its own field of the model (issue
/// #13): a swapped or dropped mapping in the reader fails here.
#[test]
fn every_parameter_reaches_its_own_field() {
    let findings =
        fmi2_testkit::mapping::parameter_mapping::<auv_controller::ControllerFmu>(&[], &[]);
    assert!(findings.is_empty(), "{findings:#?}");
}

/// fmi2ExitInitializationMode takes the controller built for the outputs
/// read in Initialization Mode while they are current, and builds afresh
/// after a Set: every order of Gets and Sets that ends with the same inputs
/// gives the same steps, bit for bit, as an instance whose outputs were
/// never read before the end of initialisation.
#[test]
fn the_model_built_for_initial_outputs_is_the_one_exit_would_build() {
    let host = Host::new();
    // Calls before fmi2ExitInitializationMode: Some((z, u)) a Set, None a
    // Get of every output. Each ends with z = 7, u = 1.2 set.
    let last = Some((7.0, 1.2));
    let orders: [&[Option<(f64, f64)>]; 5] = [
        &[last],
        &[None, last],
        &[last, None],
        &[Some((5.0, 1.0)), None, last, None],
        &[last, None, last],
    ];
    let runs: Vec<Vec<Vec<f64>>> = orders
        .iter()
        .enumerate()
        .map(|(i, order)| {
            let fmu = Instance::new(&API, &host, &format!("order{i}"), GUID);
            assert_eq!(fmu.setup(0.0, None), OK);
            assert_eq!(fmu.enter_init(), OK);
            for call in *order {
                match call {
                    Some((z, u)) => assert_eq!(fmu.set_real(&[vr::z, vr::u], &[*z, *u]), OK),
                    None => assert_eq!(fmu.get_real(&OUTPUTS).0, OK),
                }
            }
            assert_eq!(fmu.exit_init(), OK, "{}", host.dump());
            (0..200)
                .map(|k| {
                    let t = f64::from(k) * 0.01;
                    assert_eq!(fmu.set_real(&[vr::z, vr::u], &[7.0 + 0.02 * t, 1.2]), OK);
                    assert_eq!(fmu.do_step(t, 0.01), OK, "{}", host.dump());
                    fmu.get_real(&OUTPUTS).1
                })
                .collect()
        })
        .collect();
    for (i, run) in runs.iter().enumerate().skip(1) {
        assert_eq!(run, &runs[0], "order {:?}", orders[i]);
    }
}
