//! The variable table: one [`Variable`] per FMI ScalarVariable.
//!
//! An FMU crate writes its table once, as a `const` slice built with the
//! `const fn` constructors below. The same slice is read by
//! * `build.rs`, which turns it into `modelDescription.xml` and the GUID,
//! * the runtime (`fmi2-export`), which takes start values, causality,
//!   variability and bounds from it for every `fmi2Get*`/`fmi2Set*` call,
//! * the documentation generator ([`crate::html_variable_table`]).

/// FMI 2.0 `causality` attribute (§2.2.7).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    /// Independent parameter, set by the user before or during initialisation.
    Parameter,
    /// Parameter computed from other parameters.
    CalculatedParameter,
    /// Value provided from outside the FMU at every communication point.
    Input,
    /// Value computed by the FMU and offered to the master.
    Output,
    /// Internal variable, visible for inspection only.
    Local,
    /// The independent variable (time).
    Independent,
}

impl Causality {
    /// The attribute value as written in the XML.
    pub const fn as_str(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::CalculatedParameter => "calculatedParameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Local => "local",
            Causality::Independent => "independent",
        }
    }
}

/// FMI 2.0 `variability` attribute (§2.2.7).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variability {
    /// Never changes.
    Constant,
    /// Fixed after initialisation.
    Fixed,
    /// May be changed between communication points.
    Tunable,
    /// Changes only at communication points / events.
    Discrete,
    /// May change at any time (Real only).
    Continuous,
}

impl Variability {
    /// The attribute value as written in the XML.
    pub const fn as_str(self) -> &'static str {
        match self {
            Variability::Constant => "constant",
            Variability::Fixed => "fixed",
            Variability::Tunable => "tunable",
            Variability::Discrete => "discrete",
            Variability::Continuous => "continuous",
        }
    }
}

/// FMI 2.0 `initial` attribute (§2.2.7).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Initial {
    /// Initialised with the start value.
    Exact,
    /// Start value is a guess that the FMU may change during initialisation.
    Approx,
    /// Computed by the FMU from other variables during initialisation.
    Calculated,
}

impl Initial {
    /// The attribute value as written in the XML.
    pub const fn as_str(self) -> &'static str {
        match self {
            Initial::Exact => "exact",
            Initial::Approx => "approx",
            Initial::Calculated => "calculated",
        }
    }
}

/// The FMI base type of a variable with its type-specific attributes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum VarType {
    /// `<Real>`.
    Real {
        /// Start value, if the variable has one.
        start: Option<f64>,
        /// Unit name (declared in [`crate::units::UNITS`]).
        unit: Option<&'static str>,
        /// Preferred display unit (a DisplayUnit of `unit`).
        display_unit: Option<&'static str>,
        /// Inclusive lower bound, enforced by `fmi2SetReal`.
        min: Option<f64>,
        /// Inclusive upper bound, enforced by `fmi2SetReal`.
        max: Option<f64>,
    },
    /// `<Integer>`.
    Integer {
        /// Start value.
        start: Option<i32>,
        /// Inclusive lower bound.
        min: Option<i32>,
        /// Inclusive upper bound.
        max: Option<i32>,
    },
    /// `<Boolean>`.
    Boolean {
        /// Start value.
        start: Option<bool>,
    },
    /// `<String>`.
    String {
        /// Start value.
        start: Option<&'static str>,
    },
}

/// The base type only, used to index value stores and value references.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BaseType {
    /// fmi2Real
    Real,
    /// fmi2Integer
    Integer,
    /// fmi2Boolean
    Boolean,
    /// fmi2String
    String,
}

impl BaseType {
    /// Name as used in FMI function names and messages.
    pub const fn as_str(self) -> &'static str {
        match self {
            BaseType::Real => "Real",
            BaseType::Integer => "Integer",
            BaseType::Boolean => "Boolean",
            BaseType::String => "String",
        }
    }
}

impl VarType {
    /// The base type.
    pub const fn base(&self) -> BaseType {
        match self {
            VarType::Real { .. } => BaseType::Real,
            VarType::Integer { .. } => BaseType::Integer,
            VarType::Boolean { .. } => BaseType::Boolean,
            VarType::String { .. } => BaseType::String,
        }
    }

    /// Whether a start value is given.
    pub const fn has_start(&self) -> bool {
        match self {
            VarType::Real { start, .. } => start.is_some(),
            VarType::Integer { start, .. } => start.is_some(),
            VarType::Boolean { start } => start.is_some(),
            VarType::String { start } => start.is_some(),
        }
    }
}

