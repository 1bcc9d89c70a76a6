//! The value store: one slot per variable, indexed by value reference, with
//! the access rules of FMI 2.0 taken from the variable table.

use model_description::{BaseType, Causality, VarType, Variability, Variable};

use crate::state::Mode;

/// Current values of all variables, indexed by value reference within each
/// base type.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Values {
    /// fmi2Real values.
    pub real: Vec<f64>,
    /// fmi2Integer values.
    pub integer: Vec<i32>,
    /// fmi2Boolean values.
    pub boolean: Vec<bool>,
    /// fmi2String values.
    pub string: Vec<String>,
}

impl Values {
    /// Start values from the table (0 / false where the table has none).
    pub fn from_table(table: &[Variable]) -> Values {
        let mut v = Values {
            real: Vec::new(),
            integer: Vec::new(),
            boolean: Vec::new(),
            string: Vec::new(),
        };
        for var in table {
            match var.ty {
                VarType::Real { start, .. } => v.real.push(start.unwrap_or(0.0)),
                VarType::Integer { start, .. } => v.integer.push(start.unwrap_or(0)),
                VarType::Boolean { start } => v.boolean.push(start.unwrap_or(false)),
                VarType::String { start } => v.string.push(start.unwrap_or("").to_owned()),
            }
        }
        v
    }

    /// Real value by value reference (the FMU's own constants are in range).
    #[inline]
    pub fn real(&self, vr: u32) -> f64 {
        self.real.get(vr as usize).copied().unwrap_or(f64::NAN)
    }

    /// Integer value by value reference.
    #[inline]
    pub fn integer(&self, vr: u32) -> i32 {
        self.integer.get(vr as usize).copied().unwrap_or(0)
    }

    /// Boolean value by value reference.
    #[inline]
    pub fn boolean(&self, vr: u32) -> bool {
        self.boolean.get(vr as usize).copied().unwrap_or(false)
    }

    /// String value by value reference (`""` for an unknown one).
    #[inline]
    pub fn string(&self, vr: u32) -> &str {
        self.string.get(vr as usize).map_or("", String::as_str)
    }

    /// Write a Real by value reference (used by models for outputs).
    #[inline]
    pub fn set_real(&mut self, vr: u32, value: f64) {
        if let Some(slot) = self.real.get_mut(vr as usize) {
            *slot = value;
        }
    }

    /// Write an Integer by value reference.
    #[inline]
    pub fn set_integer(&mut self, vr: u32, value: i32) {
        if let Some(slot) = self.integer.get_mut(vr as usize) {
            *slot = value;
        }
    }

    /// Write a Boolean by value reference.
    #[inline]
    pub fn set_boolean(&mut self, vr: u32, value: bool) {
        if let Some(slot) = self.boolean.get_mut(vr as usize) {
            *slot = value;
        }
    }

    /// Write a String by value reference.
    pub fn set_string(&mut self, vr: u32, value: &str) {
        if let Some(slot) = self.string.get_mut(vr as usize) {
            value.clone_into(slot);
        }
    }
}

/// Value reference → table row, per base type.
#[derive(Clone, Debug)]
pub struct Layout {
    table: &'static [Variable],
    real: Vec<usize>,
    integer: Vec<usize>,
    boolean: Vec<usize>,
    string: Vec<usize>,
    /// Per Real value reference: `[min, max]` if it is an input (settable
    /// in every state that allows fmi2SetReal, no side effect), else None.
    real_input_range: Vec<Option<(f64, f64)>>,
    /// Per Boolean value reference: whether it is an input.
    boolean_input: Vec<bool>,
}

/// Whether no value reference is listed twice: pairwise for batches of up
/// to four values (a mask for every batch was measured dearer before), by
/// a 64-bit mask beyond (value references below 64; any other batch
/// pairwise), which the six-FMU loop's batches of seven and eight measured
/// cheaper (docs/performance.md, "The six-FMU loop").
#[inline]
fn each_once(vrs: &[u32]) -> bool {
    if vrs.len() <= 4 {
        return each_once_pairwise(vrs);
    }
    let mut seen = 0u64;
    for &vr in vrs {
        if vr >= 64 {
            return each_once_pairwise(vrs);
        }
        let bit = 1u64 << vr;
        if seen & bit != 0 {
            return false;
        }
        seen |= bit;
    }
    true
}

