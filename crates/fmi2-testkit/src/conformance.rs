//! FMI 2.0 boundary checks shared by every FMU of the project: each
//! function runs one group of checks against an FMU linked as an rlib and
//! panics (fails the calling test) on the first violation.

use crate::api::{Api, DISCARD, ERROR, Instance, OK, WARNING};
use crate::{Host, sys};

pub use crate::state_machine::state_machine_exhaustive;

/// `(value reference, lowest, highest)` of every bounded output, read from
/// the instance's parameters (e.g. actuator limits).
pub type OutputBounds = fn(&Instance) -> Vec<(u32, f64, f64)>;

/// What the checks need to know about an FMU.
#[derive(Clone, Copy)]
pub struct Subject<'a> {
    /// The exported functions.
    pub api: &'a Api,
    /// The GUID compiled into the binary.
    pub guid: &'a str,
    /// A Real input, and a legal value for it.
    pub input: (u32, f64),
    /// A second Real input (for atomic-batch checks), and a legal value.
    pub other_input: (u32, f64),
    /// A Real output.
    pub output: u32,
    /// A fixed Real parameter and a legal value for it.
    pub fixed_parameter: (u32, f64),
    /// The FMU's variable table (the one its modelDescription.xml is
    /// generated from), for checks over every input and parameter.
    pub variables: &'a [model_description::Variable],
    /// Bounds the Real outputs must respect, read from the instance (e.g.
    /// actuator limits that are parameters): `(vr, lower, upper)`.
    pub output_bounds: Option<OutputBounds>,
}

impl<'a> Subject<'a> {
    fn new_instance(&self, host: &Host, name: &str) -> Instance<'a> {
        Instance::new(self.api, host, name, self.guid)
    }
}

/// Wrong GUID, ModelExchange or an invalid fmuType, NULL/blank instance
/// names and NULL callbacks: `fmi2Instantiate` returns NULL and, where a
/// logger exists, says why.
pub fn instantiate_refusals(s: Subject) {
    let host = Host::new();
    let cb = host.callbacks();
    let cs = sys::fmi2Type_fmi2CoSimulation;
    let zero = "{00000000-0000-0000-0000-000000000000}";
    let make = |name: Option<&str>,
                ty: u32,
                guid: Option<&str>,
                cb: Option<&sys::fmi2CallbackFunctions>| {
        Instance::instantiate_with(s.api, name, ty, guid, None, cb, false).is_some()
    };
    assert!(!make(Some("g"), cs, Some(zero), Some(&cb)));
    assert!(
        host.has(ERROR, &["fmi2Instantiate", "fmuGUID", zero, s.guid]),
        "{}",
        host.dump()
    );
    assert!(!make(Some("g"), cs, None, Some(&cb)));
    assert!(host.has(ERROR, &["fmuGUID is NULL"]));
    assert!(!make(
        Some("me"),
        sys::fmi2Type_fmi2ModelExchange,
        Some(s.guid),
        Some(&cb)
    ));
    assert!(
        host.has(ERROR, &["fmuType = 0", "fmi2CoSimulation"]),
        "{}",
        host.dump()
    );
    assert!(!make(Some("t7"), 7, Some(s.guid), Some(&cb)));
    assert!(!make(None, cs, Some(s.guid), Some(&cb)));
    assert!(!make(Some("  "), cs, Some(s.guid), Some(&cb)));
    assert!(host.has(ERROR, &["instanceName must be a non-empty string"]));
    assert!(!make(Some("nofns"), cs, Some(s.guid), None));
    assert!(make(Some("ok"), cs, Some(s.guid), Some(&cb)));
}

/// Every `file` URI form of checklist section D is accepted silently; other
/// schemes only warn (the FMUs need no resources).
pub fn resource_uris(s: Subject) {
    let host = Host::new();
    let cb = host.callbacks();
    let cs = sys::fmi2Type_fmi2CoSimulation;
    for uri in [
        None,
        Some(""),
        Some("file:///tmp/fmu/resources"),
        Some("file:/tmp/fmu/resources/"),
        Some("file://localhost/tmp/fmu/resources"),
        Some("file:///tmp/with%20space/%7Bguid%7D/resources"),
    ] {
        let f =
            Instance::instantiate_with(s.api, Some("uri"), cs, Some(s.guid), uri, Some(&cb), false);
        assert!(f.is_some(), "{uri:?}");
    }
    assert!(!host.has(WARNING, &[]));
    let f = Instance::instantiate_with(
        s.api,
        Some("uri"),
        cs,
        Some(s.guid),
        Some("http://example.com/r"),
        Some(&cb),
        false,
    );
    assert!(f.is_some());
    assert!(
        host.has(
            WARNING,
            &["fmuResourceLocation ignored", "http://example.com/r"]
        ),
        "{}",
        host.dump()
    );
}

