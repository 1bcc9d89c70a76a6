//! The bad-input battery: one function per case, each run as its own
//! `#[test]` for every FMU by [`crate::conformance_tests!`]. Each case
//! checks the status, the message (naming the function, the variable and
//! the value where there is one), and that the instance afterwards is
//! either still usable or in state Error as FMI 2.0 says, from which
//! `fmi2Reset` recovers.
//!
//! Cases that could kill a process (NULL and foreign pointers, huge
//! lengths, non-UTF-8 strings) are also run through fmpy in subprocesses
//! by `tests/test_bad_inputs.py`.

use std::ptr::{null, null_mut};

use model_description::{BaseType, Causality, VarType, Variable, value_reference};

use crate::api::{DISCARD, ERROR, Instance, OK, WARNING};
use crate::conformance::Subject;
use crate::state_machine::probe_state;
use crate::{Host, sys};

const CS: u32 = sys::fmi2Type_fmi2CoSimulation;

fn instance<'a>(s: &Subject<'a>, host: &'a Host, name: &str) -> Instance<'a> {
    Instance::new(s.api, host, name, s.guid)
}

/// Whether an error message with every fragment was logged.
fn logged(host: &Host, fragments: &[&str]) -> bool {
    host.has(ERROR, fragments)
}

/// The instance is in state Error, and `fmi2Reset` makes it usable again.
fn in_error_then_recovers(f: &Instance, host: &Host) {
    assert_eq!(probe_state(f, host), "Error");
    assert_eq!(f.reset(), OK);
    f.initialize();
    assert_eq!(f.do_step(0.0, 0.01), OK, "{}", host.dump());
}

/// The instance still works where it was: a normal step from `t`.
fn still_steps(f: &Instance, host: &Host, t: f64) {
    assert_eq!(f.do_step(t, 0.01), OK, "{}", host.dump());
}

/// `(value reference, variable)` of every variable of base type `ty` whose
/// causality is one of `causalities`.
pub fn variables_of<'a>(
    table: &'a [Variable],
    ty: BaseType,
    causalities: &[Causality],
) -> Vec<(u32, &'a Variable)> {
    table
        .iter()
        .enumerate()
        .filter(|(_, v)| v.ty.base() == ty && causalities.contains(&v.causality))
        .map(|(i, v)| (value_reference(table, i), v))
        .collect()
}

fn outputs(s: &Subject) -> Vec<u32> {
    variables_of(s.variables, BaseType::Real, &[Causality::Output])
        .into_iter()
        .map(|(vr, _)| vr)
        .collect()
}

/// Every Real output finite and within the subject's actuator bounds.
fn outputs_sane(f: &Instance, s: &Subject, context: &str) -> Vec<f64> {
    let vrs = outputs(s);
    let (r, values) = f.get_real(&vrs);
    assert_eq!(r, OK, "{context}");
    assert!(
        values.iter().all(|v| v.is_finite()),
        "{context}: {values:?}"
    );
    if let Some(bounds) = s.output_bounds {
        for (vr, lo, hi) in bounds(f) {
            let k = vrs.iter().position(|&v| v == vr).expect("bounded output");
            assert!(
                (lo..=hi).contains(&values[k]),
                "{context}: output {vr} = {} outside [{lo}, {hi}]",
                values[k]
            );
        }
    }
    values
}

// ---- fmi2Instantiate --------------------------------------------------------

fn refused(s: &Subject, name: Option<&str>, ty: u32, guid: Option<&str>, why: &[&str]) {
    let host = Host::new();
    let cb = host.callbacks();
    let made = Instance::instantiate_with(s.api, name, ty, guid, None, Some(&cb), true);
    assert!(made.is_none(), "instantiated although {why:?}");
    assert!(logged(&host, why), "{}", host.dump());
    assert!(
        host.messages()
            .iter()
            .all(|m| m.text.starts_with("fmi2Instantiate"))
    );
}

