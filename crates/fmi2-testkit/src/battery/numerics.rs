//! The bad-input battery: numerics on every input and parameter.

use model_description::{BaseType, Causality};

use crate::Host;
use crate::api::{DISCARD, ERROR, OK, WARNING};
use crate::conformance::Subject;

use super::{in_error_then_recovers, instance, logged, outputs, outputs_sane, variables_of};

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