/// [`each_once`] by comparing every pair.
fn each_once_pairwise(vrs: &[u32]) -> bool {
    (1..vrs.len()).all(|k| vrs[..k].iter().all(|&other| other != vrs[k]))
}

/// The tables' readers (`model_description::parameter_table!`) read the
/// store through this trait.
impl model_description::ValueSource for Values {
    fn real(&self, vr: u32) -> f64 {
        Values::real(self, vr)
    }
    fn integer(&self, vr: u32) -> i32 {
        Values::integer(self, vr)
    }
    fn boolean(&self, vr: u32) -> bool {
        Values::boolean(self, vr)
    }
}

/// The tables' writers write the store through this trait.
impl model_description::ValueSink for Values {
    fn set_real(&mut self, vr: u32, value: f64) {
        Values::set_real(self, vr, value);
    }
    fn set_integer(&mut self, vr: u32, value: i32) {
        Values::set_integer(self, vr, value);
    }
    fn set_boolean(&mut self, vr: u32, value: bool) {
        Values::set_boolean(self, vr, value);
    }
}

impl Layout {
    /// Index the table.
    pub fn new(table: &'static [Variable]) -> Layout {
        let mut l = Layout {
            table,
            real: Vec::new(),
            integer: Vec::new(),
            boolean: Vec::new(),
            string: Vec::new(),
            real_input_range: Vec::new(),
            boolean_input: Vec::new(),
        };
        for (i, v) in table.iter().enumerate() {
            match v.ty {
                VarType::Real { min, max, .. } => {
                    l.real.push(i);
                    let input =
                        v.causality == Causality::Input && v.variability != Variability::Constant;
                    l.real_input_range.push(input.then(|| {
                        (
                            min.unwrap_or(f64::NEG_INFINITY),
                            max.unwrap_or(f64::INFINITY),
                        )
                    }));
                }
                VarType::Integer { .. } => l.integer.push(i),
                VarType::Boolean { .. } => {
                    l.boolean.push(i);
                    l.boolean_input.push(
                        v.causality == Causality::Input && v.variability != Variability::Constant,
                    );
                }
                VarType::String { .. } => l.string.push(i),
            }
        }
        l
    }

    /// Whether the batch can be stored as it is, without a message: every
    /// value reference a Real input, listed once, every value finite and
    /// within `[min, max]`. Exactly the batches [`check_settable`] and
    /// [`check_real`] accept for inputs; anything else (an error, a
    /// parameter) goes through the full checks. The common case of a master
    /// setting inputs every step, at the cost of a few comparisons per value.
    #[inline]
    pub fn plain_real_inputs(&self, vrs: &[u32], values: &[f64]) -> bool {
        let in_range = |(&vr, &value): (&u32, &f64)| {
            matches!(
                self.real_input_range.get(vr as usize),
                Some(&Some((lo, hi))) if value.is_finite() && value >= lo && value <= hi
            )
        };
        vrs.len() == values.len() && vrs.iter().zip(values).all(in_range) && each_once(vrs)
    }

    /// Whether a Boolean batch can be stored as it is: every value
    /// reference a Boolean input, listed once, as many values (what
    /// `plain_real_inputs` is for Reals; any value is legal).
    #[inline]
    pub fn plain_boolean_inputs(&self, vrs: &[u32], values: &[i32]) -> bool {
        vrs.len() == values.len()
            && vrs
                .iter()
                .all(|&vr| self.boolean_input.get(vr as usize) == Some(&true))
            && each_once(vrs)
    }