/// A GUID that is not the FMU's: NULL, naming both GUIDs.
pub fn instantiate_wrong_guid(s: Subject) {
    let zero = "{00000000-0000-0000-0000-000000000000}";
    refused(&s, Some("g"), CS, Some(zero), &["fmuGUID", zero, s.guid]);
}

/// A NULL GUID.
pub fn instantiate_null_guid(s: Subject) {
    refused(&s, Some("g"), CS, None, &["fmuGUID is NULL"]);
}

/// The right GUID in upper case is still another GUID (compared exactly).
pub fn instantiate_guid_in_other_case(s: Subject) {
    let upper = s.guid.to_uppercase();
    if upper != s.guid {
        refused(&s, Some("g"), CS, Some(&upper), &["fmuGUID", &upper]);
    }
}

/// Model Exchange requested from a Co-Simulation-only FMU.
pub fn instantiate_model_exchange(s: Subject) {
    let me = sys::fmi2Type_fmi2ModelExchange;
    refused(
        &s,
        Some("me"),
        me,
        Some(s.guid),
        &["fmuType = 0", "fmi2CoSimulation"],
    );
}

/// An fmuType that is no fmi2Type (7, and -1 as the C int arrives).
pub fn instantiate_invalid_fmu_type(s: Subject) {
    refused(&s, Some("t"), 7, Some(s.guid), &["fmuType = 7"]);
    refused(&s, Some("t"), u32::MAX, Some(s.guid), &["fmuType = -1"]);
}

/// A NULL instance name.
pub fn instantiate_null_instance_name(s: Subject) {
    refused(&s, None, CS, Some(s.guid), &["instanceName"]);
}

/// A blank instance name.
pub fn instantiate_blank_instance_name(s: Subject) {
    refused(
        &s,
        Some(" \t"),
        CS,
        Some(s.guid),
        &["instanceName must be a non-empty string"],
    );
}

/// A NULL callback-functions pointer: NULL, nothing to log to, no crash.
pub fn instantiate_null_callbacks(s: Subject) {
    let made = Instance::instantiate_with(s.api, Some("n"), CS, Some(s.guid), None, None, true);
    assert!(made.is_none());
}

/// A non-UTF-8 GUID is refused with a message.
pub fn instantiate_non_utf8_guid(s: Subject) {
    let host = Host::new();
    let cb = host.callbacks();
    let made = Instance::instantiate_bytes(s.api, Some(b"g"), Some(b"{\xff\xfe}"), None, &cb);
    assert!(made.is_none());
    assert!(
        logged(&host, &["fmi2Instantiate", "fmuGUID"]),
        "{}",
        host.dump()
    );
}

/// A non-UTF-8 instance name works; messages carry it (lossily decoded by
/// the FMU, never as invalid UTF-8).
pub fn instance_name_non_utf8(s: Subject) {
    let host = Host::new();
    let cb = host.callbacks();
    let f =
        Instance::instantiate_bytes(s.api, Some(b"auv\xff"), Some(s.guid.as_bytes()), None, &cb)
            .expect("a non-UTF-8 name is still a name");
    f.initialize();
    assert_eq!(f.do_step(0.0, 0.01), OK);
    assert_eq!(f.do_step(5.0, 0.01), ERROR);
    let m = host
        .messages()
        .into_iter()
        .find(|m| m.status == ERROR)
        .expect("logged");
    assert!(m.instance.starts_with("auv"), "{}", m.instance);
}

/// An instance name with printf directives and `#` reaches the logger
/// literally (the FMU passes its own copy; `"%s"` as format).
pub fn instance_name_with_printf_directives(s: Subject) {
    let host = Host::new();
    let name = "a%s%n%d%%#r1#";
    let f = instance(&s, &host, name);
    f.initialize();
    assert_eq!(f.do_step(3.0, 0.01), ERROR);
    let m = host
        .messages()
        .into_iter()
        .find(|m| m.status == ERROR)
        .expect("logged");
    assert_eq!(m.instance, name);
}

