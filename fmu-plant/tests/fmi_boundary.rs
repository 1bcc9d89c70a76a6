//! AuvPlant through its exported `extern "C"` functions: the shared FMI
//! boundary checks (`fmi2_testkit::conformance`: misuse, state machine,
//! logger, forced panics; this test build enables `fault-injection`), and
//! the plant's own behaviour (life cycle against the library, initial
//! outputs, parameter validation, discarded steps, variable steps).

use auv_dynamics::{Inputs, Integrator, State, Vehicle, VehicleParams};
use auv_plant::{GUID, vr};
use fmi2_testkit::{DISCARD, ERROR, Host, Instance, OK, Subject, api};

fn plant_api() -> fmi2_testkit::Api {
    api!(auv_plant)
}

static API: fmi2_testkit::Api = api!(auv_plant);

fn subject() -> Subject<'static> {
    Subject {
        api: &API,
        guid: GUID,
        input: (vr::delta, 0.05),
        other_input: (vr::F_P, 3.0),
        output: vr::z,
        fixed_parameter: (vr::u0, 1.7),
        variables: auv_plant::variables::VARIABLES,
        output_bounds: None,
    }
}

// The FMI boundary checks shared by every FMU of the project.
fmi2_testkit::conformance_tests!(subject());

const STATE: [u32; 6] = [vr::u, vr::w, vr::q, vr::theta, vr::z, vr::x];