/// Without a logger the FMU still works and still reports errors by status.
pub fn null_logger(s: Subject) {
    let cb = Host::silent_callbacks();
    let f = Instance::instantiate_with(
        s.api,
        Some("quiet"),
        sys::fmi2Type_fmi2CoSimulation,
        Some(s.guid),
        None,
        Some(&cb),
        true,
    )
    .expect("instantiates without a logger");
    f.initialize();
    assert_eq!(f.do_step(0.0, 0.01), OK);
    assert_eq!(f.set_real(&[99_999], &[1.0]), ERROR);
}

/// An unknown value reference is an error naming it; the instance is then
/// in state Error until `fmi2Reset`.
pub fn unknown_value_reference(s: Subject) {
    let host = Host::new();
    let f = s.new_instance(&host, "vr");
    f.initialize();
    assert_eq!(f.get_real(&[s.output, 99_999]).0, ERROR);
    assert!(
        host.has(
            ERROR,
            &["fmi2GetReal", "unknown Real value reference 99999"]
        ),
        "{}",
        host.dump()
    );
    assert_eq!(f.do_step(0.0, 0.01), ERROR);
    assert!(host.has(
        ERROR,
        &["fmi2DoStep", "illegal call sequence", "state Error"]
    ));
    assert_eq!(f.reset(), OK);
    f.initialize();
    assert_eq!(f.do_step(0.0, 0.01), OK);
    assert_eq!(f.get_integer(&[99_999]).0, ERROR);
    assert_eq!(f.reset(), OK);
    f.initialize();
    assert_eq!(f.get_boolean(&[99_999]).0, ERROR);
}

/// NaN and +/-Inf are refused with a message naming the variable; the
/// batch is atomic (nothing is stored).
pub fn non_finite_inputs(s: Subject) {
    let host = Host::new();
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let f = s.new_instance(&host, "nan");
        f.initialize();
        let (before, _) = (f.get_real(&[s.input.0, s.other_input.0]).1, ());
        assert_eq!(
            f.set_real(&[s.other_input.0, s.input.0], &[s.other_input.1, bad]),
            ERROR
        );
        assert!(
            host.has(ERROR, &["fmi2SetReal", &bad.to_string(), "not finite"]),
            "{}",
            host.dump()
        );
        assert_eq!(
            f.get_real(&[s.input.0, s.other_input.0]),
            (OK, before),
            "batch is atomic"
        );
    }
}

/// `h` in {0, -1, NaN, Inf}, a communication point off the instance time,
/// and a step past the stop time are errors with messages.
pub fn bad_step_sizes_and_times(s: Subject) {
    let host = Host::new();
    for h in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let f = s.new_instance(&host, "h");
        f.initialize();
        assert_eq!(f.do_step(0.0, h), ERROR, "h = {h}");
        assert!(host.has(
            ERROR,
            &[
                "fmi2DoStep",
                "communicationStepSize",
                "must be finite and > 0"
            ]
        ));
    }
    let f = s.new_instance(&host, "tc");
    f.initialize();
    assert_eq!(f.do_step(0.0, 0.01), OK);
    assert_eq!(f.do_step(0.5, 0.01), ERROR);
    assert!(
        host.has(
            ERROR,
            &["expected currentCommunicationPoint = 0.01", "but was 0.5"]
        ),
        "{}",
        host.dump()
    );
    let f = s.new_instance(&host, "stop");
    assert_eq!(f.setup(0.0, Some(0.02)), OK);
    assert_eq!(f.enter_init(), OK);
    assert_eq!(f.exit_init(), OK);
    assert_eq!(f.do_step(0.0, 0.01), OK);
    assert_eq!(
        f.do_step(0.01, 0.01),
        OK,
        "reaching stopTime exactly is fine"
    );
    assert_eq!(f.do_step(0.02, 0.01), ERROR);
    assert!(host.has(ERROR, &["after stopTime = 0.02"]));
    let f = s.new_instance(&host, "huge");
    f.initialize();
    assert_eq!(
        f.do_step(0.0, 1e300),
        DISCARD,
        "a step too long to compute is discarded"
    );
    assert!(
        host.has(DISCARD, &["fmi2DoStep", "discarded", "state kept"]),
        "{}",
        host.dump()
    );
}