fn uri_accepted(s: &Subject, uri: Option<&[u8]>, warns: bool) {
    let host = Host::new();
    let cb = host.callbacks();
    let f = Instance::instantiate_bytes(s.api, Some(b"uri"), Some(s.guid.as_bytes()), uri, &cb)
        .expect("the FMUs need no resources: every URI is accepted");
    assert_eq!(
        host.has(WARNING, &["fmi2Instantiate", "fmuResourceLocation"]),
        warns,
        "{}",
        host.dump()
    );
    f.initialize();
    still_steps(&f, &host, 0.0);
}

/// `fmuResourceLocation` NULL.
pub fn uri_null(s: Subject) {
    uri_accepted(&s, None, false);
}
/// `fmuResourceLocation` empty.
pub fn uri_empty(s: Subject) {
    uri_accepted(&s, Some(b""), false);
}
/// `file:///path`.
pub fn uri_file_triple_slash(s: Subject) {
    uri_accepted(&s, Some(b"file:///tmp/fmu/resources"), false);
}
/// `file:/path/` (one slash, trailing slash).
pub fn uri_file_single_slash(s: Subject) {
    uri_accepted(&s, Some(b"file:/tmp/fmu/resources/"), false);
}
/// `file://localhost/path`.
pub fn uri_file_localhost(s: Subject) {
    uri_accepted(&s, Some(b"file://localhost/tmp/fmu/resources"), false);
}
/// Percent-encoded space, `%`, `+`, `@` and braces.
pub fn uri_percent_encoded(s: Subject) {
    uri_accepted(
        &s,
        Some(b"file:///tmp/a%20b%25c%2Bd%40e/%7Bguid%7D/resources"),
        false,
    );
}
/// Another scheme: a warning naming the URI, the instance works.
pub fn uri_http(s: Subject) {
    uri_accepted(&s, Some(b"http://example.com/resources"), true);
}
/// A relative path, not a URI: a warning, the instance works.
pub fn uri_relative(s: Subject) {
    uri_accepted(&s, Some(b"resources/"), true);
}
/// A broken percent escape: a warning, the instance works.
pub fn uri_bad_percent_escape(s: Subject) {
    uri_accepted(&s, Some(b"file:///tmp/a%zzb/resources"), true);
}
/// A URI that is not UTF-8: a warning, the instance works.
pub fn uri_non_utf8(s: Subject) {
    uri_accepted(&s, Some(b"file:///tmp/\xff\xfe/resources"), true);
}

// ---- pointers and lengths ----------------------------------------------------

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

// ---- value references ---------------------------------------------------------

/// Unknown Real value references in Get and Set name the reference.
pub fn unknown_real_value_reference(s: Subject) {
    let host = Host::new();
    let f = instance(&s, &host, "vr");
    f.initialize();
    assert_eq!(f.set_real(&[4_000_000_000], &[1.0]), ERROR);
    assert!(logged(
        &host,
        &["fmi2SetReal", "unknown Real value reference 4000000000"]
    ));
    in_error_then_recovers(&f, &host);
}

/// Unknown Integer and Boolean value references.
pub fn unknown_integer_and_boolean_value_references(s: Subject) {
    let host = Host::new();
    let f = instance(&s, &host, "vrib");
    f.initialize();
    assert_eq!(f.get_integer(&[77_777]).0, ERROR);
    assert!(logged(
        &host,
        &["fmi2GetInteger", "unknown Integer value reference 77777"]
    ));
    in_error_then_recovers(&f, &host);
    assert_eq!(f.set_boolean(&[77_777], &[1]), ERROR);
    assert!(logged(
        &host,
        &["fmi2SetBoolean", "unknown Boolean value reference 77777"]
    ));
    in_error_then_recovers(&f, &host);
}