    /// The variable of base type `ty` with value reference `vr`.
    pub fn variable(&self, ty: BaseType, vr: u32) -> Option<&'static Variable> {
        let rows = match ty {
            BaseType::Real => &self.real,
            BaseType::Integer => &self.integer,
            BaseType::Boolean => &self.boolean,
            BaseType::String => &self.string,
        };
        rows.get(vr as usize).map(|&i| &self.table[i])
    }

    /// Number of variables of base type `ty`.
    pub fn count(&self, ty: BaseType) -> usize {
        match ty {
            BaseType::Real => self.real.len(),
            BaseType::Integer => self.integer.len(),
            BaseType::Boolean => self.boolean.len(),
            BaseType::String => self.string.len(),
        }
    }

    /// The variable for `vr`, or why there is none (naming a variable of
    /// another type with that value reference, if any).
    pub fn lookup(&self, ty: BaseType, vr: u32) -> Result<&'static Variable, ValueError> {
        self.variable(ty, vr)
            .ok_or_else(|| ValueError::UnknownReference {
                ty,
                vr,
                others: [
                    BaseType::Real,
                    BaseType::Integer,
                    BaseType::Boolean,
                    BaseType::String,
                ]
                .into_iter()
                .filter(|t| *t != ty)
                .filter_map(|t| self.variable(t, vr).map(|v| (t, v.name)))
                .collect(),
            })
    }
}

/// Why a value reference or a value was refused by `fmi2Get*`/`fmi2Set*`
/// (the export layer logs its text as `fmi2Error`).
#[derive(Clone, Debug, PartialEq)]
pub enum ValueError {
    /// No variable of this base type has the value reference; `others` are
    /// the variables of other types that do.
    UnknownReference {
        /// The base type asked for.
        ty: BaseType,
        /// The value reference.
        vr: u32,
        /// Variables of other base types with the same value reference.
        others: Vec<(BaseType, &'static str)>,
    },
    /// A fixed parameter set after initialisation.
    FixedAfterInit {
        /// The variable.
        name: &'static str,
        /// The instance's mode.
        mode: Mode,
    },
    /// A variable that can never be set (outputs, constants, ...).
    NotSettable {
        /// The variable.
        name: &'static str,
        /// Its causality.
        causality: Causality,
        /// Its variability.
        variability: Variability,
    },
    /// A non-finite Real.
    NotFinite {
        /// The variable.
        name: &'static str,
        /// The value.
        value: f64,
    },
    /// A Real below its `min`.
    BelowMin {
        /// The variable.
        name: &'static str,
        /// The value.
        value: f64,
        /// Its minimum.
        min: f64,
    },
    /// A Real above its `max`.
    AboveMax {
        /// The variable.
        name: &'static str,
        /// The value.
        value: f64,
        /// Its maximum.
        max: f64,
    },
    /// An Integer outside `[min, max]`.
    IntegerOutOfRange {
        /// The variable.
        name: &'static str,
        /// The value.
        value: i32,
        /// Its minimum, if any.
        min: Option<i32>,
        /// Its maximum, if any.
        max: Option<i32>,
    },
}

impl std::fmt::Display for ValueError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ValueError::UnknownReference { ty, vr, others } if others.is_empty() => {
                write!(f, "unknown {} value reference {vr}", ty.as_str())
            }
            ValueError::UnknownReference { ty, vr, others } => {
                let names: Vec<String> = others
                    .iter()
                    .map(|(t, name)| format!("{} '{name}'", t.as_str()))
                    .collect();
                write!(
                    f,
                    "unknown {} value reference {vr} (that value reference is {})",
                    ty.as_str(),
                    names.join(", ")
                )
            }
            ValueError::FixedAfterInit { name, mode } => write!(
                f,
                "variable '{name}' is a fixed parameter and cannot be set in state {mode}"
            ),
            ValueError::NotSettable {
                name,
                causality,
                variability,
            } => write!(
                f,
                "variable '{name}' has causality {} and variability {} and cannot be set",
                causality.as_str(),
                variability.as_str()
            ),
            ValueError::NotFinite { name, value } => {
                write!(f, "variable '{name}': value {value} is not finite")
            }
            ValueError::BelowMin { name, value, min } => write!(
                f,
                "variable '{name}': value {value:e} is below its minimum {min:e}; not stored"
            ),
            ValueError::AboveMax { name, value, max } => write!(
                f,
                "variable '{name}': value {value:e} is above its maximum {max:e}; not stored"
            ),
            ValueError::IntegerOutOfRange {
                name,
                value,
                min,
                max,
            } => write!(
                f,
                "variable '{name}': value {value} is outside [{}, {}]; not stored",
                min.map_or("-inf".into(), |x| x.to_string()),
                max.map_or("inf".into(), |x| x.to_string())
            ),
        }
    }
}

impl std::error::Error for ValueError {}

