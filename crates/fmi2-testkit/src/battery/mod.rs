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
//!
//! The cases by what they abuse, one module each: `instantiate`,
//! `pointers` (and lengths), `value_references`, `numerics` (on every
//! input and parameter), `steps` (sizes and times), `life_cycle`,
//! `panics`; the helpers they share are here.

use model_description::{BaseType, Causality, Variable, value_reference};

use crate::api::{ERROR, Instance, OK};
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

mod instantiate;
mod life_cycle;
mod numerics;
mod panics;
mod pointers;
mod steps;
mod value_references;

pub use instantiate::*;
pub use life_cycle::*;
pub use numerics::*;
pub use panics::*;
pub use pointers::*;
pub use steps::*;
pub use value_references::*;