/// String variables through the API, like the other types: the start
/// values of the table read back; a parameter set before initialisation
/// reads back; a NULL value, a value reference listed twice, an unknown
/// one and a fixed parameter after initialisation are refused with a
/// message and leave the values as they were.
pub fn string_value_references(s: Subject) {
    let strings: Vec<(u32, &Variable)> = s
        .variables
        .iter()
        .enumerate()
        .filter(|(_, v)| v.ty.base() == BaseType::String)
        .map(|(i, v)| (value_reference(s.variables, i), v))
        .collect();
    let starts: Vec<Option<String>> = strings
        .iter()
        .map(|(_, v)| match v.ty {
            VarType::String { start } => Some(start.unwrap_or("").to_owned()),
            _ => None,
        })
        .collect();
    let vrs: Vec<u32> = strings.iter().map(|(vr, _)| *vr).collect();
    let unknown = [vrs.len() as u32 + 7];
    let host = Host::new();
    let f = instance(&s, &host, "str");
    let params: Vec<&(u32, &Variable)> = strings
        .iter()
        .filter(|(_, v)| v.causality == Causality::Parameter)
        .collect();
    // Instantiated: settable, not yet readable (FMI 2.0 state machine).
    for (vr, v) in &params {
        assert_eq!(f.set_string(&[*vr], &["battery-value"]), OK, "{}", v.name);
        assert_eq!(f.set_string(&[*vr, *vr], &["a", "b"]), ERROR);
        assert!(logged(&host, &["fmi2SetString", "more than once"]));
        assert_eq!(f.reset(), OK);
        let null_value = [null()];
        // SAFETY: arrays of length 1; the value is NULL on purpose.
        let status =
            unsafe { s.api.set_string.expect("fn")(f.c, [*vr].as_ptr(), 1, null_value.as_ptr()) };
        assert_eq!(status, ERROR);
        assert!(
            logged(&host, &["fmi2SetString", "value[0] is NULL"]),
            "{}",
            host.dump()
        );
        assert_eq!(f.reset(), OK);
    }
    // Initialization Mode: the starts (Reset restored them), then a value
    // set here reads back.
    assert_eq!(f.setup(0.0, None), OK);
    assert_eq!(f.enter_init(), OK);
    assert_eq!(
        f.get_string(&vrs),
        (OK, starts.clone()),
        "Reset restores the starts"
    );
    for (vr, _) in &params {
        assert_eq!(f.set_string(&[*vr], &["battery-value"]), OK);
        assert_eq!(
            f.get_string(&[*vr]).1,
            vec![Some("battery-value".to_owned())]
        );
    }
    assert_eq!(f.reset(), OK);
    f.initialize();
    for (vr, v) in &params {
        assert_eq!(f.set_string(&[*vr], &["late"]), ERROR, "{}", v.name);
        assert!(logged(&host, &["fmi2SetString", v.name, "fixed parameter"]));
        assert_eq!(f.reset(), OK);
        f.initialize();
    }
    assert_eq!(f.get_string(&vrs), (OK, starts));
    assert_eq!(f.get_string(&unknown).0, ERROR);
    assert!(logged(
        &host,
        &[
            "fmi2GetString",
            &format!("unknown String value reference {}", unknown[0])
        ]
    ));
    assert_eq!(f.reset(), OK);
    f.initialize();
    assert_eq!(f.set_string(&unknown, &["x"]), ERROR);
    assert!(logged(
        &host,
        &["fmi2SetString", "unknown String value reference"]
    ));
}

/// A Real's value reference used with the Integer API: the message says
/// which Real variable that reference is.
pub fn wrong_type_value_reference(s: Subject) {
    let host = Host::new();
    let f = instance(&s, &host, "wrongtype");
    f.initialize();
    let ints = variables_of(
        s.variables,
        BaseType::Integer,
        &[Causality::Output, Causality::Parameter],
    );
    let real_only = (0..)
        .find(|vr| ints.iter().all(|(v, _)| v != vr))
        .expect("some value reference");
    assert_eq!(f.get_integer(&[real_only]).0, ERROR);
    assert!(
        logged(&host, &["fmi2GetInteger", "that value reference is Real"]),
        "{}",
        host.dump()
    );
}

