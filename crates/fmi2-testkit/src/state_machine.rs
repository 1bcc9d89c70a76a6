//! Every FMI function in every reachable state, through the exported C
//! functions, against the independent table of [`crate::table`]: legal calls
//! give their documented status and transition, illegal ones `fmi2Error`
//! with "illegal call sequence" naming the function and the state, after
//! which the instance is in state Error and `fmi2Reset` brings it back.

use std::ptr::{null, null_mut};

use crate::api::{DISCARD, ERROR, Instance, OK};
use crate::conformance::Subject;
use crate::table::{LEGAL, REACHABLE, is_legal, state_name};
use crate::{Host, sys};

/// A step too long to compute: `fmi2Discard`, which leads to StepFailed.
pub const DISCARDED_STEP: f64 = 1e300;

/// A fresh instance driven into the state `letter`, and the time its next
/// `fmi2DoStep` must start at.
pub fn drive<'a>(s: &Subject<'a>, host: &Host, letter: char) -> (Instance<'a>, f64) {
    let f = Instance::new(s.api, host, &format!("in-{letter}"), s.guid);
    let time = match letter {
        'I' => 0.0,
        'N' => {
            assert_eq!(f.setup(0.0, None), OK);
            assert_eq!(f.enter_init(), OK);
            0.0
        }
        'C' | 'T' | 'E' => {
            f.initialize();
            assert_eq!(f.do_step(0.0, 0.01), OK);
            if letter == 'T' {
                assert_eq!(f.terminate(), OK);
            }
            if letter == 'E' {
                assert_eq!(f.do_step(7.0, 0.01), ERROR, "a wrong communication point");
            }
            0.01
        }
        'F' => {
            f.initialize();
            assert_eq!(f.do_step(0.0, DISCARDED_STEP), DISCARD, "{}", host.dump());
            0.0
        }
        other => panic!("state {other} is not reachable"),
    };
    assert_eq!(state_of_probe_free(&f, host), state_name(letter));
    (f, time)
}

/// The state an instance is in, read from the FMU's own message for a call
/// that is illegal in every reachable state (`fmi2CancelStep`). The probe
/// itself moves the instance to Error.
pub fn probe_state(f: &Instance, host: &Host) -> String {
    host.take();
    // SAFETY: live instance.
    let r = unsafe { f.api.cancel_step.expect("exported")(f.c) };
    assert_eq!(r, ERROR, "fmi2CancelStep is never legal here");
    let text = host
        .take()
        .into_iter()
        .find(|m| m.status == ERROR)
        .map(|m| m.text)
        .unwrap_or_default();
    let prefix = "fmi2CancelStep: illegal call sequence: not allowed in state ";
    text.strip_prefix(prefix)
        .unwrap_or_else(|| panic!("unexpected probe message: {text}"))
        .to_owned()
}

/// As [`probe_state`], then restore the instance with a snapshot taken
/// before the probe (state functions are legal in every reachable state).
fn state_of_probe_free(f: &Instance, host: &Host) -> String {
    let (r, mut saved) = f.get_state();
    assert_eq!(r, OK);
    let state = probe_state(f, host);
    assert_eq!(f.set_state(saved), OK);
    assert_eq!(f.free_state(&mut saved), OK);
    host.take();
    state
}

