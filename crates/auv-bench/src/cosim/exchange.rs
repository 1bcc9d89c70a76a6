//! One instance's value exchange: its connected outputs read and its
//! inputs set, by type in the fmpy master's order, without allocating per
//! step; and the fmpy master's conversions of start values.

use serde_json::Value;

use fmi2_testkit::{Host, Instance};

use super::{Kind, MasterError, Model, SET_ORDER, Signal, Variable};

/// A connection resolved to indices: source slot, destination instance.
pub(super) struct Link {
    pub(super) source: usize,
    pub(super) dst: usize,
    pub(super) dst_name: String,
    pub(super) dst_var: Variable,
}

/// Where a stepping input's value comes from.
#[derive(Clone, Copy)]
pub(super) enum Feed {
    /// A connected output (its slot in the sources table).
    Output(usize),
    /// A signal of time (its index in the unit's signals).
    Signal(usize),
}

/// Inputs of one type set in one call, in the fmpy master's order.
pub(super) struct Batch {
    pub(super) kind: Kind,
    pub(super) vrs: Vec<u32>,
    pub(super) feeds: Vec<Feed>,
}

/// Variables of one type read in one call, and the slots they fill.
pub(super) struct Gather {
    pub(super) kind: Kind,
    pub(super) vrs: Vec<u32>,
    pub(super) slots: Vec<usize>,
}

/// The reads of `vars` (filling `slots`), grouped by type in the order the
/// types first appear (the fmpy master's reader).
pub(super) fn gathers(
    fmu: &str,
    vars: &[Variable],
    slots: &[usize],
) -> Result<Vec<Gather>, MasterError> {
    let mut out: Vec<Gather> = Vec::new();
    for (v, &slot) in vars.iter().zip(slots) {
        if v.kind == Kind::String {
            return Err(MasterError::Description(format!(
                "{fmu}: a String variable cannot be connected or recorded"
            )));
        }
        match out.iter_mut().find(|g| g.kind == v.kind) {
            Some(g) => {
                g.vrs.push(v.vr);
                g.slots.push(slot);
            }
            None => out.push(Gather {
                kind: v.kind,
                vrs: vec![v.vr],
                slots: vec![slot],
            }),
        }
    }
    Ok(out)
}

/// Scratch buffers of the value exchange (no allocation per step).
#[derive(Default)]
pub(super) struct Scratch {
    pub(super) reals: Vec<f64>,
    pub(super) ints: Vec<i32>,
}

/// One instance in the run.
pub(super) struct Unit<'a> {
    pub(super) name: String,
    pub(super) model: &'a Model,
    pub(super) instance: Instance<'a>,
    /// Signals by variable.
    pub(super) signals: Vec<(String, Variable, Signal)>,
    /// Indices into the sources table of this instance's connected outputs.
    pub(super) sources: Vec<usize>,
    /// The reads of those outputs.
    pub(super) outputs: Vec<Gather>,
    /// The inputs set before each step (built when initialisation ends).
    pub(super) inputs: Vec<Batch>,
}

/// A value to set during initialisation: from a connection or signal
/// (`f64`), or a start value.
pub(super) enum Given<'v> {
    Number(f64),
    Json(&'v Value),
}

/// The fmpy master's conversions: `float(x)`, `int(x)`, `bool(x)`,
/// `str(x)` by the variable's type.
pub(super) fn as_real(g: &Given) -> Option<f64> {
    match g {
        Given::Number(x) => Some(*x),
        Given::Json(Value::Bool(b)) => Some(f64::from(u8::from(*b))),
        Given::Json(v) => v.as_f64(),
    }
}

/// Python's `int(x)`: truncation toward zero; out of range is `None`.
pub(super) fn truncated(x: f64) -> Option<i32> {
    let t = x.trunc();
    (t.is_finite() && t >= f64::from(i32::MIN) && t <= f64::from(i32::MAX)).then_some(t as i32)
}