/// One ScalarVariable of an FMU.
///
/// Value references are not written by hand: a variable's value reference is
/// its position among the variables of the same base type in the table (see
/// [`value_reference`]). The runtime and the XML use the same rule.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Variable {
    /// Unique variable name (flat naming convention).
    pub name: &'static str,
    /// Human readable description, with unit meaning and paper equation.
    pub description: &'static str,
    /// FMI causality.
    pub causality: Causality,
    /// FMI variability.
    pub variability: Variability,
    /// FMI initial; `None` means the attribute is omitted (inputs, independent).
    pub initial: Option<Initial>,
    /// Base type and type attributes.
    pub ty: VarType,
    /// For outputs: the inputs this output depends on directly at a
    /// communication point (`ModelStructure/Outputs/Unknown@dependencies`).
    /// Empty means no direct feedthrough (`dependencies=""`).
    pub depends_on: &'static [&'static str],
    /// For initial unknowns (outputs with `initial="calculated"`): the
    /// parameters and inputs whose values determine the initial value
    /// (`ModelStructure/InitialUnknowns/Unknown@dependencies`).
    pub initial_depends_on: &'static [&'static str],
    /// The initial value depends on every known (the `dependencies`
    /// attribute is omitted); overrides `initial_depends_on`.
    pub initial_depends_on_all: bool,
}

const REAL_NONE: VarType = VarType::Real {
    start: None,
    unit: None,
    display_unit: None,
    min: None,
    max: None,
};

impl Variable {
    const fn base(name: &'static str, description: &'static str, ty: VarType) -> Self {
        Variable {
            name,
            description,
            causality: Causality::Local,
            variability: Variability::Continuous,
            initial: None,
            ty,
            depends_on: &[],
            initial_depends_on: &[],
            initial_depends_on_all: false,
        }
    }

    /// The independent variable `time` [s].
    pub const fn independent(name: &'static str, description: &'static str) -> Self {
        let mut v = Self::base(name, description, REAL_NONE);
        v.causality = Causality::Independent;
        v.unit("s")
    }

    /// A continuous Real input with a start value (the value used until the
    /// master sets one).
    pub const fn real_input(name: &'static str, start: f64, description: &'static str) -> Self {
        let mut v = Self::base(name, description, REAL_NONE);
        v.causality = Causality::Input;
        v.start(start)
    }

    /// A Real input that changes only at communication points.
    pub const fn discrete_real_input(
        name: &'static str,
        start: f64,
        description: &'static str,
    ) -> Self {
        let mut v = Self::real_input(name, start, description);
        v.variability = Variability::Discrete;
        v
    }

    /// A continuous Real output computed by the FMU (`initial="calculated"`).
    pub const fn real_output(name: &'static str, description: &'static str) -> Self {
        let mut v = Self::base(name, description, REAL_NONE);
        v.causality = Causality::Output;
        v.initial = Some(Initial::Calculated);
        v
    }

    /// A Real output that changes only at communication points.
    pub const fn discrete_real_output(name: &'static str, description: &'static str) -> Self {
        let mut v = Self::real_output(name, description);
        v.variability = Variability::Discrete;
        v
    }

    /// An Integer output that changes only at communication points.
    pub const fn discrete_integer_output(name: &'static str, description: &'static str) -> Self {
        let mut v = Self::base(
            name,
            description,
            VarType::Integer {
                start: None,
                min: None,
                max: None,
            },
        );
        v.causality = Causality::Output;
        v.variability = Variability::Discrete;
        v.initial = Some(Initial::Calculated);
        v
    }

    /// A Boolean output that changes only at communication points.
    pub const fn discrete_boolean_output(name: &'static str, description: &'static str) -> Self {
        let mut v = Self::base(name, description, VarType::Boolean { start: None });
        v.causality = Causality::Output;
        v.variability = Variability::Discrete;
        v.initial = Some(Initial::Calculated);
        v
    }

    /// A Boolean input (Booleans change only at communication points).
    pub const fn discrete_boolean_input(
        name: &'static str,
        start: bool,
        description: &'static str,
    ) -> Self {
        let mut v = Self::base(name, description, VarType::Boolean { start: Some(start) });
        v.causality = Causality::Input;
        v.variability = Variability::Discrete;
        v
    }

