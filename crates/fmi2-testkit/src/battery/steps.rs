//! The bad-input battery: step sizes and times.

use crate::Host;
use crate::api::{DISCARD, ERROR, OK};
use crate::conformance::Subject;

use super::{in_error_then_recovers, instance, logged, outputs, outputs_sane, still_steps};

fn bad_step(s: &Subject, h: f64, fragment: &str) {
    let host = Host::new();
    let f = instance(s, &host, "h");
    f.initialize();
    assert_eq!(f.do_step(0.0, 0.01), OK);
    host.take();
    assert_eq!(f.do_step(0.01, h), ERROR, "h = {h:e}");
    assert!(
        logged(&host, &["fmi2DoStep", "communicationStepSize", fragment]),
        "{}",
        host.dump()
    );
    in_error_then_recovers(&f, &host);
}

/// h = 0.
pub fn step_size_zero(s: Subject) {
    bad_step(&s, 0.0, "must be finite and > 0");
}
/// h = -1.
pub fn step_size_negative(s: Subject) {
    bad_step(&s, -1.0, "must be finite and > 0");
}
/// h = NaN.
pub fn step_size_nan(s: Subject) {
    bad_step(&s, f64::NAN, "must be finite and > 0");
}
/// h = +Inf.
pub fn step_size_infinite(s: Subject) {
    bad_step(&s, f64::INFINITY, "must be finite and > 0");
}
/// h = 1e-300: below the 1 ns resolution of the step grid.
pub fn step_size_below_resolution(s: Subject) {
    bad_step(&s, 1e-300, "below the 1 ns");
}

/// h = 1e300: too long to compute: discarded, the state kept, the
/// instance in StepFailed (Terminate or Reset, or restore a saved state).
pub fn step_size_too_long_to_compute(s: Subject) {
    let host = Host::new();
    let f = instance(&s, &host, "long");
    f.initialize();
    assert_eq!(f.do_step(0.0, 0.01), OK);
    let kept = outputs_sane(&f, &s, "before");
    let (_, mut saved) = f.get_state();
    assert_eq!(f.do_step(0.01, 1e300), DISCARD);
    assert!(
        host.has(
            DISCARD,
            &["fmi2DoStep", "discarded", "state kept at t = 0.01"]
        ),
        "{}",
        host.dump()
    );
    assert_eq!(f.get_real(&outputs(&s)), (OK, kept));
    assert_eq!(f.last_successful_time(), (OK, 0.01));
    assert_eq!(f.terminated(), (OK, 1));
    assert_eq!(f.set_state(saved), OK, "restoring leaves StepFailed");
    still_steps(&f, &host, 0.01);
    assert_eq!(f.free_state(&mut saved), OK);
}

/// A communication point that is not the instance's time, and a NaN one.
pub fn communication_point_mismatch(s: Subject) {
    let host = Host::new();
    let f = instance(&s, &host, "tc");
    f.initialize();
    assert_eq!(f.do_step(0.0, 0.01), OK);
    assert_eq!(f.do_step(0.02, 0.01), ERROR);
    assert!(logged(
        &host,
        &[
            "fmi2DoStep",
            "expected currentCommunicationPoint = 0.01",
            "but was 0.02"
        ]
    ));
    in_error_then_recovers(&f, &host);
    assert_eq!(
        f.do_step(0.01, 0.01),
        OK,
        "the time after the recovery step"
    );
    assert_eq!(f.do_step(f64::NAN, 0.01), ERROR);
    assert!(
        logged(&host, &["fmi2DoStep", "currentCommunicationPoint = NaN"]),
        "{}",
        host.dump()
    );
}

/// A communication point off by less than the tolerance (1e-9 relative) is
/// the same point: masters that accumulate `t += h` are not refused.
pub fn communication_point_within_tolerance(s: Subject) {
    let host = Host::new();
    let f = instance(&s, &host, "tol");
    f.initialize();
    let mut t = 0.0;
    for k in 0..1000 {
        assert_eq!(f.do_step(t, 0.01), OK, "step {k}");
        t += 0.01;
    }
    assert_eq!(f.do_step(10.0 + 5e-9, 0.01), OK, "{}", host.dump());
}

