//! What an FMU crate implements: its table, its GUID and four hooks. No FMI
//! C types appear here.

use model_description::FmuInfo;

use crate::logger::Logger;
use crate::values::Values;

/// Why a model cannot be initialised or restored. The export layer adds the
/// function name, logs the `Display` text and returns `fmi2Error`; the
/// model's own errors stay typed until then.
#[derive(Debug)]
pub enum ModelError {
    /// The model's own error (its parameters or inputs cannot build it),
    /// with what the FMU adds (e.g. the parameters that differ from their
    /// defaults; may be empty).
    Model {
        /// The model crate's error.
        source: Box<dyn std::error::Error + Send + Sync>,
        /// Appended to its text.
        context: String,
    },
    /// Two parameters out of order: `lower` must not exceed `upper`.
    Order {
        /// The lower bound's name and value.
        lower: (&'static str, f64),
        /// The upper bound's name and value.
        upper: (&'static str, f64),
    },
    /// An input that must be available at initialisation is not.
    MissingAtStart {
        /// The input.
        name: &'static str,
        /// Why it is needed.
        why: &'static str,
    },
    /// A restored FMU state does not fit the instance's parameter values.
    Mismatch(&'static str),
    /// A restored state holds a value that is not finite.
    NotFinite(&'static str),
    /// A restored state is outside what the model can run from.
    StateOutOfBounds {
        /// The state's name.
        name: &'static str,
        /// Its value.
        value: f64,
        /// The bound on its magnitude.
        bound: f64,
    },
}

impl ModelError {
    /// The model crate's error `e`, with nothing added.
    pub fn model(e: impl std::error::Error + Send + Sync + 'static) -> ModelError {
        ModelError::Model {
            source: Box::new(e),
            context: String::new(),
        }
    }
}

impl std::fmt::Display for ModelError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ModelError::Model { source, context } => write!(f, "{source}{context}"),
            ModelError::Order {
                lower: (a, x),
                upper: (b, y),
            } => write!(f, "{a} = {x} is greater than {b} = {y}"),
            ModelError::MissingAtStart { name, why } => {
                write!(f, "{name} = false at initialization: {why}")
            }
            ModelError::Mismatch(what) => write!(f, "{what} does not match its parameter values"),
            ModelError::NotFinite(what) => write!(f, "{what} is not finite"),
            ModelError::StateOutOfBounds { name, value, bound } => {
                write!(
                    f,
                    "state {name} = {value:e} is outside |{name}| <= {bound:e}"
                )
            }
        }
    }
}

impl std::error::Error for ModelError {}

/// What a model is built from besides its values.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Setup<'a> {
    /// The experiment's start time [s].
    pub start_time: f64,
    /// The FMU's `resources/` directory, when the importer's
    /// `fmuResourceLocation` was a file URI.
    pub resources: Option<&'a std::path::Path>,
}

impl Setup<'_> {
    /// A start at `start_time` without a resource directory.
    pub const fn at(start_time: f64) -> Setup<'static> {
        Setup {
            start_time,
            resources: None,
        }
    }
}

/// A completed step and what the user should know of it.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct StepReport {
    /// Recoveries (each logged as `fmi2Warning` in category
    /// `logStatusWarning`, prefixed with the function and the time; the
    /// call then returns `fmi2Warning`).
    pub warnings: Vec<String>,
    /// Designed events worth a line in the log (category `logEvents`).
    pub events: Vec<String>,
}

impl StepReport {
    /// A step with nothing to report.
    pub const fn plain() -> StepReport {
        StepReport {
            warnings: Vec::new(),
            events: Vec::new(),
        }
    }
}

/// How a step failed.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum StepFailure {
    /// The step could not be completed but the instance is intact: it keeps
    /// its state at the start of the step (`fmi2Discard`, state StepFailed).
    Discard(String),
    /// The instance cannot continue (`fmi2Error`).
    Error(String),
}

/// An FMI 2.0 Co-Simulation model.
///
/// The export layer owns a [`Values`] store built from `INFO.variables`; it
/// checks every `fmi2Set*` against the table (causality, variability, state,
/// finiteness, bounds) before the model ever sees a value.
///
/// The model is plain data (`Clone`, serde): an FMU state is a copy of it,
/// and a serialised FMU state its bincode encoding.
pub trait FmuModel:
    Sized + Clone + serde::Serialize + serde::de::DeserializeOwned + 'static
{
    /// The variable table and FMU metadata (the same `const` that `build.rs`
    /// turned into `modelDescription.xml`).
    const INFO: &'static FmuInfo;
    /// The GUID that `build.rs` computed from the generated XML.
    const GUID: &'static str;

    /// Build the model from the parameter and input values at the end of
    /// initialisation (and, in Initialization Mode, to evaluate outputs).
    fn initialize(values: &Values, setup: &Setup) -> Result<Self, ModelError>;

    /// Write the outputs (and any calculated values) into `values`.
    fn write_outputs(&self, values: &mut Values);

    /// Advance from `t` to `t + h` with the inputs currently in `values`.
    /// `t` and `h` have been checked: finite, `h > 0`, `t` equal to the end of
    /// the previous step; `h` is the master's step rounded to whole
    /// nanoseconds ([`crate::model_step`]). On failure the model must keep its
    /// state from before the call.
    fn do_step(
        &mut self,
        values: &Values,
        t: f64,
        h: f64,
        log: &Logger,
    ) -> Result<StepReport, StepFailure>;

    /// A tunable parameter was set in Step Mode; `values` holds the new
    /// values. On error the export layer restores the previous values.
    fn tunables_changed(&mut self, values: &Values) -> Result<(), ModelError> {
        let _ = values;
        Ok(())
    }

    /// Check a model decoded from a serialised FMU state (after its checksum
    /// matched) before it replaces the instance's model.
    fn check_restored(&self, values: &Values) -> Result<(), ModelError> {
        let _ = values;
        Ok(())
    }
}