    /// A fixed Real parameter (settable until the end of initialisation).
    pub const fn real_parameter(name: &'static str, start: f64, description: &'static str) -> Self {
        let mut v = Self::base(name, description, REAL_NONE);
        v.causality = Causality::Parameter;
        v.variability = Variability::Fixed;
        v.initial = Some(Initial::Exact);
        v.start(start)
    }

    /// A fixed Integer parameter.
    pub const fn integer_parameter(
        name: &'static str,
        start: i32,
        description: &'static str,
    ) -> Self {
        let mut v = Self::base(
            name,
            description,
            VarType::Integer {
                start: Some(start),
                min: None,
                max: None,
            },
        );
        v.causality = Causality::Parameter;
        v.variability = Variability::Fixed;
        v.initial = Some(Initial::Exact);
        v
    }

    /// A fixed Boolean parameter.
    pub const fn boolean_parameter(
        name: &'static str,
        start: bool,
        description: &'static str,
    ) -> Self {
        let mut v = Self::base(name, description, VarType::Boolean { start: Some(start) });
        v.causality = Causality::Parameter;
        v.variability = Variability::Fixed;
        v.initial = Some(Initial::Exact);
        v
    }

    /// A fixed String parameter.
    pub const fn string_parameter(
        name: &'static str,
        start: &'static str,
        description: &'static str,
    ) -> Self {
        let mut v = Self::base(name, description, VarType::String { start: Some(start) });
        v.causality = Causality::Parameter;
        v.variability = Variability::Fixed;
        v.initial = Some(Initial::Exact);
        v
    }

    /// Make a parameter tunable (settable between communication points).
    pub const fn tunable(mut self) -> Self {
        self.variability = Variability::Tunable;
        self
    }

    /// Set the Real start value.
    pub const fn start(mut self, value: f64) -> Self {
        if let VarType::Real {
            unit,
            display_unit,
            min,
            max,
            ..
        } = self.ty
        {
            self.ty = VarType::Real {
                start: Some(value),
                unit,
                display_unit,
                min,
                max,
            };
        }
        self
    }

    /// Set the unit of a Real variable.
    pub const fn unit(mut self, name: &'static str) -> Self {
        if let VarType::Real {
            start,
            display_unit,
            min,
            max,
            ..
        } = self.ty
        {
            self.ty = VarType::Real {
                start,
                unit: Some(name),
                display_unit,
                min,
                max,
            };
        }
        self
    }

    /// Set the display unit of a Real variable (must belong to its unit).
    pub const fn display(mut self, name: &'static str) -> Self {
        if let VarType::Real {
            start,
            unit,
            min,
            max,
            ..
        } = self.ty
        {
            self.ty = VarType::Real {
                start,
                unit,
                display_unit: Some(name),
                min,
                max,
            };
        }
        self
    }

    /// Set inclusive bounds of a Real variable; `fmi2SetReal` rejects values
    /// outside them.
    pub const fn range(mut self, lower: f64, upper: f64) -> Self {
        if let VarType::Real {
            start,
            unit,
            display_unit,
            ..
        } = self.ty
        {
            self.ty = VarType::Real {
                start,
                unit,
                display_unit,
                min: Some(lower),
                max: Some(upper),
            };
        }
        self
    }

    /// Set an inclusive lower bound of a Real variable.
    pub const fn min(mut self, lower: f64) -> Self {
        if let VarType::Real {
            start,
            unit,
            display_unit,
            max,
            ..
        } = self.ty
        {
            self.ty = VarType::Real {
                start,
                unit,
                display_unit,
                min: Some(lower),
                max,
            };
        }
        self
    }

    /// Set inclusive bounds of an Integer variable.
    pub const fn int_range(mut self, lower: i32, upper: i32) -> Self {
        if let VarType::Integer { start, .. } = self.ty {
            self.ty = VarType::Integer {
                start,
                min: Some(lower),
                max: Some(upper),
            };
        }
        self
    }

