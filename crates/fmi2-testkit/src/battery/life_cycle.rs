//! The bad-input battery: life cycle.

use std::ptr::null_mut;

use crate::api::{ERROR, OK};
use crate::conformance::Subject;
use crate::{Host, sys};

use super::{in_error_then_recovers, instance, logged, outputs, outputs_sane, still_steps};

/// `fmi2Terminate` twice: the second is an illegal call.
pub fn terminate_twice(s: Subject) {
    let host = Host::new();
    let f = instance(&s, &host, "term2");
    f.initialize();
    assert_eq!(f.terminate(), OK);
    assert_eq!(f.terminate(), ERROR);
    assert!(logged(
        &host,
        &["fmi2Terminate: illegal call sequence", "Terminated"]
    ));
    in_error_then_recovers(&f, &host);
}

/// `fmi2Terminate` before initialisation and in state Error.
pub fn terminate_before_initialization_and_in_error(s: Subject) {
    let host = Host::new();
    let f = instance(&s, &host, "term0");
    assert_eq!(f.terminate(), ERROR);
    assert!(logged(
        &host,
        &["fmi2Terminate: illegal call sequence", "Instantiated"]
    ));
    assert_eq!(f.terminate(), ERROR);
    assert!(logged(
        &host,
        &["fmi2Terminate: illegal call sequence", "state Error"]
    ));
    in_error_then_recovers(&f, &host);
}

/// Outputs stay readable after `fmi2Terminate` (and equal the last ones).
pub fn get_after_terminate(s: Subject) {
    let host = Host::new();
    let f = instance(&s, &host, "getterm");
    f.initialize();
    assert_eq!(f.do_step(0.0, 0.01), OK);
    let last = outputs_sane(&f, &s, "before");
    assert_eq!(f.terminate(), OK);
    assert_eq!(f.get_real(&outputs(&s)), (OK, last));
}

/// Get in Instantiated is illegal (values are not computed yet).
pub fn get_before_initialization(s: Subject) {
    let host = Host::new();
    let f = instance(&s, &host, "get0");
    assert_eq!(f.get_real(&[s.output]).0, ERROR);
    assert!(logged(
        &host,
        &["fmi2GetReal: illegal call sequence", "Instantiated"]
    ));
    in_error_then_recovers(&f, &host);
}

/// Enter or exit initialisation twice.
pub fn initialization_mode_twice(s: Subject) {
    let host = Host::new();
    let f = instance(&s, &host, "init2");
    assert_eq!(f.enter_init(), OK);
    assert_eq!(f.enter_init(), ERROR);
    assert!(logged(
        &host,
        &["fmi2EnterInitializationMode: illegal call sequence"]
    ));
    in_error_then_recovers(&f, &host);
    assert_eq!(f.exit_init(), ERROR);
    assert!(logged(
        &host,
        &[
            "fmi2ExitInitializationMode: illegal call sequence",
            "StepComplete"
        ]
    ));
}

/// `fmi2FreeInstance` in every reachable state, and nothing is logged by
/// or after it.
pub fn free_in_every_state(s: Subject) {
    let host = Host::new();
    for state in crate::table::REACHABLE {
        let (f, _) = crate::state_machine::drive(&s, &host, state);
        host.take();
        drop(f);
        for m in host.take() {
            assert!(
                m.status == sys::fmi2Status_fmi2OK
                    && m.category == "logEvents"
                    && m.text.starts_with("fmi2FreeInstance"),
                "fmi2FreeInstance in {state} logged only its event, got {m:?}"
            );
        }
    }
}

/// 2,000 instantiate / initialise / step / terminate / free cycles and a
/// fresh instance after them behaves like the first.
pub fn reinstantiate_after_free(s: Subject) {
    let host = Host::new();
    let first = {
        let f = instance(&s, &host, "cycle");
        f.initialize();
        f.do_step(0.0, 0.01);
        outputs_sane(&f, &s, "first")
    };
    for k in 0..2_000 {
        let f = instance(&s, &host, "cycle");
        f.initialize();
        assert_eq!(f.do_step(0.0, 0.01), OK, "cycle {k}");
        assert_eq!(f.terminate(), OK);
    }
    let f = instance(&s, &host, "cycle");
    f.initialize();
    f.do_step(0.0, 0.01);
    assert_eq!(outputs_sane(&f, &s, "last"), first);
}

/// Invalid status kinds are errors naming the kind.
pub fn invalid_status_kinds(s: Subject) {
    let host = Host::new();
    let a = s.api;
    let f = instance(&s, &host, "kinds");
    f.initialize();
    let mut status = 0u32;
    let mut real = 0.0;
    let mut boolean = 0;
    // SAFETY: valid out pointers.
    unsafe {
        assert_eq!(a.get_status.expect("fn")(f.c, 99, &mut status), ERROR);
        assert!(
            logged(&host, &["fmi2GetStatus", "status kind 99"]),
            "{}",
            host.dump()
        );
        assert_eq!(f.reset(), OK);
        f.initialize();
        assert_eq!(a.get_real_status.expect("fn")(f.c, 0, &mut real), ERROR);
        assert!(logged(&host, &["fmi2GetRealStatus", "status kind 0"]));
        assert_eq!(f.reset(), OK);
        f.initialize();
        assert_eq!(
            a.get_boolean_status.expect("fn")(f.c, u32::MAX, &mut boolean),
            ERROR
        );
        assert!(logged(&host, &["fmi2GetBooleanStatus", "status kind"]));
    }
}

/// A category name with printf directives and `#` is echoed safely in the
/// error message (`#` doubled, `%` literal).
pub fn category_with_printf_directives(s: Subject) {
    let host = Host::new();
    let f = instance(&s, &host, "fmt");
    assert_eq!(f.set_debug_logging(true, &["%s%n%x#r0#"]), ERROR);
    assert!(
        logged(&host, &["unknown log category '%s%n%x##r0##'"]),
        "{}",
        host.dump()
    );
}

/// A state handle of another instance of the same FMU restores into this
/// one (the handle is a value snapshot, not tied to an instance).
pub fn state_of_another_instance(s: Subject) {
    let host = Host::new();
    let a = instance(&s, &host, "a");
    let b = instance(&s, &host, "b");
    a.initialize();
    b.initialize();
    assert_eq!(a.do_step(0.0, 0.01), OK);
    let (_, mut st) = a.get_state();
    assert_eq!(b.set_state(st), OK, "{}", host.dump());
    assert_eq!(b.get_real(&outputs(&s)), a.get_real(&outputs(&s)));
    still_steps(&b, &host, 0.01);
    assert_eq!(a.free_state(&mut st), OK);
}

/// `fmi2FreeFMUstate` with NULL, and with a pointer to NULL.
pub fn free_null_fmu_state(s: Subject) {
    let host = Host::new();
    let f = instance(&s, &host, "freenull");
    f.initialize();
    let mut st: sys::fmi2FMUstate = null_mut();
    assert_eq!(f.free_state(&mut st), OK);
    // SAFETY: NULL pointer to a handle: nothing to free.
    assert_eq!(
        unsafe { s.api.free_fmu_state.expect("fn")(f.c, null_mut()) },
        OK
    );
    still_steps(&f, &host, 0.0);
}