/// 100,000 steps with tc = k h computed by multiplication: no drift error.
pub fn many_steps_without_drift(s: Subject) {
    let host = Host::new();
    let f = instance(&s, &host, "drift");
    f.initialize();
    let h = 0.001;
    for k in 0..100_000u32 {
        let r = f.do_step(f64::from(k) * h, h);
        assert_eq!(r, OK, "step {k}: {}", host.dump());
    }
}

/// Stepping past a defined stop time is an error; reaching it exactly is not.
pub fn step_past_stop_time(s: Subject) {
    let host = Host::new();
    let f = instance(&s, &host, "stop");
    assert_eq!(f.setup(0.0, Some(0.03)), OK);
    assert_eq!(f.enter_init(), OK);
    assert_eq!(f.exit_init(), OK);
    for k in 0..3 {
        assert_eq!(f.do_step(f64::from(k) * 0.01, 0.01), OK, "step {k}");
    }
    assert_eq!(f.do_step(0.03, 0.01), ERROR);
    assert!(
        logged(&host, &["fmi2DoStep", "after stopTime = 0.03"]),
        "{}",
        host.dump()
    );
    in_error_then_recovers(&f, &host);
}

/// Bad experiments: NaN start, stop before start, NaN stop; a NaN or
/// negative tolerance is ignored (fixed-step models).
pub fn bad_experiment_setup(s: Subject) {
    let host = Host::new();
    let a = s.api;
    let f = instance(&s, &host, "setup");
    assert_eq!(f.setup(f64::NAN, None), ERROR);
    assert!(logged(&host, &["fmi2SetupExperiment", "startTime = NaN"]));
    assert_eq!(f.reset(), OK);
    assert_eq!(f.setup(1.0, Some(0.5)), ERROR);
    assert!(logged(
        &host,
        &["fmi2SetupExperiment", "stopTime = 0.5", "startTime = 1"]
    ));
    assert_eq!(f.reset(), OK);
    assert_eq!(f.setup(0.0, Some(f64::NAN)), ERROR);
    assert_eq!(f.reset(), OK);
    // SAFETY: live instance.
    let r = unsafe { a.setup_experiment.expect("fn")(f.c, 1, f64::NAN, 0.0, 0, 0.0) };
    assert_eq!(r, OK);
    // SAFETY: live instance.
    let r = unsafe { a.setup_experiment.expect("fn")(f.c, 1, -1.0, 0.0, 0, 0.0) };
    assert_eq!(r, OK);
    assert_eq!(f.enter_init(), OK);
    assert_eq!(f.exit_init(), OK);
    still_steps(&f, &host, 0.0);
}

/// Without `fmi2SetupExperiment` the experiment starts at 0 with no stop.
pub fn no_setup_experiment(s: Subject) {
    let host = Host::new();
    let f = instance(&s, &host, "nosetup");
    assert_eq!(f.enter_init(), OK);
    assert_eq!(f.exit_init(), OK);
    still_steps(&f, &host, 0.0);
}

/// A non-zero start time: the first communication point is startTime.
pub fn nonzero_start_time(s: Subject) {
    let host = Host::new();
    let f = instance(&s, &host, "start");
    assert_eq!(f.setup(100.0, None), OK);
    assert_eq!(f.enter_init(), OK);
    assert_eq!(f.exit_init(), OK);
    assert_eq!(f.do_step(0.0, 0.01), ERROR);
    assert!(
        logged(&host, &["expected currentCommunicationPoint = 100"]),
        "{}",
        host.dump()
    );
    assert_eq!(f.reset(), OK);
    assert_eq!(f.setup(100.0, None), OK);
    assert_eq!(f.enter_init(), OK);
    assert_eq!(f.exit_init(), OK);
    still_steps(&f, &host, 100.0);
}