    /// Direct-feedthrough inputs of an output (default: none).
    pub const fn depends_on(mut self, names: &'static [&'static str]) -> Self {
        self.depends_on = names;
        self
    }

    /// Variables that determine the initial value of a calculated output.
    pub const fn initially_from(mut self, names: &'static [&'static str]) -> Self {
        self.initial_depends_on = names;
        self
    }

    /// The initial value depends on every input and exact parameter
    /// (InitialUnknowns entry without a `dependencies` attribute).
    pub const fn initially_from_all(mut self) -> Self {
        self.initial_depends_on_all = true;
        self
    }

    /// Whether the variable may be set by `fmi2Set*` at all (in some state).
    pub const fn is_settable(&self) -> bool {
        matches!(self.causality, Causality::Input)
            || (matches!(self.causality, Causality::Parameter)
                && !matches!(self.variability, Variability::Constant))
    }

    /// The effective `initial` value (explicit or the default of §2.2.7).
    pub const fn effective_initial(&self) -> Option<Initial> {
        if self.initial.is_some() {
            return self.initial;
        }
        match (self.causality, self.variability) {
            (Causality::Input, _) | (Causality::Independent, _) => None,
            (Causality::Parameter, _) => Some(Initial::Exact),
            (Causality::CalculatedParameter, _) => Some(Initial::Calculated),
            (_, Variability::Constant) => Some(Initial::Exact),
            _ => Some(Initial::Calculated),
        }
    }
}

const fn str_eq(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len() != b.len() {
        return false;
    }
    let mut i = 0;
    while i < a.len() {
        if a[i] != b[i] {
            return false;
        }
        i += 1;
    }
    true
}

/// Value reference of the variable at `index` in `table`: its position among
/// the variables of the same base type.
pub const fn value_reference(table: &[Variable], index: usize) -> u32 {
    let base = table[index].ty.base() as u8;
    let mut count = 0u32;
    let mut i = 0;
    while i < index {
        if table[i].ty.base() as u8 == base {
            count += 1;
        }
        i += 1;
    }
    count
}

/// Position of the variable called `name` in `table`, or `None`.
pub const fn index_of(table: &[Variable], name: &str) -> Option<usize> {
    let mut i = 0;
    while i < table.len() {
        if str_eq(table[i].name, name) {
            return Some(i);
        }
        i += 1;
    }
    None
}

/// Value reference of the variable called `name`, which must be of base type
/// `ty`. Meant for `const` items: a missing name or a wrong type is a
/// compile-time error.
#[allow(clippy::panic)] // evaluated in const items only: a panic is a compile error
pub const fn vr_of(table: &[Variable], name: &str, ty: BaseType) -> u32 {
    match index_of(table, name) {
        Some(i) => {
            if table[i].ty.base() as u8 != ty as u8 {
                panic!("variable has another base type");
            }
            value_reference(table, i)
        }
        None => panic!("no variable of that name in the table"),
    }
}

/// Number of variables of base type `ty` in `table`.
pub const fn count_of(table: &[Variable], ty: BaseType) -> usize {
    let mut n = 0;
    let mut i = 0;
    while i < table.len() {
        if table[i].ty.base() as u8 == ty as u8 {
            n += 1;
        }
        i += 1;
    }
    n
}

/// The number of entries in `parts` (the length of [`join`]'s result).
pub const fn total_len<T>(parts: &[&[T]]) -> usize {
    let mut n = 0;
    let mut i = 0;
    while i < parts.len() {
        n += parts[i].len();
        i += 1;
    }
    n
}

/// Join table parts (of variables, or of names) at compile time, with no
/// length written by hand: `const ALL: [Variable; total_len(PARTS)] =
/// join(PARTS);`.
pub const fn join<T: Copy, const N: usize>(parts: &[&[T]]) -> [T; N] {
    assert!(total_len(parts) == N, "join: N must be total_len(parts)");
    assert!(
        N > 0 && !parts[0].is_empty(),
        "join: the first part must not be empty"
    );
    let mut out = [parts[0][0]; N];
    let (mut k, mut i) = (0, 0);
    while i < parts.len() {
        let mut j = 0;
        while j < parts[i].len() {
            out[k] = parts[i][j];
            k += 1;
            j += 1;
        }
        i += 1;
    }
    out
}

/// Concatenate two tables at compile time:
/// `const T: [Variable; A + B] = concat(FIRST, SECOND);` (`C` must be `A + B`).
pub const fn concat<const A: usize, const B: usize, const C: usize>(
    first: [Variable; A],
    second: [Variable; B],
) -> [Variable; C] {
    assert!(A + B == C, "concat: C must equal A + B");
    assert!(A > 0, "concat: the first table must not be empty");
    let mut out = [first[0]; C];
    let mut i = 0;
    while i < A {
        out[i] = first[i];
        i += 1;
    }
    let mut j = 0;
    while j < B {
        out[A + j] = second[j];
        j += 1;
    }
    out
}