/// Whether `var` may be set in `mode`, or why not (FMI 2.0 §4.2.4,
/// footnotes 1, 3 and 6).
pub fn check_settable(var: &Variable, mode: Mode) -> Result<(), ValueError> {
    let before_init_end = matches!(mode, Mode::Instantiated | Mode::InitializationMode);
    let ok = match (var.causality, var.variability) {
        (_, Variability::Constant) => false,
        (Causality::Input, _) => true,
        (Causality::Parameter, Variability::Tunable) => true,
        (Causality::Parameter, Variability::Fixed) => before_init_end,
        _ => false,
    };
    if ok {
        return Ok(());
    }
    Err(match (var.causality, var.variability) {
        (Causality::Parameter, Variability::Fixed) => ValueError::FixedAfterInit {
            name: var.name,
            mode,
        },
        (causality, variability) => ValueError::NotSettable {
            name: var.name,
            causality,
            variability,
        },
    })
}

/// Check a Real value against the variable's rules: finite, within
/// `[min, max]`.
pub fn check_real(var: &Variable, value: f64) -> Result<(), ValueError> {
    let name = var.name;
    if !value.is_finite() {
        return Err(ValueError::NotFinite { name, value });
    }
    if let VarType::Real { min, max, .. } = var.ty {
        if let Some(min) = min
            && value < min
        {
            return Err(ValueError::BelowMin { name, value, min });
        }
        if let Some(max) = max
            && value > max
        {
            return Err(ValueError::AboveMax { name, value, max });
        }
    }
    Ok(())
}

