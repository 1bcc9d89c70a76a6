//! The bad-input battery: pointers and lengths.

use std::ptr::{null, null_mut};

use crate::api::{ERROR, OK};
use crate::conformance::Subject;
use crate::{Host, sys};

use super::{in_error_then_recovers, instance, logged, still_steps};

/// Every function with a NULL component returns fmi2Error (and
/// `fmi2FreeInstance(NULL)` does nothing).
pub fn null_component_every_function(s: Subject) {
    let a = s.api;
    let c: sys::fmi2Component = null_mut();
    let mut st: sys::fmi2FMUstate = null_mut();
    let mut size = 0usize;
    let mut status = 0u32;
    let mut real = 0.0;
    let mut int = 0;
    let mut text: sys::fmi2String = null();
    // SAFETY: every function must check `c` before touching anything.
    let statuses = unsafe {
        [
            a.set_debug_logging.expect("fn")(c, 1, 0, null()),
            a.setup_experiment.expect("fn")(c, 0, 0.0, 0.0, 0, 0.0),
            a.enter_initialization_mode.expect("fn")(c),
            a.exit_initialization_mode.expect("fn")(c),
            a.terminate.expect("fn")(c),
            a.reset.expect("fn")(c),
            a.get_real.expect("fn")(c, null(), 0, null_mut()),
            a.get_integer.expect("fn")(c, null(), 0, null_mut()),
            a.get_boolean.expect("fn")(c, null(), 0, null_mut()),
            a.get_string.expect("fn")(c, null(), 0, null_mut()),
            a.set_real.expect("fn")(c, null(), 0, null()),
            a.set_integer.expect("fn")(c, null(), 0, null()),
            a.set_boolean.expect("fn")(c, null(), 0, null()),
            a.set_string.expect("fn")(c, null(), 0, null()),
            a.get_fmu_state.expect("fn")(c, &mut st),
            a.set_fmu_state.expect("fn")(c, st),
            a.free_fmu_state.expect("fn")(c, &mut st),
            a.serialized_fmu_state_size.expect("fn")(c, st, &mut size),
            a.serialize_fmu_state.expect("fn")(c, st, null_mut(), 0),
            a.deserialize_fmu_state.expect("fn")(c, null(), 0, &mut st),
            a.get_directional_derivative.expect("fn")(c, null(), 0, null(), 0, null(), null_mut()),
            a.set_real_input_derivatives.expect("fn")(c, null(), 0, null(), null()),
            a.get_real_output_derivatives.expect("fn")(c, null(), 0, null(), null_mut()),
            a.do_step.expect("fn")(c, 0.0, 0.01, 1),
            a.cancel_step.expect("fn")(c),
            a.get_status.expect("fn")(c, 0, &mut status),
            a.get_real_status.expect("fn")(c, 2, &mut real),
            a.get_integer_status.expect("fn")(c, 0, &mut int),
            a.get_boolean_status.expect("fn")(c, 3, &mut int),
            a.get_string_status.expect("fn")(c, 1, &mut text),
        ]
    };
    assert!(statuses.iter().all(|&r| r == ERROR), "{statuses:?}");
    assert!(st.is_null() && text.is_null());
    // SAFETY: NULL is a no-op.
    unsafe { a.free_instance.expect("fn")(c) };
}

/// A component pointer to foreign (zeroed) memory is recognised by its
/// missing magic and refused.
pub fn foreign_component_pointer(s: Subject) {
    let mut foreign = vec![0u64; 4096];
    let c = foreign.as_mut_ptr().cast::<std::ffi::c_void>();
    // SAFETY: readable memory of the FMU instance's size and more.
    unsafe {
        assert_eq!(s.api.do_step.expect("fn")(c, 0.0, 0.01, 1), ERROR);
        assert_eq!(s.api.reset.expect("fn")(c), ERROR);
        assert_eq!(s.api.terminate.expect("fn")(c), ERROR);
    }
    assert!(foreign.iter().all(|&w| w == 0), "nothing written");
}