/// Call `function` with valid arguments on an instance whose next step
/// starts at `time`.
pub fn call(f: &Instance, s: &Subject, function: &str, time: f64) -> u32 {
    let api = f.api;
    let c = f.c;
    let vr = [s.output];
    let input = [s.input.0];
    let mut real = [0.0];
    let mut int = [0];
    let mut status = 0u32;
    let order = [1];
    // SAFETY: a live instance, arrays of the lengths passed, valid out
    // pointers; functions that take no array get n = 0 and NULL.
    unsafe {
        match function {
            "fmi2SetDebugLogging" => f.set_debug_logging(true, &[]),
            "fmi2SetupExperiment" => f.setup(0.0, None),
            "fmi2EnterInitializationMode" => f.enter_init(),
            "fmi2ExitInitializationMode" => f.exit_init(),
            "fmi2Terminate" => f.terminate(),
            "fmi2Reset" => f.reset(),
            "fmi2GetReal" => f.get_real(&vr).0,
            "fmi2GetInteger" => api.get_integer.expect("fn")(c, null(), 0, null_mut()),
            "fmi2GetBoolean" => api.get_boolean.expect("fn")(c, null(), 0, null_mut()),
            "fmi2GetString" => api.get_string.expect("fn")(c, null(), 0, null_mut()),
            "fmi2SetReal" => f.set_real(&input, &[s.input.1]),
            "fmi2SetInteger" => api.set_integer.expect("fn")(c, null(), 0, null()),
            "fmi2SetBoolean" => api.set_boolean.expect("fn")(c, null(), 0, null()),
            "fmi2SetString" => api.set_string.expect("fn")(c, null(), 0, null()),
            "fmi2GetFMUstate" => {
                let (r, mut st) = f.get_state();
                f.free_state(&mut st);
                r
            }
            "fmi2SetFMUstate" => {
                let (_, mut st) = f.get_state();
                let r = f.set_state(st);
                f.free_state(&mut st);
                r
            }
            "fmi2FreeFMUstate" => {
                let (_, mut st) = f.get_state();
                f.free_state(&mut st)
            }
            "fmi2SerializedFMUstateSize" => {
                let (_, mut st) = f.get_state();
                let mut size = 0usize;
                let r = api.serialized_fmu_state_size.expect("fn")(c, st, &mut size);
                f.free_state(&mut st);
                r
            }
            "fmi2SerializeFMUstate" => {
                let (_, mut st) = f.get_state();
                let (r, _) = f.serialize(st);
                f.free_state(&mut st);
                r
            }
            "fmi2DeSerializeFMUstate" => {
                let (_, mut st) = f.get_state();
                let (_, blob) = f.serialize(st);
                f.free_state(&mut st);
                let (r, mut back) = f.deserialize(&blob);
                f.free_state(&mut back);
                r
            }
            "fmi2GetDirectionalDerivative" => api.get_directional_derivative.expect("fn")(
                c,
                vr.as_ptr(),
                1,
                input.as_ptr(),
                1,
                [1.0].as_ptr(),
                real.as_mut_ptr(),
            ),
            "fmi2SetRealInputDerivatives" => api.set_real_input_derivatives.expect("fn")(
                c,
                input.as_ptr(),
                1,
                order.as_ptr(),
                [0.0].as_ptr(),
            ),
            "fmi2GetRealOutputDerivatives" => api.get_real_output_derivatives.expect("fn")(
                c,
                vr.as_ptr(),
                1,
                order.as_ptr(),
                real.as_mut_ptr(),
            ),
            "fmi2DoStep" => f.do_step(time, 0.01),
            "fmi2CancelStep" => api.cancel_step.expect("fn")(c),
            "fmi2GetStatus" => {
                api.get_status.expect("fn")(c, sys::fmi2StatusKind_fmi2DoStepStatus, &mut status)
            }
            "fmi2GetRealStatus" => f.last_successful_time().0,
            "fmi2GetIntegerStatus" => api.get_integer_status.expect("fn")(
                c,
                sys::fmi2StatusKind_fmi2DoStepStatus,
                int.as_mut_ptr(),
            ),
            "fmi2GetBooleanStatus" => f.terminated().0,
            "fmi2GetStringStatus" => {
                let mut text: sys::fmi2String = null();
                api.get_string_status.expect("fn")(
                    c,
                    sys::fmi2StatusKind_fmi2PendingStatus,
                    &mut text,
                )
            }
            other => panic!("no call for {other}"),
        }
    }
}