/// A value reference listed twice in a Set: refused, nothing stored.
pub fn duplicated_value_reference_in_set(s: Subject) {
    let host = Host::new();
    let f = instance(&s, &host, "dup");
    f.initialize();
    let (_, before) = f.get_real(&[s.input.0]);
    let vr = [s.input.0, s.input.0];
    assert_eq!(f.set_real(&vr, &[s.input.1, s.input.1 + 1.0]), ERROR);
    assert!(logged(&host, &["fmi2SetReal", "listed more than once"]));
    assert_eq!(f.get_real(&[s.input.0]), (OK, before), "nothing stored");
    in_error_then_recovers(&f, &host);
}

/// A value reference listed twice in a Get is harmless: both slots filled.
pub fn duplicated_value_reference_in_get(s: Subject) {
    let host = Host::new();
    let f = instance(&s, &host, "dupget");
    f.initialize();
    let (r, v) = f.get_real(&[s.output, s.output]);
    assert_eq!(r, OK);
    assert_eq!(v[0].to_bits(), v[1].to_bits());
    still_steps(&f, &host, 0.0);
}

/// A batch with one bad entry stores nothing, also not the good entries
/// before it.
pub fn set_batch_is_atomic(s: Subject) {
    let host = Host::new();
    let f = instance(&s, &host, "atomic");
    f.initialize();
    let vrs = [s.input.0, s.other_input.0];
    let (_, before) = f.get_real(&vrs);
    assert_eq!(
        f.set_real(
            &[s.input.0, s.other_input.0, 999_999],
            &[s.input.1, s.other_input.1, 0.0]
        ),
        ERROR
    );
    assert_eq!(f.get_real(&vrs), (OK, before));
}

/// Setting an output: refused naming the variable and its causality.
pub fn set_output(s: Subject) {
    let host = Host::new();
    let f = instance(&s, &host, "setout");
    f.initialize();
    assert_eq!(f.set_real(&[s.output], &[1.0]), ERROR);
    assert!(logged(
        &host,
        &["fmi2SetReal", "causality output", "cannot be set"]
    ));
    in_error_then_recovers(&f, &host);
}

/// A fixed parameter after initialisation: refused naming the state.
pub fn set_fixed_parameter_after_initialization(s: Subject) {
    let host = Host::new();
    let f = instance(&s, &host, "fixed");
    f.initialize();
    assert_eq!(
        f.set_real(&[s.fixed_parameter.0], &[s.fixed_parameter.1]),
        ERROR
    );
    assert!(logged(
        &host,
        &["fmi2SetReal", "fixed parameter", "StepComplete"]
    ));
    assert_eq!(f.reset(), OK);
    f.initialize();
    assert_eq!(f.terminate(), OK);
    assert_eq!(
        f.set_real(&[s.fixed_parameter.0], &[s.fixed_parameter.1]),
        ERROR
    );
    assert!(logged(
        &host,
        &["fmi2SetReal", "illegal call sequence", "Terminated"]
    ));
}

/// A fixed parameter in Initialization Mode is accepted and used.
pub fn set_fixed_parameter_in_initialization_mode(s: Subject) {
    let host = Host::new();
    let f = instance(&s, &host, "fixedinit");
    assert_eq!(f.setup(0.0, None), OK);
    assert_eq!(f.enter_init(), OK);
    assert_eq!(
        f.set_real(&[s.fixed_parameter.0], &[s.fixed_parameter.1]),
        OK
    );
    assert_eq!(
        f.get_real(&[s.fixed_parameter.0]),
        (OK, vec![s.fixed_parameter.1])
    );
    assert_eq!(f.exit_init(), OK);
    still_steps(&f, &host, 0.0);
}