/// A NULL value array with n > 0: fmi2Error naming the array.
pub fn null_value_array_with_n(s: Subject) {
    let host = Host::new();
    let f = instance(&s, &host, "nullv");
    f.initialize();
    let vr = [s.output];
    // SAFETY: the FMU must refuse the NULL array before writing.
    let r = unsafe { s.api.get_real.expect("fn")(f.c, vr.as_ptr(), 1, null_mut()) };
    assert_eq!(r, ERROR);
    assert!(
        logged(&host, &["fmi2GetReal", "value is NULL but its length is 1"]),
        "{}",
        host.dump()
    );
    in_error_then_recovers(&f, &host);
}

/// A NULL vr array with n > 0 in a Set: fmi2Error, nothing stored.
pub fn null_vr_array_with_n(s: Subject) {
    let host = Host::new();
    let f = instance(&s, &host, "nullvr");
    f.initialize();
    let v = [1.0];
    // SAFETY: the FMU must refuse the NULL array before reading.
    let r = unsafe { s.api.set_real.expect("fn")(f.c, null(), 1, v.as_ptr()) };
    assert_eq!(r, ERROR);
    assert!(
        logged(&host, &["fmi2SetReal", "vr is NULL but its length is 1"]),
        "{}",
        host.dump()
    );
    in_error_then_recovers(&f, &host);
}

/// n = 0 with NULL arrays is a legal empty call for every Get and Set.
pub fn zero_length_with_null_arrays(s: Subject) {
    let host = Host::new();
    let f = instance(&s, &host, "empty");
    f.initialize();
    let a = s.api;
    // SAFETY: n = 0: nothing may be read or written.
    let statuses = unsafe {
        [
            a.get_real.expect("fn")(f.c, null(), 0, null_mut()),
            a.get_integer.expect("fn")(f.c, null(), 0, null_mut()),
            a.get_boolean.expect("fn")(f.c, null(), 0, null_mut()),
            a.get_string.expect("fn")(f.c, null(), 0, null_mut()),
            a.set_real.expect("fn")(f.c, null(), 0, null()),
            a.set_integer.expect("fn")(f.c, null(), 0, null()),
            a.set_boolean.expect("fn")(f.c, null(), 0, null()),
            a.set_string.expect("fn")(f.c, null(), 0, null()),
        ]
    };
    assert_eq!(statuses, [OK; 8]);
    still_steps(&f, &host, 0.0);
}

/// n = SIZE_MAX (a C caller's negative length) is refused before any slice
/// is built.
pub fn huge_length(s: Subject) {
    let host = Host::new();
    let f = instance(&s, &host, "huge");
    f.initialize();
    let vr = [s.output];
    let mut v = [0.0];
    // SAFETY: the FMU must refuse the length before reading past 1 element.
    let r = unsafe { s.api.get_real.expect("fn")(f.c, vr.as_ptr(), usize::MAX, v.as_mut_ptr()) };
    assert_eq!(r, ERROR);
    assert!(
        logged(&host, &["fmi2GetReal", "too large"]),
        "{}",
        host.dump()
    );
    in_error_then_recovers(&f, &host);
}

/// NULL out pointers of the status queries are refused, not written.
pub fn null_status_out_pointers(s: Subject) {
    let host = Host::new();
    let a = s.api;
    let f = instance(&s, &host, "nullstatus");
    let calls: [(&str, &dyn Fn() -> u32); 4] = [
        // SAFETY (all four): NULL out pointers must be refused, not written.
        ("fmi2GetStatus", &|| unsafe {
            a.get_status.expect("fn")(f.c, 0, null_mut())
        }),
        ("fmi2GetRealStatus", &|| unsafe {
            a.get_real_status.expect("fn")(f.c, 2, null_mut())
        }),
        ("fmi2GetBooleanStatus", &|| unsafe {
            a.get_boolean_status.expect("fn")(f.c, 3, null_mut())
        }),
        ("fmi2GetStringStatus", &|| unsafe {
            a.get_string_status.expect("fn")(f.c, 1, null_mut())
        }),
    ];
    for (function, call) in calls {
        f.initialize();
        host.take();
        assert_eq!(call(), ERROR, "{function}(.., NULL)");
        assert!(
            logged(&host, &[function, "NULL"]),
            "{function}: {}",
            host.dump()
        );
        assert_eq!(f.reset(), OK, "fmi2Reset after {function}(.., NULL)");
    }
}

