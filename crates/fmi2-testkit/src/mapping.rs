//! Does every parameter reach its own place in the model? (docs/robustness.md: "a
//! wrong mapping must fail to compile or fail a test that enumerates every
//! variable".) For an [`FmuModel`], each non-constant parameter of its
//! table is set in turn to a distinctive value in a fresh value store,
//! the model is initialised from it, and the model (plain data, serde) is
//! flattened into its leaves:
//!
//! * a Real must appear verbatim in some leaf that the default model holds
//!   at its start value (or, for a unit the model converts, converted:
//!   `rpm` -> rev/s), and no two variables may land in the same leaf: a
//!   swapped or duplicated mapping fails;
//! * an Integer or Boolean must change some leaf.
//!
//! The mapping code itself is not consulted: the check reads only the table
//! and the model's own serialised fields. Inputs are read at every step,
//! not kept; what reads them is checked by the dependency test
//! (`tests/test_dependencies.py`) and the closed-loop runs.

use std::collections::BTreeMap;

use fmi2_export::{FmuModel, Values};
use model_description::{Causality, VarType, Variability, Variable, value_reference};
use serde_json::Value;

/// Flatten `v` into `path -> number` (booleans as 0/1, enum names coded).
fn leaves(v: &Value, path: String, out: &mut BTreeMap<String, f64>) {
    match v {
        Value::Number(n) => {
            out.insert(path, n.as_f64().unwrap_or(f64::NAN));
        }
        Value::Bool(b) => {
            out.insert(path, f64::from(u8::from(*b)));
        }
        // An enum's variant name: its bytes as a number (distinct names
        // give distinct numbers in practice), so a changed variant shows.
        Value::String(s) => {
            let code = s
                .bytes()
                .fold(0.0, |acc, b| acc * 257.0 + f64::from(b) + 1.0);
            out.insert(path, code);
        }
        Value::Array(a) => a
            .iter()
            .enumerate()
            .for_each(|(i, x)| leaves(x, format!("{path}[{i}]"), out)),
        Value::Object(m) => m
            .iter()
            .for_each(|(k, x)| leaves(x, format!("{path}.{k}"), out)),
        _ => {}
    }
}

fn model_leaves<M: FmuModel>(values: &Values) -> Option<BTreeMap<String, f64>> {
    let model = M::initialize(values, &fmi2_export::Setup::at(0.0)).ok()?;
    let json = serde_json::to_value(&model).ok()?;
    let mut out = BTreeMap::new();
    leaves(&json, String::new(), &mut out);
    Some(out)
}

/// Distinctive values for a Real inside its range, most distinctive first.
fn candidates(v: &Variable) -> Vec<f64> {
    let VarType::Real {
        start, min, max, ..
    } = v.ty
    else {
        return Vec::new();
    };
    let s = start.unwrap_or(0.0);
    let (lo, hi) = (
        min.unwrap_or(f64::NEG_INFINITY),
        max.unwrap_or(f64::INFINITY),
    );
    let mut c = vec![
        s * 1.37 + 0.012_345_6,
        s * 0.73 - 0.006_543_2,
        s * 1.011 + 1.234e-5,
    ];
    if lo.is_finite() && hi.is_finite() {
        c.push(lo + (hi - lo) * 0.318_37);
    }
    c.into_iter()
        .filter(|x| (lo..=hi).contains(x) && *x != s)
        .collect()
}

/// The forms in which the model may hold a Real set in `unit`.
fn stored_forms(value: f64, unit: Option<&str>) -> Vec<f64> {
    match unit {
        Some("rpm") => vec![value, value / 60.0],
        _ => vec![value],
    }
}

/// Run the check for `M`, from its defaults with the Boolean parameters of
/// `switches` set (switches without which some parameters are not used);
/// `not_stored` lists variables with the reason they are read but not kept.
/// Returns every finding.
pub fn parameter_mapping<M: FmuModel>(
    switches: &[(&str, bool)],
    not_stored: &[(&str, &str)],
) -> Vec<String> {
    let table = M::INFO.variables;
    let mut defaults = Values::from_table(table);
    for (name, on) in switches {
        match model_description::index_of(table, name) {
            Some(i) => defaults.set_boolean(value_reference(table, i), *on),
            None => return vec![format!("no variable {name}")],
        }
    }
    let Some(base) = model_leaves::<M>(&defaults) else {
        return vec!["the model does not initialise from its defaults".into()];
    };
    let mut findings = Vec::new();
    let mut owner: BTreeMap<String, &str> = BTreeMap::new();
    for (index, v) in table.iter().enumerate() {
        let knowable =
            v.causality == Causality::Parameter && v.variability != Variability::Constant;
        if !knowable || not_stored.iter().any(|(n, _)| *n == v.name) {
            continue;
        }
        let vr = value_reference(table, index);
        match v.ty {
            VarType::Real { unit, .. } => {
                let mut placed = None;
                for x in candidates(v) {
                    let mut values = defaults.clone();
                    values.set_real(vr, x);
                    let Some(now) = model_leaves::<M>(&values) else {
                        continue;
                    };
                    let forms = stored_forms(x, unit);
                    placed = now
                        .iter()
                        .find(|(path, value)| {
                            forms.contains(value) && base.get(*path) != Some(value)
                        })
                        .map(|(path, _)| path.clone());
                    if placed.is_some() {
                        break;
                    }
                }
                match placed {
                    Some(path) => {
                        if let Some(other) = owner.insert(path.clone(), v.name) {
                            findings.push(format!(
                                "{} and {other} both land in the model's field {path}",
                                v.name
                            ));
                        }
                    }
                    None => findings.push(format!(
                        "{}: no field of the model holds a value set through it",
                        v.name
                    )),
                }
            }
            VarType::String { .. } => findings.push(format!(
                "{}: a String parameter has no generic distinctive value; list it in \
                 not_stored with the test that checks it",
                v.name
            )),
            VarType::Integer { .. } | VarType::Boolean { .. } => {
                let tries: Vec<Values> = match v.ty {
                    VarType::Boolean { .. } if switches.iter().any(|(n, _)| *n == v.name) => {
                        Vec::new()
                    }
                    VarType::Boolean { .. } => {
                        let mut values = defaults.clone();
                        values.set_boolean(vr, !defaults.boolean(vr));
                        vec![values]
                    }
                    _ => [1, -1]
                        .map(|d| {
                            let mut values = defaults.clone();
                            values.set_integer(vr, defaults.integer(vr).saturating_add(d));
                            values
                        })
                        .into(),
                };
                let changed = tries.is_empty()
                    || tries
                        .iter()
                        .any(|values| model_leaves::<M>(values).is_some_and(|now| now != base));
                if !changed {
                    findings.push(format!(
                        "{}: changing it changes no field of the model",
                        v.name
                    ));
                }
            }
        }
    }
    findings
}