/// The documented outcome of a legal call of `function` in state `before`:
/// its status, the state after it, and for an error a fragment of the
/// message. Unsupported optional features are legal calls that fail with a
/// reason (not "illegal call sequence").
pub fn legal_outcome(function: &str, before: char) -> (u32, char, Option<&'static str>) {
    match function {
        "fmi2SetupExperiment" | "fmi2Reset" => (OK, 'I', None),
        "fmi2EnterInitializationMode" => (OK, 'N', None),
        "fmi2ExitInitializationMode" | "fmi2DoStep" => (OK, 'C', None),
        "fmi2Terminate" => (OK, 'T', None),
        "fmi2GetDirectionalDerivative" => (ERROR, 'E', Some("providesDirectionalDerivative")),
        "fmi2SetRealInputDerivatives" => (ERROR, 'E', Some("canInterpolateInputs")),
        "fmi2GetRealOutputDerivatives" => (ERROR, 'E', Some("maxOutputDerivativeOrder")),
        "fmi2GetIntegerStatus" => (ERROR, 'E', Some("FMI 2.0 defines none")),
        // Nothing is pending in a synchronous FMU (checklist section B).
        "fmi2GetStatus" | "fmi2GetStringStatus" => (DISCARD, before, None),
        _ => (OK, before, None),
    }
}

/// One row of the exhaustive check: what happened for a function in a state.
#[derive(Debug)]
pub struct Outcome {
    /// The C function.
    pub function: &'static str,
    /// The state letter before the call.
    pub state: char,
    /// Whether the table says the call is legal.
    pub legal: bool,
    /// The returned status.
    pub status: u32,
}

/// Run every instance function (except `fmi2FreeInstance`, checked in every
/// state separately) in every reachable state, check each against the
/// table, and return the outcomes.
pub fn every_function_in_every_state(s: Subject) -> Vec<Outcome> {
    let host = Host::new();
    let mut outcomes = Vec::new();
    for (function, _) in LEGAL {
        for state in REACHABLE {
            if function == "fmi2FreeInstance" {
                let (f, _) = drive(&s, &host, state);
                drop(f);
                outcomes.push(Outcome {
                    function,
                    state,
                    legal: true,
                    status: OK,
                });
                continue;
            }
            let (f, time) = drive(&s, &host, state);
            host.take();
            let legal = is_legal(function, state);
            let status = call(&f, &s, function, time);
            let messages = host.take();
            let context = format!(
                "{function} in {}: status {status}, messages {messages:?}",
                state_name(state)
            );
            let (want_status, want_after, fragment) = if legal {
                legal_outcome(function, state)
            } else {
                (ERROR, 'E', None)
            };
            assert_eq!(status, want_status, "{context}");
            let errors: Vec<&str> = messages
                .iter()
                .filter(|m| m.status == ERROR)
                .map(|m| m.text.as_str())
                .collect();
            if legal {
                assert!(
                    errors.iter().all(|t| !t.contains("illegal call sequence")),
                    "{context}"
                );
                if let Some(fragment) = fragment {
                    assert!(
                        errors
                            .iter()
                            .any(|t| t.starts_with(function) && t.contains(fragment)),
                        "{context}"
                    );
                }
            } else {
                let want = format!(
                    "{function}: illegal call sequence: not allowed in state {}",
                    state_name(state)
                );
                assert!(errors.iter().any(|t| *t == want), "{context}");
            }
            assert_eq!(probe_state(&f, &host), state_name(want_after), "{context}");
            // Whatever happened, fmi2Reset brings the instance back to a
            // working Instantiated state.
            assert_eq!(f.reset(), OK, "{context}");
            f.initialize();
            assert_eq!(f.do_step(0.0, 0.01), OK, "{context}");
            outcomes.push(Outcome {
                function,
                state,
                legal,
                status,
            });
        }
    }
    assert!(
        host.messages().iter().all(|m| !m.text.contains("panic")),
        "{}",
        host.dump()
    );
    outcomes
}

/// The exhaustive check as a test body: 31 functions x 6 reachable states.
pub fn state_machine_exhaustive(s: Subject) {
    let outcomes = every_function_in_every_state(s);
    assert_eq!(outcomes.len(), 31 * REACHABLE.len());
    let legal = outcomes.iter().filter(|o| o.legal).count();
    let illegal = outcomes.len() - legal;
    // Counted by hand from checklist section C: a change of the table must
    // show up here.
    assert_eq!((legal, illegal), (119, 67));
}
