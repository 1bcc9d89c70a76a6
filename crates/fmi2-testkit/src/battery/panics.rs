//! The bad-input battery: panics.

use crate::Host;
use crate::api::{ERROR, OK};
use crate::conformance::Subject;
use crate::state_machine::probe_state;

use super::{in_error_then_recovers, instance, logged, outputs};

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