/// Booleans arrive as C ints: 2 and -1 are true, read back as 1.
pub fn boolean_values_other_than_zero_and_one(s: Subject) {
    let booleans = variables_of(s.variables, BaseType::Boolean, &[Causality::Parameter]);
    let Some(&(vr, var)) = booleans.first() else {
        return;
    };
    let host = Host::new();
    for value in [2, -1] {
        let f = instance(&s, &host, "bool");
        assert_eq!(f.setup(0.0, None), OK);
        assert_eq!(f.enter_init(), OK);
        assert_eq!(f.set_boolean(&[vr], &[value]), OK, "{}", var.name);
        assert_eq!(f.get_boolean(&[vr]), (OK, vec![1]), "{}", var.name);
    }
}

/// Integer parameters outside their range are refused naming the range.
pub fn integer_parameter_out_of_range(s: Subject) {
    let ints = variables_of(s.variables, BaseType::Integer, &[Causality::Parameter]);
    let host = Host::new();
    for (vr, var) in ints {
        let VarType::Integer { min, max, .. } = var.ty else {
            continue;
        };
        for (bound, beyond) in [(min, i32::MIN), (max, i32::MAX)] {
            let f = instance(&s, &host, "int");
            match bound {
                Some(b) if b != beyond => {
                    assert_eq!(f.set_integer(&[vr], &[beyond]), ERROR, "{}", var.name);
                    assert!(logged(
                        &host,
                        &["fmi2SetInteger", var.name, &beyond.to_string(), "outside"]
                    ));
                }
                // No bound on that side: every value is legal.
                _ => assert_eq!(f.set_integer(&[vr], &[beyond]), OK, "{}", var.name),
            }
        }
    }
}

/// Real parameters below their minimum or above their maximum are refused
/// naming the bound.
pub fn real_parameter_out_of_range(s: Subject) {
    let host = Host::new();
    let mut checked = 0;
    for (vr, var) in variables_of(s.variables, BaseType::Real, &[Causality::Parameter]) {
        let model_description::VarType::Real { min, max, .. } = var.ty else {
            continue;
        };
        for (bound, value, word) in [
            (min, min.map(|m| m - 1.0 - m.abs()), "below its minimum"),
            (max, max.map(|m| m + 1.0 + m.abs()), "above its maximum"),
        ] {
            let (Some(_), Some(value)) = (bound, value) else {
                continue;
            };
            let f = instance(&s, &host, "range");
            assert_eq!(f.set_real(&[vr], &[value]), ERROR, "{} = {value}", var.name);
            assert!(
                logged(&host, &["fmi2SetReal", var.name, word]),
                "{}",
                host.dump()
            );
            checked += 1;
        }
    }
    assert!(checked > 0, "some parameter has a range");
}

// ---- numerics on every input and parameter -------------------------------------

