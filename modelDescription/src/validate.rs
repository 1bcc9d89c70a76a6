//! Build-time validation of a variable table against the FMI 2.0 rules
//! (§2.2.7 and the checks of `fmpy.validation`). `build.rs` fails the build
//! on any finding, so an illegal table never reaches an importer.

use std::collections::HashSet;

use crate::fmu::FmuInfo;
use crate::units;
use crate::variable::{Causality, Initial, VarType, Variability, Variable};

/// Whether `(causality, variability, initial)` is one of the combinations
/// allowed by FMI 2.0 §2.2.7 (`initial = None` means the attribute is absent).
pub fn legal_combination(c: Causality, v: Variability, i: Option<Initial>) -> bool {
    use Causality as C;
    use Initial as I;
    use Variability as V;
    match (c, v) {
        (C::Parameter, V::Fixed | V::Tunable) => matches!(i, None | Some(I::Exact)),
        (C::CalculatedParameter, V::Fixed | V::Tunable) => {
            matches!(i, None | Some(I::Calculated | I::Approx))
        }
        (C::Input, V::Discrete | V::Continuous) => i.is_none(),
        (C::Output | C::Local, V::Constant) => matches!(i, None | Some(I::Exact)),
        (C::Output | C::Local, V::Discrete | V::Continuous) => true,
        (C::Local, V::Fixed | V::Tunable) => matches!(i, None | Some(I::Calculated | I::Approx)),
        (C::Independent, V::Continuous) => i.is_none(),
        _ => false,
    }
}

fn is_c_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

fn has_control(s: &str) -> bool {
    s.chars().any(char::is_control)
}

fn check_variable(v: &Variable, findings: &mut Vec<String>) {
    let name = v.name;
    let mut fail = |msg: String| findings.push(format!("variable '{name}': {msg}"));
    if name.is_empty() || has_control(name) || name.trim() != name {
        fail("name must be a non-empty normalizedString".into());
    }
    if has_control(v.description) {
        fail("description contains control characters".into());
    }
    if !legal_combination(v.causality, v.variability, v.initial) {
        fail(format!(
            "illegal combination causality={} variability={} initial={:?}",
            v.causality.as_str(),
            v.variability.as_str(),
            v.initial.map(Initial::as_str)
        ));
    }
    if !matches!(v.ty, VarType::Real { .. }) && v.variability == Variability::Continuous {
        fail("only Real variables may be continuous".into());
    }
    let initial = v.effective_initial();
    let start_required = matches!(initial, Some(Initial::Exact | Initial::Approx))
        || matches!(v.causality, Causality::Input | Causality::Parameter)
        || v.variability == Variability::Constant;
    let start_forbidden =
        matches!(initial, Some(Initial::Calculated)) || v.causality == Causality::Independent;
    if start_required && !v.ty.has_start() {
        fail("a start value is required".into());
    }
    if start_forbidden && v.ty.has_start() {
        fail("a start value is not allowed here".into());
    }
    if v.causality == Causality::Independent && !matches!(v.ty, VarType::Real { .. }) {
        fail("the independent variable must be Real".into());
    }
    match v.ty {
        VarType::Real {
            start,
            unit,
            display_unit,
            min,
            max,
        } => {
            for (what, x) in [("start", start), ("min", min), ("max", max)] {
                if let Some(x) = x
                    && !x.is_finite()
                {
                    fail(format!("{what} must be finite, is {x}"));
                }
            }
            if let (Some(lo), Some(hi)) = (min, max)
                && lo > hi
            {
                fail(format!("min {lo} > max {hi}"));
            }
            if let Some(s) = start
                && (min.is_some_and(|lo| s < lo) || max.is_some_and(|hi| s > hi))
            {
                fail(format!("start {s} outside [min, max]"));
            }
            match (unit, display_unit) {
                (None, Some(_)) => fail("displayUnit requires a unit".into()),
                (Some(u), d) => match units::find(u) {
                    None => fail(format!("unit '{u}' is not in the unit catalog")),
                    Some(unit) => {
                        if let Some(d) = d
                            && !unit.display.iter().any(|x| x.name == d)
                        {
                            fail(format!("display unit '{d}' is not a DisplayUnit of '{u}'"));
                        }
                    }
                },
                (None, None) => {}
            }
        }
        VarType::Integer { start, min, max } => {
            if let (Some(lo), Some(hi)) = (min, max)
                && lo > hi
            {
                fail(format!("min {lo} > max {hi}"));
            }
            if let Some(s) = start
                && (min.is_some_and(|lo| s < lo) || max.is_some_and(|hi| s > hi))
            {
                fail(format!("start {s} outside [min, max]"));
            }
        }
        VarType::Boolean { .. } | VarType::String { .. } => {}
    }
}