/// Check an Integer value against `[min, max]`.
pub fn check_integer(var: &Variable, value: i32) -> Result<(), ValueError> {
    if let VarType::Integer { min, max, .. } = var.ty
        && (min.is_some_and(|lo| value < lo) || max.is_some_and(|hi| value > hi))
    {
        return Err(ValueError::IntegerOutOfRange {
            name: var.name,
            value,
            min,
            max,
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The mask and the pairs agree on batches of every length up to 12,
    /// with value references below and above 64, with and without repeats.
    #[test]
    fn each_once_by_mask_is_each_once_by_pairs() {
        let mut seed = 0x853c_49e6_748f_ea9b_u64;
        let mut next = |n: u64| {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed % n) as u32
        };
        let (mut repeated, mut unique) = (0, 0);
        for case in 0..20_000 {
            let len = next(13) as usize;
            let range = [8, 64, 70, 1000][case % 4];
            let vrs: Vec<u32> = (0..len).map(|_| next(range)).collect();
            let want = each_once_pairwise(&vrs);
            assert_eq!(each_once(&vrs), want, "{vrs:?}");
            if want { unique += 1 } else { repeated += 1 }
        }
        assert!(repeated > 1000 && unique > 1000, "{repeated} / {unique}");
    }

    static TABLE: &[Variable] = &[
        Variable::real_input("a", 0.0, "bounded input").range(-1.0, 2.0),
        Variable::real_input("b", 0.0, "unbounded input"),
        Variable::real_output("y", "output"),
        Variable::real_parameter("p", 1.0, "fixed parameter"),
        Variable::real_parameter("k", 1.0, "tunable parameter").tunable(),
        Variable::discrete_real_input("d", 0.0, "discrete input").min(0.0),
    ];

    const STATES: [Mode; 4] = [
        Mode::Instantiated,
        Mode::InitializationMode,
        Mode::StepComplete,
        Mode::StepFailed,
    ];

    /// What the full checks of `Instance::set_real` say: every value
    /// reference known and listed once, settable, its value accepted, and
    /// no tunable parameter touched (that path re-checks the model).
    fn full_checks_accept_plainly(l: &Layout, vrs: &[u32], values: &[f64]) -> bool {
        STATES.iter().all(|&state| {
            vrs.iter()
                .zip(values)
                .enumerate()
                .all(|(k, (&vr, &value))| {
                    l.lookup(BaseType::Real, vr).is_ok_and(|var| {
                        check_settable(var, state).is_ok()
                            && check_real(var, value).is_ok()
                            && var.causality != Causality::Parameter
                            && !vrs[..k].contains(&vr)
                    })
                })
        })
    }

    #[test]
    fn plain_inputs_are_exactly_what_the_full_checks_accept_for_inputs() {
        let l = Layout::new(TABLE);
        let vr = |name: &str| {
            let i = TABLE
                .iter()
                .position(|v| v.name == name)
                .unwrap_or(usize::MAX);
            l.real
                .iter()
                .position(|&row| row == i)
                .map_or(u32::MAX, |x| x as u32)
        };
        let (a, b, y, p, k, d) = (vr("a"), vr("b"), vr("y"), vr("p"), vr("k"), vr("d"));
        let specials = [
            0.0,
            -1.0,
            2.0,
            -1.0 - 1e-16 * 4.0,
            2.0 + 4e-16,
            -0.0,
            1e308,
            -1e308,
            f64::MIN_POSITIVE,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        let refs = [a, b, y, p, k, d, 99];
        let mut cases = 0;
        for &r1 in &refs {
            for &v1 in &specials {
                let one = (vec![r1], vec![v1]);
                for &r2 in &refs {
                    for &v2 in &[0.5, f64::NAN, 3.0] {
                        let two = (vec![r1, r2], vec![v1, v2]);
                        for (vrs, values) in [&one, &two] {
                            assert_eq!(
                                l.plain_real_inputs(vrs, values),
                                full_checks_accept_plainly(&l, vrs, values),
                                "{vrs:?} {values:?}"
                            );
                            cases += 1;
                        }
                    }
                }
            }
        }
        assert!(cases > 1000);
        // The cases that must take the fast path, and those that must not.
        assert!(l.plain_real_inputs(&[a, b, d], &[2.0, -5e9, 0.0]));
        assert!(l.plain_real_inputs(&[], &[]));
        assert!(!l.plain_real_inputs(&[a, a], &[0.0, 0.0]), "duplicate");
        assert!(!l.plain_real_inputs(&[b], &[f64::NAN]), "NaN");
        assert!(!l.plain_real_inputs(&[a], &[2.5]), "above max");
        assert!(!l.plain_real_inputs(&[d], &[-1.0]), "below min");
        assert!(!l.plain_real_inputs(&[p], &[1.0]), "parameter");
        assert!(!l.plain_real_inputs(&[y], &[1.0]), "output");
        assert!(!l.plain_real_inputs(&[99], &[1.0]), "unknown");
        assert!(!l.plain_real_inputs(&[a, b], &[0.0]), "lengths");
    }

    static BOOLEANS: &[Variable] = &[
        Variable::discrete_boolean_input("on", false, "input"),
        Variable::discrete_boolean_output("flag", "output"),
        Variable::boolean_parameter("fixed", true, "fixed parameter"),
        Variable::boolean_parameter("tuned", true, "tunable parameter").tunable(),
        Variable::discrete_boolean_input("other", true, "second input"),
    ];

    /// `plain_boolean_inputs` is exactly what the full checks of
    /// `Instance::set_boolean` accept without touching a parameter, on every
    /// batch of up to three value references (known or not).
    #[test]
    fn plain_boolean_inputs_are_exactly_what_the_full_checks_accept_for_inputs() {
        let l = Layout::new(BOOLEANS);
        let full = |vrs: &[u32]| {
            STATES.iter().all(|&state| {
                vrs.iter().enumerate().all(|(k, &vr)| {
                    l.lookup(BaseType::Boolean, vr).is_ok_and(|var| {
                        check_settable(var, state).is_ok()
                            && var.causality != Causality::Parameter
                            && !vrs[..k].contains(&vr)
                    })
                })
            })
        };
        let refs = [0u32, 1, 2, 3, 4, 99];
        let mut batches: Vec<Vec<u32>> = vec![vec![]];
        for &r1 in &refs {
            batches.push(vec![r1]);
            for &r2 in &refs {
                batches.push(vec![r1, r2]);
                for &r3 in &refs {
                    batches.push(vec![r1, r2, r3]);
                }
            }
        }
        for vrs in &batches {
            let values = vec![1; vrs.len()];
            assert_eq!(l.plain_boolean_inputs(vrs, &values), full(vrs), "{vrs:?}");
        }
        assert!(l.plain_boolean_inputs(&[0, 4], &[1, 0]));
        assert!(!l.plain_boolean_inputs(&[0, 4], &[1]), "lengths");
    }
}
