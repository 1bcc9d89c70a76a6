//! AuvPlant through its exported `extern "C"` functions: the normal life
//! cycle, every misuse of issue #2 item 7, and a forced panic per entry point
//! (this test build enables `fault-injection`).

use auv_dynamics::{Inputs, Integrator, State, Vehicle, VehicleParams};
use auv_plant::{GUID, vr};
use fmi2_testkit::{DISCARD, ERROR, Host, Instance, OK, WARNING, api, sys};

fn plant_api() -> fmi2_testkit::Api {
    api!(auv_plant)
}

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
fn wrong_guid_model_exchange_and_bad_names_return_null_with_a_message() {
    let api = plant_api();
    let host = Host::new();
    let cb = host.callbacks();
    let cs = sys::fmi2Type_fmi2CoSimulation;
    let guid = Some(GUID);
    assert!(
        Instance::instantiate_with(
            &api,
            Some("g"),
            cs,
            Some("{00000000-0000-0000-0000-000000000000}"),
            None,
            Some(&cb),
            false
        )
        .is_none()
    );
    assert!(
        host.has(
            ERROR,
            &[
                "fmi2Instantiate",
                "fmuGUID",
                "{00000000-0000-0000-0000-000000000000}",
                GUID
            ]
        ),
        "{}",
        host.dump()
    );
    assert!(
        Instance::instantiate_with(&api, Some("g"), cs, None, None, Some(&cb), false).is_none()
    );
    assert!(host.has(ERROR, &["fmuGUID is NULL"]));
    assert!(
        Instance::instantiate_with(
            &api,
            Some("me"),
            sys::fmi2Type_fmi2ModelExchange,
            guid,
            None,
            Some(&cb),
            false
        )
        .is_none()
    );
    assert!(
        host.has(ERROR, &["fmuType = 0", "fmi2CoSimulation"]),
        "{}",
        host.dump()
    );
    assert!(
        Instance::instantiate_with(&api, Some("t7"), 7, guid, None, Some(&cb), false).is_none()
    );
    assert!(Instance::instantiate_with(&api, None, cs, guid, None, Some(&cb), false).is_none());
    assert!(
        Instance::instantiate_with(&api, Some("  "), cs, guid, None, Some(&cb), false).is_none()
    );
    assert!(host.has(ERROR, &["instanceName must be a non-empty string"]));
    assert!(Instance::instantiate_with(&api, Some("nofns"), cs, guid, None, None, false).is_none());
}

#[test]
fn every_resource_uri_form_is_accepted_and_others_only_warn() {
    let api = plant_api();
    let host = Host::new();
    let cb = host.callbacks();
    let cs = sys::fmi2Type_fmi2CoSimulation;
    for uri in [
        None,
        Some(""),
        Some("file:///tmp/AuvPlant/resources"),
        Some("file:/tmp/AuvPlant/resources/"),
        Some("file://localhost/tmp/AuvPlant/resources"),
        Some("file:///tmp/with%20space/%7Bguid%7D/resources"),
    ] {
        assert!(
            Instance::instantiate_with(&api, Some("uri"), cs, Some(GUID), uri, Some(&cb), false)
                .is_some(),
            "{uri:?}"
        );
    }
    assert!(!host.has(WARNING, &[]));
    let fmu = Instance::instantiate_with(
        &api,
        Some("uri"),
        cs,
        Some(GUID),
        Some("http://example.com/r"),
        Some(&cb),
        false,
    );
    assert!(fmu.is_some());
    assert!(
        host.has(
            WARNING,
            &["fmuResourceLocation ignored", "http://example.com/r"]
        ),
        "{}",
        host.dump()
    );
}