/// Calls in the wrong state, and sets the variable's causality/variability
/// forbid, are errors with "illegal call sequence" or a reason.
pub fn illegal_call_sequences(s: Subject) {
    let host = Host::new();
    let f = s.new_instance(&host, "seq1");
    assert_eq!(f.do_step(0.0, 0.01), ERROR);
    assert!(
        host.has(
            ERROR,
            &["fmi2DoStep: illegal call sequence: not allowed in state Instantiated"]
        ),
        "{}",
        host.dump()
    );
    let f = s.new_instance(&host, "seq2");
    assert_eq!(f.get_real(&[s.output]).0, ERROR, "Get in Instantiated");
    let f = s.new_instance(&host, "seq3");
    assert_eq!(f.exit_init(), ERROR);
    let f = s.new_instance(&host, "seq4");
    f.initialize();
    assert_eq!(f.terminate(), OK);
    assert_eq!(f.terminate(), ERROR);
    assert!(host.has(
        ERROR,
        &["fmi2Terminate: illegal call sequence", "state Terminated"]
    ));
    let f = s.new_instance(&host, "seq5");
    f.initialize();
    assert_eq!(f.set_real(&[s.output], &[3.0]), ERROR);
    assert!(host.has(ERROR, &["causality output"]));
    let f = s.new_instance(&host, "seq6");
    f.initialize();
    assert_eq!(
        f.set_real(&[s.fixed_parameter.0], &[s.fixed_parameter.1]),
        ERROR
    );
    assert!(host.has(ERROR, &["fixed parameter", "StepComplete"]));
    let f = s.new_instance(&host, "seq7");
    f.initialize();
    assert_eq!(f.setup(0.0, None), ERROR);
    let f = s.new_instance(&host, "seq8");
    f.initialize();
    assert_eq!(f.enter_init(), ERROR);
    let f = s.new_instance(&host, "seq9");
    assert_eq!(
        f.set_real(&[s.input.0, s.input.0], &[s.input.1, s.input.1]),
        ERROR
    );
    assert!(host.has(ERROR, &["listed more than once"]));
}