pub(super) fn as_integer(g: &Given) -> Option<i32> {
    match g {
        Given::Json(Value::Bool(b)) => Some(i32::from(*b)),
        Given::Json(v) => v
            .as_i64()
            .and_then(|i| i32::try_from(i).ok())
            .or_else(|| v.as_f64().and_then(truncated)),
        Given::Number(x) => truncated(*x),
    }
}

pub(super) fn as_boolean(g: &Given) -> Option<i32> {
    match g {
        Given::Number(x) => Some(i32::from(*x != 0.0)),
        Given::Json(Value::Bool(b)) => Some(i32::from(*b)),
        Given::Json(v) => v.as_f64().map(|x| i32::from(x != 0.0)),
    }
}

pub(super) fn as_string(g: &Given) -> Option<String> {
    match g {
        Given::Json(Value::String(s)) if !s.contains('\0') => Some(s.clone()),
        _ => None,
    }
}

impl Unit<'_> {
    pub(super) fn log(&self, host: &Host) -> Vec<String> {
        let mine: Vec<String> = host
            .messages()
            .into_iter()
            .filter(|m| m.instance == self.name)
            .map(|m| format!("[{}] {}", m.category, m.text))
            .collect();
        mine[mine.len().saturating_sub(5)..].to_vec()
    }

    #[inline]
    pub(super) fn check(
        &self,
        host: &Host,
        call: &'static str,
        time: f64,
        status: u32,
    ) -> Result<(), MasterError> {
        if status <= fmi2_testkit::WARNING {
            return Ok(());
        }
        Err(self.failure(host, call, time, status))
    }

    /// The error of a call that returned `status` (out of line: the
    /// per-step path is the comparison above).
    #[cold]
    #[inline(never)]
    pub(super) fn failure(
        &self,
        host: &Host,
        call: &'static str,
        time: f64,
        status: u32,
    ) -> MasterError {
        MasterError::Call {
            fmu: self.name.clone(),
            call,
            time,
            status,
            log: self.log(host),
        }
    }

    /// Set `values` (insertion-ordered) as the fmpy master's `Fmu.set`
    /// does: all Reals in one call, then Integers, Booleans, Strings.
    pub(super) fn set(
        &self,
        host: &Host,
        time: f64,
        values: &[(String, Variable, Given)],
    ) -> Result<(), MasterError> {
        for kind in SET_ORDER {
            let of_kind = || values.iter().filter(move |(_, v, _)| v.kind == kind);
            let vrs: Vec<u32> = of_kind().map(|(_, v, _)| v.vr).collect();
            if vrs.is_empty() {
                continue;
            }
            let bad = |name: &str, g: &Given| MasterError::BadValue {
                name: format!("{}.{name}", self.name),
                value: match g {
                    Given::Number(x) => x.to_string(),
                    Given::Json(v) => v.to_string(),
                },
            };
            let ints = |f: &dyn Fn(&Given) -> Option<i32>| -> Result<Vec<i32>, MasterError> {
                of_kind()
                    .map(|(n, _, g)| f(g).ok_or_else(|| bad(n, g)))
                    .collect()
            };
            let (call, status) = match kind {
                Kind::Real => {
                    let x: Result<Vec<f64>, _> = of_kind()
                        .map(|(n, _, g)| as_real(g).ok_or_else(|| bad(n, g)))
                        .collect();
                    ("fmi2SetReal", self.instance.set_real(&vrs, &x?))
                }
                Kind::Integer => (
                    "fmi2SetInteger",
                    self.instance.set_integer(&vrs, &ints(&as_integer)?),
                ),
                Kind::Boolean => (
                    "fmi2SetBoolean",
                    self.instance.set_boolean(&vrs, &ints(&as_boolean)?),
                ),
                Kind::String => {
                    let s: Result<Vec<String>, _> = of_kind()
                        .map(|(n, _, g)| as_string(g).ok_or_else(|| bad(n, g)))
                        .collect();
                    let s = s?;
                    let refs: Vec<&str> = s.iter().map(String::as_str).collect();
                    ("fmi2SetString", self.instance.set_string(&vrs, &refs))
                }
            };
            self.check(host, call, time, status)?;
        }
        Ok(())
    }

    /// Set the stepping inputs from `latest` and the signals at `t`.
    pub(super) fn set_batches(
        &self,
        host: &Host,
        t: f64,
        latest: &[f64],
        scratch: &mut Scratch,
    ) -> Result<(), MasterError> {
        for b in &self.inputs {
            let value = |f: &Feed| match f {
                Feed::Output(slot) => latest[*slot],
                Feed::Signal(i) => self.signals[*i].2.at(t),
            };
            let (call, status) = match b.kind {
                Kind::Real => {
                    scratch.reals.clear();
                    scratch.reals.extend(b.feeds.iter().map(value));
                    (
                        "fmi2SetReal",
                        self.instance.set_real(&b.vrs, &scratch.reals),
                    )
                }
                Kind::Integer | Kind::Boolean => {
                    scratch.ints.clear();
                    for (f, &vr) in b.feeds.iter().zip(&b.vrs) {
                        let x = value(f);
                        let converted = if b.kind == Kind::Integer {
                            truncated(x)
                        } else {
                            Some(i32::from(x != 0.0))
                        };
                        let name = || {
                            let var = self.model.variables.iter().find(|(_, v)| v.vr == vr);
                            format!("{}.{}", self.name, var.map_or("?", |(n, _)| n.as_str()))
                        };
                        scratch
                            .ints
                            .push(converted.ok_or_else(|| MasterError::BadValue {
                                name: name(),
                                value: x.to_string(),
                            })?);
                    }
                    if b.kind == Kind::Integer {
                        (
                            "fmi2SetInteger",
                            self.instance.set_integer(&b.vrs, &scratch.ints),
                        )
                    } else {
                        (
                            "fmi2SetBoolean",
                            self.instance.set_boolean(&b.vrs, &scratch.ints),
                        )
                    }
                }
                Kind::String => unreachable!("String inputs are refused when the plan is built"),
            };
            self.check(host, call, t, status)?;
        }
        Ok(())
    }

    /// Read `gathers` as floats into `out[slot]`.
    pub(super) fn read(
        &self,
        host: &Host,
        time: f64,
        gathers: &[Gather],
        out: &mut [f64],
        scratch: &mut Scratch,
    ) -> Result<(), MasterError> {
        for g in gathers {
            let (call, status) = match g.kind {
                Kind::Real => {
                    scratch.reals.resize(g.vrs.len(), 0.0);
                    let s = self.instance.get_real_into(&g.vrs, &mut scratch.reals);
                    for (&slot, &x) in g.slots.iter().zip(&scratch.reals) {
                        out[slot] = x;
                    }
                    ("fmi2GetReal", s)
                }
                Kind::Integer | Kind::Boolean => {
                    scratch.ints.resize(g.vrs.len(), 0);
                    let s = if g.kind == Kind::Integer {
                        self.instance.get_integer_into(&g.vrs, &mut scratch.ints)
                    } else {
                        self.instance.get_boolean_into(&g.vrs, &mut scratch.ints)
                    };
                    let boolean = g.kind == Kind::Boolean;
                    for (&slot, &x) in g.slots.iter().zip(&scratch.ints) {
                        out[slot] = if boolean {
                            f64::from(u8::from(x != 0))
                        } else {
                            f64::from(x)
                        };
                    }
                    let call = if boolean {
                        "fmi2GetBoolean"
                    } else {
                        "fmi2GetInteger"
                    };
                    (call, s)
                }
                Kind::String => unreachable!("String reads are refused when the plan is built"),
            };
            self.check(host, call, time, status)?;
        }
        Ok(())
    }
}

/// Insert or replace by name, keeping the first position (a Python dict's
/// `d[k] = v`).
pub(super) fn put<T>(values: &mut Vec<(String, Variable, T)>, name: &str, var: Variable, x: T) {
    match values.iter_mut().find(|(n, _, _)| n == name) {
        Some(slot) => slot.2 = x,
        None => values.push((name.to_owned(), var, x)),
    }
}