#[test]
fn a_null_logger_is_tolerated() {
    let api = plant_api();
    let cb = Host::silent_callbacks();
    let fmu = Instance::instantiate_with(
        &api,
        Some("quiet"),
        sys::fmi2Type_fmi2CoSimulation,
        Some(GUID),
        None,
        Some(&cb),
        true,
    )
    .expect("instantiates without a logger");
    fmu.initialize();
    assert_eq!(
        fmu.set_real(&[9999], &[1.0]),
        ERROR,
        "errors still reported by status"
    );
}

#[test]
fn unknown_value_reference_is_an_error_that_names_it() {
    let api = plant_api();
    let host = Host::new();
    let fmu = Instance::new(&api, &host, "vr", GUID);
    fmu.initialize();
    assert_eq!(fmu.get_real(&[vr::u, 4242]).0, ERROR);
    assert!(
        host.has(ERROR, &["fmi2GetReal", "unknown Real value reference 4242"]),
        "{}",
        host.dump()
    );
    assert_eq!(fmu.do_step(0.0, 0.01), ERROR, "instance is in state Error");
    assert!(host.has(
        ERROR,
        &["fmi2DoStep", "illegal call sequence", "state Error"]
    ));
    assert_eq!(fmu.reset(), OK, "Reset leaves the Error state");
    fmu.initialize();
    assert_eq!(fmu.do_step(0.0, 0.01), OK);
    // a Boolean vr that exists asked as Real is named
    assert_eq!(fmu.get_boolean(&[vr::limit_actuators]).0, OK);
}

#[test]
fn non_finite_inputs_are_refused_and_nothing_is_stored() {
    let api = plant_api();
    let host = Host::new();
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let fmu = Instance::new(&api, &host, "nan", GUID);
        fmu.initialize();
        assert_eq!(fmu.set_real(&[vr::F_P, vr::delta], &[3.0, bad]), ERROR);
        assert!(
            host.has(
                ERROR,
                &["fmi2SetReal", "'delta'", &bad.to_string(), "not finite"]
            ),
            "{}",
            host.dump()
        );
        assert_eq!(
            fmu.get_real(&[vr::F_P, vr::delta]),
            (OK, vec![0.0, 0.0]),
            "batch is atomic"
        );
    }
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

#[test]
fn bad_step_sizes_time_mismatch_and_stop_time_are_errors() {
    let api = plant_api();
    let host = Host::new();
    for h in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let fmu = Instance::new(&api, &host, "h", GUID);
        fmu.initialize();
        assert_eq!(fmu.do_step(0.0, h), ERROR, "h = {h}");
        assert!(host.has(
            ERROR,
            &[
                "fmi2DoStep",
                "communicationStepSize",
                "must be finite and > 0"
            ]
        ));
    }
    let fmu = Instance::new(&api, &host, "tc", GUID);
    fmu.initialize();
    assert_eq!(fmu.do_step(0.0, 0.01), OK);
    assert_eq!(fmu.do_step(0.5, 0.01), ERROR);
    assert!(
        host.has(
            ERROR,
            &["expected currentCommunicationPoint = 0.01", "but was 0.5"]
        ),
        "{}",
        host.dump()
    );

    let fmu = Instance::new(&api, &host, "stop", GUID);
    assert_eq!(fmu.setup(0.0, Some(0.02)), OK);
    fmu.enter_init();
    fmu.exit_init();
    assert_eq!(fmu.do_step(0.0, 0.01), OK);
    assert_eq!(
        fmu.do_step(0.01, 0.01),
        OK,
        "reaching stopTime exactly is fine"
    );
    assert_eq!(fmu.do_step(0.02, 0.01), ERROR);
    assert!(host.has(ERROR, &["after stopTime = 0.02"]));

    let fmu = Instance::new(&api, &host, "huge", GUID);
    fmu.initialize();
    assert_eq!(
        fmu.do_step(0.0, 1e300),
        DISCARD,
        "too many substeps: the master may retry smaller"
    );
    assert!(host.has(DISCARD, &["substeps"]), "{}", host.dump());
}