/// `fmi2Reset` from Instantiated, InitializationMode, StepComplete,
/// Terminated and Error restores the start values and restarts time.
pub fn reset_everywhere(s: Subject) {
    let host = Host::new();
    type Drive = fn(&Instance);
    let drives: [(&str, Drive); 5] = [
        ("Instantiated", |_| {}),
        ("InitializationMode", |f| {
            f.setup(0.0, None);
            f.enter_init();
        }),
        ("StepComplete", |f| {
            f.initialize();
            f.do_step(0.0, 0.01);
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
    let start = {
        let f = s.new_instance(&host, "start");
        f.setup(0.0, None);
        f.enter_init();
        f.get_real(&[s.fixed_parameter.0]).1
    };
    for (name, drive) in drives {
        let f = s.new_instance(&host, name);
        assert_eq!(
            f.set_real(&[s.fixed_parameter.0], &[s.fixed_parameter.1]),
            OK
        );
        drive(&f);
        assert_eq!(f.reset(), OK, "Reset in {name}");
        f.setup(0.0, None);
        f.enter_init();
        assert_eq!(
            f.get_real(&[s.fixed_parameter.0]),
            (OK, start.clone()),
            "start value after Reset in {name}"
        );
        assert_eq!(f.exit_init(), OK);
        assert_eq!(
            f.do_step(0.0, 0.01),
            OK,
            "time restarts at 0 after Reset in {name}"
        );
    }
}

/// The logger gets `"%s"` and the text: `%n`, `%s` and `#` in user text
/// survive `vsnprintf` literally (with `#` doubled), the FMU passes its own
/// copy of the instance name and the right category.
pub fn logger_format(s: Subject) {
    let host = Host::new();
    let f = s.new_instance(&host, "name%n%s#1");
    assert_eq!(f.set_debug_logging(true, &["log%n%s%s#r3#"]), ERROR);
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
    assert_eq!(m.instance, "name%n%s#1");
    assert_eq!(m.category, "logStatusError");
}

/// `loggingOn` and `fmi2SetDebugLogging` switch the declared categories.
pub fn debug_logging_categories(s: Subject) {
    let host = Host::new();
    let cb = host.callbacks();
    let f = Instance::instantiate_with(
        s.api,
        Some("cats"),
        sys::fmi2Type_fmi2CoSimulation,
        Some(s.guid),
        None,
        Some(&cb),
        false,
    )
    .expect("instance");
    f.initialize();
    assert!(
        host.messages().iter().all(|m| m.category != "logEvents"),
        "events off with loggingOn = false"
    );
    assert_eq!(f.set_debug_logging(true, &["logEvents"]), OK);
    f.terminate();
    assert!(host.has(OK, &["fmi2Terminate: terminated"]));
    assert_eq!(f.set_debug_logging(false, &["logStatusError"]), OK);
    host.take();
    assert_eq!(f.terminate(), ERROR);
    assert!(!host.has(ERROR, &[]), "logStatusError switched off");
    assert_eq!(f.set_debug_logging(true, &[]), OK);
    assert_eq!(f.reset(), OK);
    assert_eq!(f.set_debug_logging(false, &["logAll"]), OK);
    host.take();
    assert_eq!(f.exit_init(), ERROR);
    assert!(host.messages().is_empty());
}

/// Directional derivatives, cancel, status queries: errors or statuses as
/// documented.
pub fn optional_functions(s: Subject) {
    let host = Host::new();
    let api = s.api;
    let f = s.new_instance(&host, "opt");
    f.initialize();
    let vr = [s.output];
    let mut dv = [0.0];
    // SAFETY: live instance, arrays of length 1.
    let r = unsafe {
        api.get_directional_derivative.expect("fn")(
            f.c,
            vr.as_ptr(),
            1,
            vr.as_ptr(),
            1,
            dv.as_ptr(),
            dv.as_mut_ptr(),
        )
    };
    assert_eq!(r, ERROR);
    assert!(
        host.has(
            ERROR,
            &[
                "fmi2GetDirectionalDerivative",
                "providesDirectionalDerivative"
            ]
        ),
        "{}",
        host.dump()
    );
    let f = s.new_instance(&host, "opt2");
    f.initialize();
    // SAFETY: live instance.
    assert_eq!(unsafe { api.cancel_step.expect("fn")(f.c) }, ERROR);
    assert!(host.has(ERROR, &["fmi2CancelStep: illegal call sequence"]));
    let f = s.new_instance(&host, "opt3");
    f.initialize();
    let mut st = 99;
    // SAFETY: valid out pointer.
    let r =
        unsafe { api.get_status.expect("fn")(f.c, sys::fmi2StatusKind_fmi2DoStepStatus, &mut st) };
    assert_eq!(r, DISCARD, "nothing pending");
    assert_eq!(f.last_successful_time(), (OK, 0.0));
    assert_eq!(f.terminated(), (OK, 0));
    // SAFETY: a NULL out pointer must be refused, not written.
    let r = unsafe {
        api.get_real_status.expect("fn")(
            f.c,
            sys::fmi2StatusKind_fmi2LastSuccessfulTime,
            std::ptr::null_mut(),
        )
    };
    assert_eq!(r, ERROR);
}

/// NULL components, NULL arrays with n > 0 and n = 0 with NULL.
pub fn null_arguments(s: Subject) {
    let api = s.api;
    let host = Host::new();
    // SAFETY: a NULL component must be refused.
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
    let f = s.new_instance(&host, "nullarrays");
    f.initialize();
    // SAFETY: NULL arrays with n = 0 are legal; with n > 0 they must be refused.
    unsafe {
        assert_eq!(
            api.get_real.expect("fn")(f.c, std::ptr::null(), 0, std::ptr::null_mut()),
            OK
        );
        assert_eq!(
            api.set_real.expect("fn")(f.c, std::ptr::null(), 0, std::ptr::null()),
            OK
        );
        assert_eq!(
            api.get_real.expect("fn")(f.c, std::ptr::null(), 3, std::ptr::null_mut()),
            ERROR
        );
    }
    assert!(
        host.has(ERROR, &["fmi2GetReal", "vr is NULL but its length is 3"]),
        "{}",
        host.dump()
    );
}

/// In a `fault-injection` build, an instance named `panic@<function>`
/// panics inside that entry point: the host gets `fmi2Error` with a message
/// and keeps running.
pub fn injected_panics(s: Subject) {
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
        let f = s.new_instance(&host, &label);
        let status = match name {
            "fmi2SetupExperiment" => f.setup(0.0, None),
            "fmi2EnterInitializationMode" => {
                f.setup(0.0, None);
                f.enter_init()
            }
            "fmi2ExitInitializationMode" => {
                f.setup(0.0, None);
                f.enter_init();
                f.exit_init()
            }
            "fmi2SetReal" => f.set_real(&[s.input.0], &[s.input.1]),
            "fmi2GetReal" => {
                f.initialize();
                f.get_real(&[s.output]).0
            }
            "fmi2DoStep" => {
                f.initialize();
                f.do_step(0.0, 0.01)
            }
            "fmi2Terminate" => {
                f.initialize();
                f.terminate()
            }
            "fmi2Reset" => f.reset(),
            "fmi2SetDebugLogging" => f.set_debug_logging(true, &[]),
            _ => {
                f.initialize();
                f.do_step(0.0, 0.01);
                f.last_successful_time().0
            }
        };
        assert_eq!(status, ERROR, "{name}");
        assert!(
            host.has(ERROR, &[name, "internal error (panic)", "injected panic"]),
            "{name}: {}",
            host.dump()
        );
    }
    let cb = host.callbacks();
    assert!(
        Instance::instantiate_with(
            s.api,
            Some("panic@fmi2Instantiate"),
            sys::fmi2Type_fmi2CoSimulation,
            Some(s.guid),
            None,
            Some(&cb),
            true
        )
        .is_none()
    );
    drop(s.new_instance(&host, "panic@fmi2FreeInstance"));
}

/// `fmi2GetTypesPlatform` and `fmi2GetVersion`.
pub fn platform_and_version(s: Subject) {
    // SAFETY: static strings.
    unsafe {
        assert_eq!(
            std::ffi::CStr::from_ptr(s.api.get_types_platform.expect("fn")()),
            c"default"
        );
        assert_eq!(
            std::ffi::CStr::from_ptr(s.api.get_version.expect("fn")()),
            c"2.0"
        );
    }
}

/// Drive an instance to StepComplete, set the input, step `n` times from `t`.
fn run<'a>(f: &Instance<'a>, s: &Subject, t0: f64, n: usize, value: f64) -> f64 {
    let mut t = t0;
    for _ in 0..n {
        assert_eq!(f.set_real(&[s.input.0], &[value]), OK);
        let r = f.do_step(t, 0.01);
        assert_eq!(r, OK, "doStep at t = {t}");
        t += 0.01;
    }
    t
}

fn all_reals<'a>(f: &Instance<'a>, count: u32) -> Vec<f64> {
    let vrs: Vec<u32> = (1..count).collect();
    f.get_real(&vrs).1
}

