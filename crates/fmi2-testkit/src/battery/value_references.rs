//! The bad-input battery: value references.

use std::ptr::null;

use model_description::{BaseType, Causality, VarType, Variable, value_reference};

use crate::Host;
use crate::api::{ERROR, OK};
use crate::conformance::Subject;

use super::{in_error_then_recovers, instance, logged, still_steps, variables_of};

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