/// Whether `v` belongs in `ModelStructure/InitialUnknowns` (§2.2.8).
pub fn is_initial_unknown(v: &Variable) -> bool {
    (v.causality == Causality::Output
        && matches!(
            v.effective_initial(),
            Some(Initial::Approx | Initial::Calculated)
        ))
        || v.causality == Causality::CalculatedParameter
}

/// Whether `v` is a "known" for initial unknowns: an input, an exact
/// parameter or the independent variable.
fn is_initial_known(v: &Variable) -> bool {
    matches!(v.causality, Causality::Input | Causality::Independent)
        || (v.causality == Causality::Parameter && v.effective_initial() == Some(Initial::Exact))
}

/// All findings for `info`; empty means the table is legal.
pub fn validate(info: &FmuInfo) -> Vec<String> {
    let mut findings = Vec::new();
    if !is_c_identifier(info.model_identifier) {
        findings.push(format!(
            "modelIdentifier '{}' is not a C identifier",
            info.model_identifier
        ));
    }
    if info.variables.is_empty() {
        findings.push("ModelVariables needs at least one variable".into());
    }
    if info.capabilities.serialize_state && !info.capabilities.get_set_state {
        findings.push("canSerializeFMUstate requires canGetAndSetFMUstate".into());
    }
    let d = info.default_experiment;
    if ![d.start_time, d.stop_time, d.tolerance, d.step_size]
        .iter()
        .all(|x| x.is_finite())
        || d.stop_time < d.start_time
        || d.step_size <= 0.0
        || d.tolerance <= 0.0
    {
        findings.push("DefaultExperiment must be finite with stop >= start, step > 0".into());
    }
    let mut names = HashSet::new();
    for v in info.variables {
        if !names.insert(v.name) {
            findings.push(format!("variable name '{}' is not unique", v.name));
        }
        check_variable(v, &mut findings);
    }
    let independents = info
        .variables
        .iter()
        .filter(|v| v.causality == Causality::Independent)
        .count();
    if independents > 1 {
        findings.push("at most one independent variable is allowed".into());
    }
    let lookup = |n: &str| info.variables.iter().find(|v| v.name == n);
    for v in info.variables {
        if v.causality != Causality::Output && !v.depends_on.is_empty() {
            findings.push(format!("'{}': only outputs have dependencies", v.name));
        }
        for dep in v.depends_on {
            match lookup(dep) {
                Some(k) if matches!(k.causality, Causality::Input | Causality::Independent) => {}
                Some(_) => findings.push(format!(
                    "'{}': output dependency '{dep}' is not an input",
                    v.name
                )),
                None => findings.push(format!("'{}': unknown dependency '{dep}'", v.name)),
            }
        }
        if !is_initial_unknown(v) && (!v.initial_depends_on.is_empty() || v.initial_depends_on_all)
        {
            findings.push(format!(
                "'{}': initial dependencies given but it is not an initial unknown",
                v.name
            ));
        }
        for dep in v.initial_depends_on {
            match lookup(dep) {
                Some(k) if is_initial_known(k) => {}
                Some(_) => findings.push(format!(
                    "'{}': initial dependency '{dep}' is not an input or exact parameter",
                    v.name
                )),
                None => findings.push(format!("'{}': unknown initial dependency '{dep}'", v.name)),
            }
        }
    }
    findings
}