/// Number of Real variables, probed on a scratch instance (the first unknown
/// value reference puts that instance into the Error state).
fn real_count(s: &Subject, host: &Host) -> u32 {
    let probe = s.new_instance(host, "probe");
    probe.initialize();
    (1..10_000)
        .find(|&vr| probe.get_real(&[vr]).0 != OK)
        .unwrap_or(10_000)
}

/// Rollback: save, step, restore, step again gives bit-identical values;
/// restoring also leaves the Error state; handles are reused and freed.
pub fn fmu_state_rollback(s: Subject) {
    let host = Host::new();
    let f = s.new_instance(&host, "rollback");
    f.initialize();
    let n_real = real_count(&s, &host);
    let t = run(&f, &s, 0.0, 50, s.input.1);
    let (r, mut saved) = f.get_state();
    assert_eq!(r, OK);
    let end = run(&f, &s, t, 80, s.input.1 * 0.5);
    let first = all_reals(&f, n_real);
    assert_eq!(f.set_state(saved), OK, "{}", host.dump());
    let end2 = run(&f, &s, t, 80, s.input.1 * 0.5);
    assert_eq!(end, end2);
    assert_eq!(all_reals(&f, n_real), first, "bit-identical after rollback");
    // an error state is left by restoring
    assert_eq!(f.do_step(123.0, 0.01), ERROR);
    assert_eq!(f.set_state(saved), OK);
    run(&f, &s, t, 80, s.input.1 * 0.5);
    assert_eq!(all_reals(&f, n_real), first);
    // reuse the handle, then free it twice (the second sees NULL)
    assert_eq!(f.get_state_into(&mut saved), OK);
    assert_eq!(f.free_state(&mut saved), OK);
    assert!(saved.is_null());
    assert_eq!(f.free_state(&mut saved), OK);
    assert_eq!(f.set_state(std::ptr::null_mut()), ERROR);
    assert!(host.has(ERROR, &["fmi2SetFMUstate", "FMUstate is NULL"]));
    // a non-NULL, misaligned pointer is reported as what it is (docs/robustness.md);
    // it is never dereferenced.
    let odd = std::ptr::without_provenance_mut::<std::ffi::c_void>(0x1001);
    assert_eq!(f.set_state(odd), ERROR);
    assert!(host.has(ERROR, &["fmi2SetFMUstate", "is misaligned"]));
    // a state saved in Initialization Mode restores that mode
    let g = s.new_instance(&host, "init-state");
    g.setup(0.0, None);
    g.enter_init();
    let (_, mut st) = g.get_state();
    g.exit_init();
    assert_eq!(g.do_step(0.0, 0.01), OK);
    assert_eq!(g.set_state(st), OK);
    assert_eq!(g.exit_init(), OK, "back in Initialization Mode");
    assert_eq!(g.free_state(&mut st), OK);
}

