//! The bad-input battery: fmi2Instantiate.

use crate::api::{ERROR, Instance, OK, WARNING};
use crate::conformance::Subject;
use crate::{Host, sys};

use super::{CS, instance, logged, still_steps};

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