/// Set `value` on every Real input and parameter in turn (parameters in
/// Instantiated, inputs in StepComplete), then initialise and step:
///
/// * non-finite: `fmi2Error` at the Set naming function, variable and
///   value, nothing stored, state Error, recovered by `fmi2Reset`;
/// * finite: accepted (bit for bit, `-0.0` keeps its sign) or refused at
///   the Set (range) or at `fmi2ExitInitializationMode` (an inconsistent
///   model) with a message naming the variable; a step either succeeds
///   with finite outputs within the actuator bounds, or is discarded with a
///   message and keeps the last outputs.
pub fn every_input_and_parameter(s: &Subject, value: f64) {
    let host = Host::new();
    let settable = variables_of(
        s.variables,
        BaseType::Real,
        &[Causality::Input, Causality::Parameter],
    );
    assert!(!settable.is_empty());
    for (vr, var) in settable {
        let context = format!("{} = {value:e}", var.name);
        let f = instance(s, &host, "value");
        let parameter = var.causality == Causality::Parameter;
        let before = if parameter {
            None
        } else {
            f.initialize();
            Some(outputs_sane(&f, s, &context))
        };
        host.take();
        let r = f.set_real(&[vr], &[value]);
        if !value.is_finite() {
            assert_eq!(r, ERROR, "{context}");
            assert!(
                logged(
                    &host,
                    &["fmi2SetReal", var.name, &value.to_string(), "not finite"]
                ),
                "{context}: {}",
                host.dump()
            );
            assert_ne!(
                f.get_real(&[vr]).1[0].to_bits(),
                value.to_bits(),
                "{context}: stored"
            );
            in_error_then_recovers(&f, &host);
            continue;
        }
        if r == ERROR {
            assert!(
                logged(&host, &["fmi2SetReal", var.name]),
                "{context}: {}",
                host.dump()
            );
            in_error_then_recovers(&f, &host);
            continue;
        }
        assert_eq!(r, OK, "{context}");
        if parameter {
            assert_eq!(f.setup(0.0, None), OK);
            assert_eq!(f.enter_init(), OK);
            let (status, got) = f.get_real(&[vr]);
            assert_eq!(
                status,
                OK,
                "{context}: fmi2GetReal of the parameter: {}",
                host.dump()
            );
            assert_eq!(
                got[0].to_bits(),
                value.to_bits(),
                "{context}: stored bit for bit"
            );
            let r = f.exit_init();
            if r != OK {
                assert_eq!(r, ERROR, "{context}");
                assert!(
                    logged(&host, &["fmi2ExitInitializationMode", var.name]),
                    "{context}: {}",
                    host.dump()
                );
                in_error_then_recovers(&f, &host);
                continue;
            }
        } else {
            let (_, got) = f.get_real(&[vr]);
            assert_eq!(
                got[0].to_bits(),
                value.to_bits(),
                "{context}: stored bit for bit"
            );
        }
        let mut last = before.unwrap_or_else(|| outputs_sane(&f, s, &context));
        let mut t = 0.0;
        for _ in 0..20 {
            match f.do_step(t, 0.01) {
                OK => {
                    last = outputs_sane(&f, s, &context);
                    t += 0.01;
                }
                // A recovery the user is told of (docs/robustness.md): the step is
                // complete, its outputs sane, the warning logged.
                WARNING => {
                    assert!(
                        host.has(WARNING, &["fmi2DoStep", "step from t"]),
                        "{context}"
                    );
                    last = outputs_sane(&f, s, &context);
                    t += 0.01;
                }
                DISCARD => {
                    assert!(host.has(DISCARD, &["fmi2DoStep", "discarded"]), "{context}");
                    assert_eq!(
                        f.get_real(&outputs(s)),
                        (OK, last.clone()),
                        "{context}: kept"
                    );
                    assert_eq!(f.last_successful_time(), (OK, t), "{context}");
                    break;
                }
                other => panic!("{context}: fmi2DoStep returned {other}: {}", host.dump()),
            }
        }
    }
}

/// NaN on every input and parameter.
pub fn nan_on_every_input_and_parameter(s: Subject) {
    every_input_and_parameter(&s, f64::NAN);
}
/// +Inf on every input and parameter.
pub fn positive_infinity_on_every_input_and_parameter(s: Subject) {
    every_input_and_parameter(&s, f64::INFINITY);
}
/// -Inf on every input and parameter.
pub fn negative_infinity_on_every_input_and_parameter(s: Subject) {
    every_input_and_parameter(&s, f64::NEG_INFINITY);
}
/// -0.0 on every input and parameter.
pub fn negative_zero_on_every_input_and_parameter(s: Subject) {
    every_input_and_parameter(&s, -0.0);
}
/// The smallest subnormal on every input and parameter.
pub fn subnormal_on_every_input_and_parameter(s: Subject) {
    every_input_and_parameter(&s, f64::from_bits(1));
}
/// 1e308 on every input and parameter.
pub fn huge_on_every_input_and_parameter(s: Subject) {
    every_input_and_parameter(&s, 1e308);
}
/// -1e308 on every input and parameter.
pub fn negative_huge_on_every_input_and_parameter(s: Subject) {
    every_input_and_parameter(&s, -1e308);
}

// ---- step sizes and times --------------------------------------------------------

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

