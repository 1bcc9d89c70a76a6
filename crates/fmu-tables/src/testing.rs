//! Test helpers for the parameter tables: a value store, a parameter set
//! with every field changed, and the start-value check.

use std::collections::BTreeMap;

use std::fmt::Debug;

use model_description::{ValueSink, ValueSource, VarType, Variable, value_reference};
use serde::{Serialize, de::DeserializeOwned};

/// A value store by value reference, per base type; a value written twice
/// (two rows with one value reference) fails.
#[derive(Default)]
pub struct Store {
    real: BTreeMap<u32, f64>,
    integer: BTreeMap<u32, i32>,
    boolean: BTreeMap<u32, bool>,
}

impl Store {
    /// Number of values written.
    pub fn len(&self) -> usize {
        self.real.len() + self.integer.len() + self.boolean.len()
    }
}

impl ValueSource for Store {
    fn real(&self, vr: u32) -> f64 {
        self.real[&vr]
    }
    fn integer(&self, vr: u32) -> i32 {
        self.integer[&vr]
    }
    fn boolean(&self, vr: u32) -> bool {
        self.boolean[&vr]
    }
}

impl ValueSink for Store {
    fn set_real(&mut self, vr: u32, value: f64) {
        assert!(
            self.real.insert(vr, value).is_none(),
            "Real {vr} written twice"
        );
    }
    fn set_integer(&mut self, vr: u32, value: i32) {
        assert!(
            self.integer.insert(vr, value).is_none(),
            "Integer {vr} written twice"
        );
    }
    fn set_boolean(&mut self, vr: u32, value: bool) {
        assert!(
            self.boolean.insert(vr, value).is_none(),
            "Boolean {vr} written twice"
        );
    }
}

/// Every leaf of `v` changed: numbers to distinct values (integers stay
/// integers), booleans
/// flipped, the reaching law swapped (other enums are left to the caller).
fn perturb(v: &mut serde_json::Value, next: &mut f64) {
    use serde_json::Value;
    match v {
        Value::Number(n) => {
            *next += 1.0;
            *v = if n.is_f64() {
                serde_json::json!(0.5 + *next / 64.0)
            } else {
                serde_json::json!(n.as_i64().unwrap() + 100 + *next as i64)
            };
        }
        Value::Bool(b) => *b = !*b,
        Value::String(s) if s == "Robust" => *s = "Paper".into(),
        // Other enums: the caller sets a changed value itself.
        Value::String(_) => {}
        Value::Array(a) => a.iter_mut().for_each(|x| perturb(x, next)),
        Value::Object(m) => m.values_mut().for_each(|x| perturb(x, next)),
        other => panic!("unexpected leaf {other}"),
    }
}

/// `p` with every field changed to a distinct value.
pub fn changed_everywhere<P: Serialize + DeserializeOwned>(p: &P) -> P {
    let mut json = serde_json::to_value(p).unwrap();
    perturb(&mut json, &mut 0.0);
    serde_json::from_value(json).unwrap()
}

/// Every variable of `table` that `store` holds has that value as its
/// start value.
pub fn starts_match(table: &[Variable], store: &Store) {
    let mut checked = 0;
    for (i, v) in table.iter().enumerate() {
        let vr = value_reference(table, i);
        let same = match v.ty {
            VarType::Real { start, .. } => store.real.get(&vr).map(|x| start == Some(*x)),
            VarType::Integer { start, .. } => store.integer.get(&vr).map(|x| start == Some(*x)),
            VarType::Boolean { start } => store.boolean.get(&vr).map(|x| start == Some(*x)),
            VarType::String { .. } => None,
        };
        assert_ne!(same, Some(false), "{}", v.name);
        checked += usize::from(same.is_some());
    }
    assert_eq!(checked, store.len());
}

/// The checks every parameter table gets. `changed` (every field different
/// from the defaults) written through the table with `write` and read back
/// with `read` into `fresh` (the defaults, or what the table does not
/// cover) comes back whole, with one value per row (`rows`): a field
/// without a row, or a row bound to another row's field, leaves a default
/// behind and fails. And `default` written through the table gives each
/// row's start value in `variables`.
pub fn check_table<P: PartialEq + Debug>(
    default: &P,
    changed: &P,
    mut fresh: P,
    rows: usize,
    write: impl Fn(&P, &mut Store),
    read: impl Fn(&Store, &mut P),
    variables: &[Variable],
) {
    let mut store = Store::default();
    write(changed, &mut store);
    read(&store, &mut fresh);
    assert_eq!(&fresh, changed);
    assert_eq!(store.len(), rows);
    let mut store = Store::default();
    write(default, &mut store);
    starts_match(variables, &store);
}