#[test]
fn illegal_call_sequences_are_errors() {
    let api = plant_api();
    let host = Host::new();
    let fmu = Instance::new(&api, &host, "seq1", GUID);
    assert_eq!(
        fmu.do_step(0.0, 0.01),
        ERROR,
        "DoStep before initialisation"
    );
    assert!(
        host.has(
            ERROR,
            &["fmi2DoStep: illegal call sequence: not allowed in state Instantiated"]
        ),
        "{}",
        host.dump()
    );

    let fmu = Instance::new(&api, &host, "seq2", GUID);
    assert_eq!(fmu.get_real(&[vr::u]).0, ERROR, "Get in Instantiated");
    let fmu = Instance::new(&api, &host, "seq3", GUID);
    assert_eq!(fmu.exit_init(), ERROR);
    let fmu = Instance::new(&api, &host, "seq4", GUID);
    fmu.initialize();
    assert_eq!(fmu.terminate(), OK);
    assert_eq!(fmu.terminate(), ERROR, "Terminate twice");
    assert!(host.has(
        ERROR,
        &["fmi2Terminate: illegal call sequence", "state Terminated"]
    ));
    let fmu = Instance::new(&api, &host, "seq5", GUID);
    fmu.initialize();
    assert_eq!(
        fmu.set_real(&[vr::u], &[3.0]),
        ERROR,
        "outputs cannot be set"
    );
    assert!(host.has(ERROR, &["'u'", "causality output"]));
    let fmu = Instance::new(&api, &host, "seq6", GUID);
    fmu.initialize();
    assert_eq!(
        fmu.set_real(&[vr::m], &[31.0]),
        ERROR,
        "fixed parameter after initialisation"
    );
    assert!(host.has(ERROR, &["'m'", "fixed parameter", "StepComplete"]));
    let fmu = Instance::new(&api, &host, "seq7", GUID);
    fmu.initialize();
    assert_eq!(fmu.setup(0.0, None), ERROR);
    assert_eq!(fmu.enter_init(), ERROR);
}