/// Serialise, deserialise into another instance, continue: identical.
pub fn fmu_state_serialization(s: Subject) {
    let host = Host::new();
    let n_real = real_count(&s, &host);
    let a = s.new_instance(&host, "a");
    a.initialize();
    let t = run(&a, &s, 0.0, 40, s.input.1);
    let (_, mut st) = a.get_state();
    let (r, blob) = a.serialize(st);
    assert_eq!(r, OK);
    assert_eq!(a.free_state(&mut st), OK);
    run(&a, &s, t, 60, s.input.1);
    let b = s.new_instance(&host, "b");
    let (r, mut st_b) = b.deserialize(&blob);
    assert_eq!(r, OK, "{}", host.dump());
    assert_eq!(b.set_state(st_b), OK);
    run(&b, &s, t, 60, s.input.1);
    assert_eq!(all_reals(&b, n_real), all_reals(&a, n_real));
    assert_eq!(b.free_state(&mut st_b), OK);
    // the blob is deterministic
    let (_, st2) = b.deserialize(&blob);
    let (_, blob2) = b.serialize(st2);
    assert_eq!(blob, blob2);
}

/// Corrupted, truncated, extended, empty and foreign blobs are refused with
/// a message and change nothing.
pub fn fmu_state_refusals(s: Subject) {
    let host = Host::new();
    let f = s.new_instance(&host, "blob");
    f.initialize();
    run(&f, &s, 0.0, 10, s.input.1);
    let (_, st) = f.get_state();
    let (_, blob) = f.serialize(st);
    let mut cases: Vec<(String, Vec<u8>, &str)> = vec![
        ("empty".into(), vec![], "truncated"),
        (
            "truncated".into(),
            blob[..blob.len() - 1].to_vec(),
            "expected payload",
        ),
        (
            "extended".into(),
            [blob.as_slice(), &[0u8]].concat(),
            "expected payload",
        ),
        (
            "magic".into(),
            [b"XXXXXXXX".as_slice(), &blob[8..]].concat(),
            "wrong magic",
        ),
        ("header only".into(), blob[..20].to_vec(), "truncated"),
    ];
    let mut version = blob.clone();
    version[8] ^= 0x02;
    cases.push(("version".into(), version, "layout version"));
    let mut guid = blob.clone();
    guid[17] ^= 0x01;
    cases.push(("guid".into(), guid, "belongs to GUID"));
    let header = 8 + 4 + 4 + s.guid.len() + 8;
    for pos in [header + 3, blob.len() / 2, blob.len() - 40, blob.len() - 1] {
        let mut flipped = blob.clone();
        flipped[pos] ^= 0x10;
        cases.push((format!("bit flip at {pos}"), flipped, "checksum"));
    }
    for (name, bytes, why) in cases {
        host.take();
        let (r, h) = f.deserialize(&bytes);
        assert_eq!(r, ERROR, "{name}");
        assert!(h.is_null(), "{name}: no handle");
        assert!(
            host.has(ERROR, &["fmi2DeSerializeFMUstate", why]),
            "{name}: {}",
            host.dump()
        );
        assert_eq!(f.reset(), OK);
        f.initialize();
    }
}