// ---- life cycle ------------------------------------------------------------------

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

// ---- panics ------------------------------------------------------------------

/// A panic injected into every entry point that takes an instance (the
/// test-only `fault-injection` feature; instance named `panic@<function>`),
/// called in a state where it is legal: `fmi2Error` with a message naming
/// the function, the instance in state Error, and a second instance in the
/// same process stepping on undisturbed, bit for bit like an untouched run.
/// `fmi2CancelStep` has no legal reachable state (synchronous FMU), so its
/// body is never entered; `fmi2GetTypesPlatform` and `fmi2GetVersion`
/// return static strings and cannot panic.
pub fn panic_in_every_entry_point(s: Subject) {
    let host = Host::new();
    let reference = instance(&s, &host, "reference");
    let bystander = instance(&s, &host, "bystander");
    for f in [&reference, &bystander] {
        f.initialize();
    }
    let lifecycle = [
        "fmi2SetupExperiment",
        "fmi2EnterInitializationMode",
        "fmi2ExitInitializationMode",
        "fmi2DoStep",
        "fmi2Reset",
    ];
    let mut t = 0.0;
    let mut checked = 0;
    for (function, letters) in crate::table::LEGAL {
        if function == "fmi2CancelStep" {
            continue;
        }
        let f = instance(&s, &host, &format!("panic@{function}"));
        if function == "fmi2FreeInstance" {
            drop(f);
            checked += 1;
            continue;
        }
        // Reach the first state of C, N, I where the call is legal, on a
        // path that does not call the function itself.
        let letter = ['C', 'N', 'I']
            .into_iter()
            .find(|l| letters.contains(*l))
            .unwrap_or('C');
        if matches!(letter, 'N' | 'C') {
            assert_eq!(f.setup(0.0, None), OK);
            assert_eq!(f.enter_init(), OK);
        }
        if letter == 'C' {
            assert_eq!(f.exit_init(), OK);
        }
        host.take();
        let status = crate::state_machine::call(&f, &s, function, 0.0);
        assert_eq!(status, ERROR, "{function}: {}", host.dump());
        assert!(
            logged(
                &host,
                &[function, "internal error (panic)", "injected panic"]
            ),
            "{function}: {}",
            host.dump()
        );
        assert_eq!(probe_state(&f, &host), "Error", "{function}");
        if !lifecycle.contains(&function) {
            in_error_then_recovers(&f, &host);
        }
        for g in [&reference, &bystander] {
            assert_eq!(g.do_step(t, 0.01), OK, "{function}: {}", host.dump());
        }
        t += 0.01;
        let (_, a) = reference.get_real(&outputs(&s));
        let (_, b) = bystander.get_real(&outputs(&s));
        assert_eq!(
            a.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
            b.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
            "{function}: the bystander instance was disturbed"
        );
        checked += 1;
    }
    assert_eq!(checked, crate::table::LEGAL.len() - 1);
}

/// The release profile keeps `panic = "unwind"`: with `abort`, the guards'
/// `catch_unwind` would be dead code and any panic would kill the host.
pub fn release_profile_unwinds(_s: Subject) {
    let manifest = concat!(env!("CARGO_MANIFEST_DIR"), "/../../Cargo.toml");
    let text = std::fs::read_to_string(manifest).expect("workspace Cargo.toml");
    let mut section = String::new();
    let mut panic_setting = None;
    for line in text.lines().map(str::trim) {
        if line.starts_with('[') {
            section = line.to_owned();
        } else if section == "[profile.release]" && line.starts_with("panic") {
            panic_setting = line
                .split('=')
                .nth(1)
                .map(|v| v.trim().trim_matches('"').to_owned());
        }
    }
    assert_eq!(
        panic_setting.as_deref(),
        Some("unwind"),
        "[profile.release] panic = \"unwind\""
    );
    let caught = std::panic::catch_unwind(|| std::panic::panic_any("unwinds"));
    assert!(caught.is_err(), "this build unwinds");
}