#[test]
fn reset_from_every_reachable_state_restores_start_values() {
    let api = plant_api();
    let host = Host::new();
    type Drive = fn(&Instance);
    let drives: [(&str, Drive); 6] = [
        ("Instantiated", |_| {}),
        ("InitializationMode", |f| {
            f.setup(0.0, None);
            f.enter_init();
        }),
        ("StepComplete", |f| {
            f.initialize();
            f.do_step(0.0, 0.01);
        }),
        ("StepFailed", |f| {
            f.set_real(&[vr::max_substep], &[1.0]);
            f.initialize();
            f.set_real(&[vr::F_P], &[1e9]);
            f.do_step(0.0, 1.0);
        }),
        ("Terminated", |f| {
            f.initialize();
            f.terminate();
        }),
        ("Error", |f| {
            f.initialize();
            f.do_step(5.0, 0.01);
        }),
    ];
    for (name, drive) in drives {
        let fmu = Instance::new(&api, &host, name, GUID);
        assert_eq!(fmu.set_real(&[vr::u0], &[1.7]), OK);
        drive(&fmu);
        assert_eq!(fmu.reset(), OK, "Reset in {name}");
        fmu.initialize();
        assert_eq!(
            fmu.get_real(&[vr::u]),
            (OK, vec![1.0]),
            "start value after Reset in {name}"
        );
        assert_eq!(
            fmu.do_step(0.0, 0.01),
            OK,
            "time restarts at 0 after Reset in {name}"
        );
    }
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

#[test]
fn logger_gets_percent_s_and_hash_is_escaped() {
    let api = plant_api();
    let host = Host::new();
    let fmu = Instance::new(&api, &host, "name%n%s#1", GUID);
    assert_eq!(fmu.set_debug_logging(true, &["log%n%s%s#r3#"]), ERROR);
    let msgs = host.messages();
    let m = msgs
        .iter()
        .find(|m| m.status == ERROR)
        .expect("error logged");
    assert!(
        m.text.contains("unknown log category 'log%n%s%s##r3##'"),
        "{}",
        m.text
    );
    assert_eq!(
        m.instance, "name%n%s#1",
        "the FMU passes its own copy of the name"
    );
    assert_eq!(m.category, "logStatusError");
}

#[test]
fn debug_logging_categories_are_honoured() {
    let api = plant_api();
    let host = Host::new();
    let cb = host.callbacks();
    let fmu = Instance::instantiate_with(
        &api,
        Some("cats"),
        sys::fmi2Type_fmi2CoSimulation,
        Some(GUID),
        None,
        Some(&cb),
        false,
    )
    .expect("instance");
    fmu.initialize();
    assert!(
        host.messages().iter().all(|m| m.category != "logEvents"),
        "events off with loggingOn = false"
    );
    assert_eq!(fmu.set_debug_logging(true, &["logEvents"]), OK);
    fmu.terminate();
    assert!(host.has(OK, &["fmi2Terminate: terminated"]));
    assert_eq!(fmu.set_debug_logging(false, &["logStatusError"]), OK);
    host.take();
    assert_eq!(fmu.terminate(), ERROR);
    assert!(!host.has(ERROR, &[]), "logStatusError switched off");
    assert_eq!(
        fmu.set_debug_logging(true, &[]),
        OK,
        "n = 0: all categories on"
    );
    assert_eq!(fmu.reset(), OK);
    assert_eq!(fmu.set_debug_logging(false, &["logAll"]), OK);
    host.take();
    assert_eq!(fmu.exit_init(), ERROR);
    assert!(host.messages().is_empty());
}

#[test]
fn unsupported_optional_functions_return_error_with_a_message() {
    let api = plant_api();
    let host = Host::new();
    let fmu = Instance::new(&api, &host, "opt", GUID);
    fmu.initialize();
    let mut state: sys::fmi2FMUstate = std::ptr::null_mut();
    // SAFETY: live instance, valid out pointer.
    assert_eq!(
        unsafe { api.get_fmu_state.expect("fn")(fmu.c, &mut state) },
        ERROR
    );
    assert!(
        host.has(ERROR, &["fmi2GetFMUstate", "canGetAndSetFMUstate"]),
        "{}",
        host.dump()
    );
    let fmu = Instance::new(&api, &host, "opt2", GUID);
    fmu.initialize();
    // SAFETY: live instance.
    assert_eq!(unsafe { api.cancel_step.expect("fn")(fmu.c) }, ERROR);
    assert!(host.has(ERROR, &["fmi2CancelStep: illegal call sequence"]));
    let fmu = Instance::new(&api, &host, "opt3", GUID);
    fmu.initialize();
    let mut st = 99;
    // SAFETY: valid out pointer.
    let s = unsafe {
        api.get_status.expect("fn")(fmu.c, sys::fmi2StatusKind_fmi2DoStepStatus, &mut st)
    };
    assert_eq!(s, DISCARD, "nothing pending");
    // SAFETY: NULL out pointer must be refused, not written.
    let s = unsafe {
        api.get_real_status.expect("fn")(
            fmu.c,
            sys::fmi2StatusKind_fmi2LastSuccessfulTime,
            std::ptr::null_mut(),
        )
    };
    assert_eq!(s, ERROR);
}

#[test]
fn null_component_and_null_arrays_do_not_crash() {
    let api = plant_api();
    let host = Host::new();
    // SAFETY: NULL component must be refused.
    unsafe {
        assert_eq!(
            api.do_step.expect("fn")(std::ptr::null_mut(), 0.0, 0.01, 1),
            ERROR
        );
        assert_eq!(
            api.get_real.expect("fn")(
                std::ptr::null_mut(),
                std::ptr::null(),
                0,
                std::ptr::null_mut()
            ),
            ERROR
        );
        api.free_instance.expect("fn")(std::ptr::null_mut());
    }
    let fmu = Instance::new(&api, &host, "nullarrays", GUID);
    fmu.initialize();
    // SAFETY: NULL arrays with n = 0 are legal; with n > 0 they must be refused.
    unsafe {
        assert_eq!(
            api.get_real.expect("fn")(fmu.c, std::ptr::null(), 0, std::ptr::null_mut()),
            OK
        );
        assert_eq!(
            api.set_real.expect("fn")(fmu.c, std::ptr::null(), 0, std::ptr::null()),
            OK
        );
        assert_eq!(
            api.get_real.expect("fn")(fmu.c, std::ptr::null(), 3, std::ptr::null_mut()),
            ERROR
        );
    }
    assert!(
        host.has(ERROR, &["fmi2GetReal", "vr is NULL but its length is 3"]),
        "{}",
        host.dump()
    );
}

/// Every entry point that takes an instance, called once in a state where it
/// is legal, with an instance named `panic@<function>`: the injected panic
/// must come back as fmi2Error with a message, and the host must survive.
#[test]
fn an_injected_panic_in_any_entry_point_becomes_an_error() {
    let api = plant_api();
    let host = Host::new();
    let names = [
        "fmi2SetupExperiment",
        "fmi2EnterInitializationMode",
        "fmi2ExitInitializationMode",
        "fmi2SetReal",
        "fmi2GetReal",
        "fmi2DoStep",
        "fmi2Terminate",
        "fmi2Reset",
        "fmi2SetDebugLogging",
        "fmi2GetRealStatus",
    ];
    for name in names {
        let label = format!("panic@{name}");
        let fmu = Instance::new(&api, &host, &label, GUID);
        let status = match name {
            "fmi2SetupExperiment" => fmu.setup(0.0, None),
            "fmi2EnterInitializationMode" => {
                fmu.setup(0.0, None);
                fmu.enter_init()
            }
            "fmi2ExitInitializationMode" => {
                fmu.setup(0.0, None);
                fmu.enter_init();
                fmu.exit_init()
            }
            "fmi2SetReal" => fmu.set_real(&[vr::F_P], &[1.0]),
            "fmi2GetReal" => {
                fmu.initialize();
                fmu.get_real(&[vr::u]).0
            }
            "fmi2DoStep" => {
                fmu.initialize();
                fmu.do_step(0.0, 0.01)
            }
            "fmi2Terminate" => {
                fmu.initialize();
                fmu.terminate()
            }
            "fmi2Reset" => fmu.reset(),
            "fmi2SetDebugLogging" => fmu.set_debug_logging(true, &[]),
            _ => {
                fmu.initialize();
                fmu.do_step(0.0, 0.01);
                fmu.last_successful_time().0
            }
        };
        assert_eq!(status, ERROR, "{name}");
        assert!(
            host.has(ERROR, &[name, "internal error (panic)", "injected panic"]),
            "{name}: {}",
            host.dump()
        );
    }
    // Instantiate and FreeInstance: no crash, no leak of the host.
    let cb = host.callbacks();
    assert!(
        Instance::instantiate_with(
            &api,
            Some("panic@fmi2Instantiate"),
            sys::fmi2Type_fmi2CoSimulation,
            Some(GUID),
            None,
            Some(&cb),
            true
        )
        .is_none()
    );
    drop(Instance::new(&api, &host, "panic@fmi2FreeInstance", GUID));
}

#[test]
fn types_platform_and_version() {
    let api = plant_api();
    // SAFETY: static strings.
    unsafe {
        assert_eq!(
            std::ffi::CStr::from_ptr(api.get_types_platform.expect("fn")()),
            c"default"
        );
        assert_eq!(
            std::ffi::CStr::from_ptr(api.get_version.expect("fn")()),
            c"2.0"
        );
    }
}