/// `fmi2GetFMUstate(c, NULL)` and `fmi2SerializedFMUstateSize(.., NULL)`.
pub fn null_fmu_state_out_pointers(s: Subject) {
    let host = Host::new();
    let a = s.api;
    let f = instance(&s, &host, "nullstate");
    f.initialize();
    // SAFETY: NULL out pointers must be refused.
    let r = unsafe { a.get_fmu_state.expect("fn")(f.c, null_mut()) };
    assert_eq!(r, ERROR);
    assert!(
        logged(&host, &["fmi2GetFMUstate", "NULL"]),
        "{}",
        host.dump()
    );
    assert_eq!(f.reset(), OK);
    f.initialize();
    let (_, mut st) = f.get_state();
    // SAFETY: as above.
    let r = unsafe { a.serialized_fmu_state_size.expect("fn")(f.c, st, null_mut()) };
    assert_eq!(r, ERROR);
    assert_eq!(f.free_state(&mut st), OK);
}

/// Serialising into a NULL or too small buffer, deserialising from NULL.
pub fn bad_serialization_buffers(s: Subject) {
    let host = Host::new();
    let a = s.api;
    let f = instance(&s, &host, "buffers");
    f.initialize();
    let (_, mut st) = f.get_state();
    let (_, blob) = f.serialize(st);
    let mut small = vec![0u8; blob.len() - 1];
    // SAFETY: the FMU must check buffer and size.
    unsafe {
        assert_eq!(
            a.serialize_fmu_state.expect("fn")(f.c, st, null_mut(), blob.len()),
            ERROR
        );
        assert_eq!(
            a.serialize_fmu_state.expect("fn")(f.c, st, small.as_mut_ptr().cast(), small.len()),
            ERROR
        );
        let mut out: sys::fmi2FMUstate = null_mut();
        assert_eq!(
            a.deserialize_fmu_state.expect("fn")(f.c, null(), 64, &mut out),
            ERROR
        );
        assert!(out.is_null());
    }
    assert!(
        small.iter().all(|&b| b == 0),
        "nothing written to a short buffer"
    );
    assert!(logged(&host, &["fmi2SerializeFMUstate"]), "{}", host.dump());
    assert_eq!(f.free_state(&mut st), OK);
}

/// `fmi2SetDebugLogging` with n > 0 and a NULL array, a NULL entry, a
/// non-UTF-8 entry, an unknown category.
pub fn debug_logging_bad_categories(s: Subject) {
    let host = Host::new();
    let f = instance(&s, &host, "cats");
    let a = s.api;
    let null_entry: [*const std::ffi::c_char; 1] = [null()];
    let bad = b"log\xff\0";
    let bad_entry = [bad.as_ptr().cast::<std::ffi::c_char>()];
    // SAFETY: arrays of the given length (entries NULL or NUL-terminated).
    unsafe {
        assert_eq!(a.set_debug_logging.expect("fn")(f.c, 1, 2, null()), ERROR);
        assert_eq!(f.reset(), OK);
        assert_eq!(
            a.set_debug_logging.expect("fn")(f.c, 1, 1, null_entry.as_ptr()),
            ERROR
        );
        assert!(
            logged(&host, &["fmi2SetDebugLogging", "categories[0] is NULL"]),
            "{}",
            host.dump()
        );
        assert_eq!(f.reset(), OK);
        assert_eq!(
            a.set_debug_logging.expect("fn")(f.c, 1, 1, bad_entry.as_ptr()),
            ERROR
        );
    }
    assert_eq!(f.reset(), OK);
    assert_eq!(f.set_debug_logging(true, &["logNothing"]), ERROR);
    assert!(
        logged(&host, &["fmi2SetDebugLogging", "logNothing"]),
        "{}",
        host.dump()
    );
    in_error_then_recovers(&f, &host);
}