#[test]
fn life_cycle_matches_direct_integration_bit_for_bit() {
    let api = plant_api();
    let host = Host::new();
    let fmu = Instance::new(&api, &host, "plant", GUID);
    fmu.initialize();
    assert_eq!(
        fmu.get_real(&STATE),
        (OK, vec![1.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    );

    let vehicle = Vehicle::new(VehicleParams::REMUS).expect("valid");
    let integrator = Integrator::default();
    let mut reference = State {
        u: 1.0,
        ..State::default()
    };
    let h = 0.01;
    for k in 0..500 {
        let t = f64::from(k) * h;
        let inputs = Inputs {
            f_p: 5.0,
            delta: 0.1 * t.sin(),
            z_h: 0.3 * t.sin(),
            m_p: 0.2 * (1.5 * t).cos(),
        };
        assert_eq!(
            fmu.set_real(
                &[vr::F_P, vr::delta, vr::Z_H, vr::M_P],
                &[inputs.f_p, inputs.delta, inputs.z_h, inputs.m_p]
            ),
            OK
        );
        assert_eq!(fmu.do_step(t, h), OK, "{}", host.dump());
        reference = integrator
            .step(&vehicle, &reference, &inputs, h)
            .expect("bounded");
    }
    let (s, got) = fmu.get_real(&STATE);
    assert_eq!(s, OK);
    let want = reference.to_vector();
    assert_eq!(got, want.as_slice(), "FMU and library disagree");
    assert_eq!(fmu.terminate(), OK);
    assert_eq!(fmu.get_real(&STATE).0, OK, "Get* is legal after Terminate");
}

#[test]
fn initial_outputs_follow_parameters_in_initialization_mode() {
    let api = plant_api();
    let host = Host::new();
    let fmu = Instance::new(&api, &host, "init", GUID);
    assert_eq!(
        fmu.set_real(&[vr::u0, vr::z0, vr::theta0], &[1.5, 7.0, 0.1]),
        OK
    );
    assert_eq!(fmu.setup(0.0, Some(10.0)), OK);
    assert_eq!(fmu.enter_init(), OK);
    assert_eq!(
        fmu.get_real(&[vr::u, vr::z, vr::theta]),
        (OK, vec![1.5, 7.0, 0.1])
    );
    assert_eq!(fmu.set_real(&[vr::z0], &[9.0]), OK);
    assert_eq!(
        fmu.get_real(&[vr::z]),
        (OK, vec![9.0]),
        "outputs re-evaluated after a Set"
    );
    assert_eq!(fmu.exit_init(), OK);
    assert_eq!(fmu.get_real(&[vr::z]), (OK, vec![9.0]));
}

#[test]
fn out_of_range_parameters_and_invalid_inertia_are_refused() {
    let api = plant_api();
    let host = Host::new();
    let fmu = Instance::new(&api, &host, "range", GUID);
    assert_eq!(fmu.set_real(&[vr::max_substep], &[0.0]), ERROR);
    assert!(
        host.has(ERROR, &["'max_substep'", "below its minimum"]),
        "{}",
        host.dump()
    );
    let fmu = Instance::new(&api, &host, "inertia", GUID);
    assert_eq!(fmu.set_real(&[vr::X_udot], &[40.0]), OK);
    fmu.setup(0.0, None);
    fmu.enter_init();
    assert_eq!(fmu.exit_init(), ERROR);
    assert!(
        host.has(
            ERROR,
            &["fmi2ExitInitializationMode", "inertia matrix (eq. 4)"]
        ),
        "{}",
        host.dump()
    );
}

/// Reset from StepFailed (the conformance checks cover the other states).
#[test]
fn reset_after_a_discarded_step_restores_start_values() {
    let api = plant_api();
    let host = Host::new();
    let fmu = Instance::new(&api, &host, "reset-failed", GUID);
    assert_eq!(fmu.set_real(&[vr::u0, vr::max_substep], &[1.7, 1.0]), OK);
    fmu.initialize();
    fmu.set_real(&[vr::F_P], &[1e9]);
    assert_eq!(fmu.do_step(0.0, 1.0), DISCARD);
    assert_eq!(fmu.reset(), OK);
    fmu.initialize();
    assert_eq!(fmu.get_real(&[vr::u]), (OK, vec![1.0]));
    assert_eq!(fmu.do_step(0.0, 0.01), OK);
}

#[test]
fn runaway_state_is_discarded_and_the_last_good_state_kept() {
    let api = plant_api();
    let host = Host::new();
    let fmu = Instance::new(&api, &host, "runaway", GUID);
    fmu.initialize();
    assert_eq!(fmu.do_step(0.0, 0.01), OK);
    let (_, before) = fmu.get_real(&STATE);
    assert_eq!(fmu.set_real(&[vr::F_P], &[1e9]), OK);
    assert_eq!(fmu.do_step(0.01, 1.0), DISCARD);
    assert!(
        host.has(DISCARD, &["fmi2DoStep", "discarded", "state u =", "bound"]),
        "{}",
        host.dump()
    );
    let (s, after) = fmu.get_real(&STATE);
    assert_eq!(s, OK);
    assert_eq!(
        after, before,
        "state kept at the start of the discarded step"
    );
    assert!(after.iter().all(|x| x.is_finite()));
    assert_eq!(fmu.last_successful_time(), (OK, 0.01));
    assert_eq!(fmu.terminated(), (OK, 1));
    assert_eq!(fmu.terminate(), OK, "Terminate is legal in StepFailed");

    let fmu = Instance::new(&api, &host, "runaway2", GUID);
    fmu.initialize();
    fmu.set_real(&[vr::F_P], &[1e9]);
    assert_eq!(fmu.do_step(0.0, 1.0), DISCARD);
    assert_eq!(fmu.do_step(0.0, 0.01), ERROR, "no DoStep in StepFailed");
    assert!(host.has(ERROR, &["fmi2DoStep: illegal call sequence", "StepFailed"]));
}

#[test]
fn variable_steps_match_fixed_steps() {
    let api = plant_api();
    let host = Host::new();
    let run = |steps: &[f64]| {
        let fmu = Instance::new(&api, &host, "var", GUID);
        fmu.initialize();
        fmu.set_real(&[vr::F_P, vr::delta], &[5.0, 0.05]);
        let mut t = 0.0;
        for &h in steps {
            assert_eq!(fmu.do_step(t, h), OK);
            t += h;
        }
        fmu.get_real(&STATE).1
    };
    let fixed = run(&[0.01; 200]);
    let mixed: Vec<f64> = (0..200)
        .map(|k| [0.004, 0.016, 0.01, 0.0025, 0.0175][k % 5])
        .collect();
    let varied = run(&mixed);
    for (a, b) in fixed.iter().zip(&varied) {
        assert!(
            (a - b).abs() <= 1e-9 * (1.0 + a.abs()),
            "{fixed:?} vs {varied:?}"
        );
    }
}

/// Every input and parameter lands in its own field of the model (issue
/// #13): a swapped or dropped mapping in the reader fails here.
#[test]
fn every_parameter_reaches_its_own_field() {
    let findings = fmi2_testkit::mapping::parameter_mapping::<auv_plant::Plant>(
        &[("limit_actuators", true)],
        &[],
    );
    assert!(findings.is_empty(), "{findings:#?}");
}