/// One `#[test]` per check for a subject: `fmi2_testkit::conformance_tests!(subject());`
#[macro_export]
macro_rules! conformance_tests {
    ($subject:expr) => {
        $crate::conformance_tests!(@each $subject; conformance;
            instantiate_refusals, resource_uris, null_logger, unknown_value_reference,
            non_finite_inputs, bad_step_sizes_and_times, illegal_call_sequences, reset_everywhere,
            logger_format, debug_logging_categories, optional_functions, null_arguments,
            injected_panics, platform_and_version, fmu_state_rollback, fmu_state_serialization,
            fmu_state_refusals, state_machine_exhaustive);
        $crate::conformance_tests!(@each $subject; fuzz; call_sequences_agree_with_the_table);
        $crate::conformance_tests!(@each $subject; battery;
            instantiate_wrong_guid,
            instantiate_null_guid,
            instantiate_guid_in_other_case,
            instantiate_model_exchange,
            instantiate_invalid_fmu_type,
            instantiate_null_instance_name,
            instantiate_blank_instance_name,
            instantiate_null_callbacks,
            instantiate_non_utf8_guid,
            instance_name_non_utf8,
            instance_name_with_printf_directives,
            uri_null,
            uri_empty,
            uri_file_triple_slash,
            uri_file_single_slash,
            uri_file_localhost,
            uri_percent_encoded,
            uri_http,
            uri_relative,
            uri_bad_percent_escape,
            uri_non_utf8,
            null_component_every_function,
            foreign_component_pointer,
            null_value_array_with_n,
            null_vr_array_with_n,
            zero_length_with_null_arrays,
            huge_length,
            null_status_out_pointers,
            null_fmu_state_out_pointers,
            bad_serialization_buffers,
            debug_logging_bad_categories,
            unknown_real_value_reference,
            unknown_integer_and_boolean_value_references,
            string_value_references,
            wrong_type_value_reference,
            duplicated_value_reference_in_set,
            duplicated_value_reference_in_get,
            set_batch_is_atomic,
            set_output,
            set_fixed_parameter_after_initialization,
            set_fixed_parameter_in_initialization_mode,
            boolean_values_other_than_zero_and_one,
            integer_parameter_out_of_range,
            real_parameter_out_of_range,
            nan_on_every_input_and_parameter,
            positive_infinity_on_every_input_and_parameter,
            negative_infinity_on_every_input_and_parameter,
            negative_zero_on_every_input_and_parameter,
            subnormal_on_every_input_and_parameter,
            huge_on_every_input_and_parameter,
            negative_huge_on_every_input_and_parameter,
            step_size_zero,
            step_size_negative,
            step_size_nan,
            step_size_infinite,
            step_size_below_resolution,
            step_size_too_long_to_compute,
            communication_point_mismatch,
            communication_point_within_tolerance,
            many_steps_without_drift,
            step_past_stop_time,
            bad_experiment_setup,
            no_setup_experiment,
            nonzero_start_time,
            terminate_twice,
            terminate_before_initialization_and_in_error,
            get_after_terminate,
            get_before_initialization,
            initialization_mode_twice,
            free_in_every_state,
            reinstantiate_after_free,
            invalid_status_kinds,
            category_with_printf_directives,
            state_of_another_instance,
            free_null_fmu_state,
            panic_in_every_entry_point,
            release_profile_unwinds);
    };
    (@each $subject:expr; $module:ident; $($name:ident),*) => {
        $(
            #[test]
            fn $name() {
                $crate::$module::$name($subject)
            }
        )*
    };
}
