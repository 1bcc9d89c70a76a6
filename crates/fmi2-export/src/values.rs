//! The value store: one slot per variable, indexed by value reference, with
//! the access rules of FMI 2.0 taken from the variable table.

use model_description::{BaseType, Causality, VarType, Variability, Variable};

use crate::state::ModelState;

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
}

impl Values {
    /// Start values from the table (0 / false where the table has none).
    pub fn from_table(table: &[Variable]) -> Values {
        let mut v = Values {
            real: Vec::new(),
            integer: Vec::new(),
            boolean: Vec::new(),
        };
        for var in table {
            match var.ty {
                VarType::Real { start, .. } => v.real.push(start.unwrap_or(0.0)),
                VarType::Integer { start, .. } => v.integer.push(start.unwrap_or(0)),
                VarType::Boolean { start } => v.boolean.push(start.unwrap_or(false)),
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
}

/// Value reference → table row, per base type.
#[derive(Clone, Debug)]
pub struct Layout {
    table: &'static [Variable],
    real: Vec<usize>,
    integer: Vec<usize>,
    boolean: Vec<usize>,
}

impl Layout {
    /// Index the table.
    pub fn new(table: &'static [Variable]) -> Layout {
        let mut l = Layout {
            table,
            real: Vec::new(),
            integer: Vec::new(),
            boolean: Vec::new(),
        };
        for (i, v) in table.iter().enumerate() {
            match v.ty.base() {
                BaseType::Real => l.real.push(i),
                BaseType::Integer => l.integer.push(i),
                BaseType::Boolean => l.boolean.push(i),
            }
        }
        l
    }

    /// The variable of base type `ty` with value reference `vr`.
    pub fn variable(&self, ty: BaseType, vr: u32) -> Option<&'static Variable> {
        let rows = match ty {
            BaseType::Real => &self.real,
            BaseType::Integer => &self.integer,
            BaseType::Boolean => &self.boolean,
        };
        rows.get(vr as usize).map(|&i| &self.table[i])
    }

    /// Number of variables of base type `ty`.
    pub fn count(&self, ty: BaseType) -> usize {
        match ty {
            BaseType::Real => self.real.len(),
            BaseType::Integer => self.integer.len(),
            BaseType::Boolean => self.boolean.len(),
        }
    }

    /// The variable for `vr`, or a message saying why there is none (naming
    /// a variable of another type with that value reference, if any).
    pub fn lookup(&self, ty: BaseType, vr: u32) -> Result<&'static Variable, String> {
        self.variable(ty, vr).ok_or_else(|| {
            let others: Vec<String> = [BaseType::Real, BaseType::Integer, BaseType::Boolean]
                .into_iter()
                .filter(|t| *t != ty)
                .filter_map(|t| {
                    self.variable(t, vr)
                        .map(|v| format!("{} '{}'", t.as_str(), v.name))
                })
                .collect();
            if others.is_empty() {
                format!("unknown {} value reference {vr}", ty.as_str())
            } else {
                format!(
                    "unknown {} value reference {vr} (that value reference is {})",
                    ty.as_str(),
                    others.join(", ")
                )
            }
        })
    }
}

/// Whether `var` may be set in `state`, or why not (FMI 2.0 §4.2.4,
/// footnotes 1, 3 and 6).
pub fn check_settable(var: &Variable, state: ModelState) -> Result<(), String> {
    let before_init_end = matches!(
        state,
        ModelState::Instantiated | ModelState::InitializationMode
    );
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
        (Causality::Parameter, Variability::Fixed) => format!(
            "variable '{}' is a fixed parameter and cannot be set in state {state}",
            var.name
        ),
        (c, v) => format!(
            "variable '{}' has causality {} and variability {} and cannot be set",
            var.name,
            c.as_str(),
            v.as_str()
        ),
    })
}

/// Check a Real value against the variable's rules: finite, within
/// `[min, max]`.
pub fn check_real(var: &Variable, value: f64) -> Result<(), String> {
    if !value.is_finite() {
        return Err(format!(
            "variable '{}': value {value} is not finite",
            var.name
        ));
    }
    if let VarType::Real { min, max, .. } = var.ty {
        if let Some(lo) = min
            && value < lo
        {
            return Err(format!(
                "variable '{}': value {value:e} is below its minimum {lo:e}; not stored",
                var.name
            ));
        }
        if let Some(hi) = max
            && value > hi
        {
            return Err(format!(
                "variable '{}': value {value:e} is above its maximum {hi:e}; not stored",
                var.name
            ));
        }
    }
    Ok(())
}

/// Check an Integer value against `[min, max]`.
pub fn check_integer(var: &Variable, value: i32) -> Result<(), String> {
    if let VarType::Integer { min, max, .. } = var.ty
        && (min.is_some_and(|lo| value < lo) || max.is_some_and(|hi| value > hi))
    {
        return Err(format!(
            "variable '{}': value {value} is outside [{}, {}]; not stored",
            var.name,
            min.map_or("-inf".into(), |x| x.to_string()),
            max.map_or("inf".into(), |x| x.to_string())
        ));
    }
    Ok(())
}
