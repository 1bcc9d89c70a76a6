//! One FMU instance and the semantics of every FMI 2.0 call, in safe Rust.
//! The C boundary (`ffi.rs`) turns pointers into slices and strings, the
//! guard (`guard.rs`) checks the state machine and catches panics; the
//! methods here may assume both.

use std::ffi::CStr;
use std::path::PathBuf;

use model_description::{BaseType, Causality, VarType, Variability};

use crate::logger::{Logger, Status};
use crate::model::{FmuModel, Setup, StepFailure};
use crate::snapshot::Snapshot;
use crate::state::Mode;
use crate::values::{Layout, ValueError, Values, check_integer, check_real, check_settable};

/// The marker at the head of a live instance of the FMU with GUID `guid`,
/// checked on every call: the state-handle marker (FNV-1a of the GUID) mixed
/// with "AUVFMI20", so that an instance of another FMU of the project, a
/// state handle, or a freed instance (whose marker is cleared) is refused.
pub(crate) const fn instance_magic(guid: &str) -> u64 {
    crate::snapshot::handle_magic(guid) ^ 0x4155_5646_4d49_3230
}

/// Relative tolerance for comparing `currentCommunicationPoint` with the
/// instance's time (absolute below 1 s).
pub const TIME_TOLERANCE: f64 = 1e-9;

/// An error of one call, without the function-name prefix.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FmiError {
    /// `Error` or `Fatal`.
    pub status: Status,
    /// What went wrong, naming the variable and the value.
    pub message: String,
}

/// A refused serialized FMU state is an `fmi2Error` with its text.
impl From<crate::snapshot::SnapshotError> for FmiError {
    fn from(e: crate::snapshot::SnapshotError) -> FmiError {
        FmiError::error(e.to_string())
    }
}

/// A refused value reference or value is an `fmi2Error` with its text.
impl From<ValueError> for FmiError {
    fn from(e: ValueError) -> FmiError {
        FmiError::error(e.to_string())
    }
}

impl FmiError {
    /// An `fmi2Error`.
    pub fn error(message: impl Into<String>) -> FmiError {
        FmiError {
            status: Status::Error,
            message: message.into(),
        }
    }
}

/// Result of a call body.
pub type CallResult = Result<Status, FmiError>;

/// Experiment set by `fmi2SetupExperiment`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Experiment {
    /// Start time [s].
    pub start_time: f64,
    /// Stop time [s], if defined.
    pub stop_time: Option<f64>,
    /// Tolerance, if defined (informative: the models are fixed-step).
    pub tolerance: Option<f64>,
}

impl Default for Experiment {
    fn default() -> Self {
        Experiment {
            start_time: 0.0,
            stop_time: None,
            tolerance: None,
        }
    }
}

/// One instance. `repr(C)` with the marker first, so that checking a
/// pointer reads its first 8 bytes only, whatever FMU it came from.
#[repr(C)]
pub struct Instance<M: FmuModel> {
    pub(crate) magic: u64,
    pub(crate) mode: Mode,
    pub(crate) logger: Logger,
    layout: Layout,
    values: Values,
    start_values: Values,
    experiment: Experiment,
    model: Option<M>,
    /// The model built for the outputs in Initialization Mode while they
    /// are current (`outputs_current`): what fmi2ExitInitializationMode
    /// would build again from the same values and experiment, so it is
    /// taken instead (a controller's construction is its dearest call).
    initial_model: Option<M>,
    time: f64,
    last_successful_time: f64,
    outputs_current: bool,
    terminate_requested: bool,
    resource_dir: Option<PathBuf>,
    /// The C strings of the last `fmi2GetString`.
    strings_out: Vec<std::ffi::CString>,
    /// The last communication step size (its bits) and its [`model_step`]:
    /// masters mostly repeat one step size, and the rounding is a libm call.
    step_grid: (u64, f64),
    /// Test-only: the entry point that panics (instance name `panic@<fmi2Function>`).
    #[cfg(feature = "fault-injection")]
    pub(crate) inject_panic_in: Option<crate::state::Func>,
}

/// The smallest communication step size accepted, in seconds: the time
/// resolution of the step grid of [`model_step`]. Smaller steps (including
/// subnormal ones) are refused with `fmi2Error`.
pub const MIN_STEP_SIZE: f64 = 1e-9;

/// The largest time a step may end at [s]: 2^53 ns (about 104 days), the
/// last time at which the 1 ns step grid is exact in an f64. A longer step
/// is discarded (the master may retry with a shorter one).
pub const MAX_TIME: f64 = 9_007_199.254_740_992;

/// The step size the model integrates: `h` rounded to whole nanoseconds for
/// `1 ns <= h <= 1e6 s` (unchanged outside).
///
/// Masters compute step sizes differently (`h`, `t_(k+1) - t_k` from integer
/// nanoseconds as OSP libcosim does, ...) and differ in the last bits; the
/// controller's sliding-mode observer turns such differences into visible
/// ones. On a 1 ns grid every master that means the same step passes the
/// same `h` to the model, and co-simulations agree bit for bit. The change
/// of `h` is at most 0.5 ns.
pub fn model_step(h: f64) -> f64 {
    if (MIN_STEP_SIZE..=1e6).contains(&h) {
        (h * 1e9).round() / 1e9
    } else {
        h
    }
}

fn within(a: f64, b: f64, scale: f64) -> bool {
    (a - b).abs() <= TIME_TOLERANCE * scale.abs().max(1.0)
}

impl<M: FmuModel> Instance<M> {
    /// A fresh instance in state Instantiated.
    pub fn new(logger: Logger, resource_dir: Option<PathBuf>) -> Instance<M> {
        let table = M::INFO.variables;
        let values = Values::from_table(table);
        #[cfg(feature = "fault-injection")]
        let inject_panic_in = logger.instance_name().strip_prefix("panic@").and_then(|f| {
            crate::state::Func::ALL
                .iter()
                .copied()
                .find(|func| func.name() == f)
        });
        Instance {
            magic: const { instance_magic(M::GUID) },
            mode: Mode::Instantiated,
            logger,
            layout: Layout::new(table),
            start_values: values.clone(),
            values,
            experiment: Experiment::default(),
            model: None,
            initial_model: None,
            time: 0.0,
            last_successful_time: 0.0,
            outputs_current: false,
            terminate_requested: false,
            resource_dir,
            strings_out: Vec::new(),
            // NaN is refused before the cache is read, so this never matches.
            step_grid: (f64::NAN.to_bits(), f64::NAN),
            #[cfg(feature = "fault-injection")]
            inject_panic_in,
        }
    }

    /// Current state.
    pub fn state(&self) -> Mode {
        self.mode
    }

    /// The logger (for the guard and tests).
    pub fn logger(&self) -> &Logger {
        &self.logger
    }

    /// Current value store.
    pub fn values(&self) -> &Values {
        &self.values
    }

    /// What the model is initialised from besides the values.
    fn setup(&self) -> Setup<'_> {
        Setup {
            start_time: self.experiment.start_time,
            resources: self.resource_dir.as_deref(),
        }
    }

    /// The resource directory given at instantiation, if it was a file URI.
    pub fn resource_dir(&self) -> Option<&std::path::Path> {
        self.resource_dir.as_deref()
    }

    /// Current simulation time [s].
    pub fn time(&self) -> f64 {
        self.time
    }

    // ---- life cycle -------------------------------------------------------

    /// `fmi2SetDebugLogging`.
    pub fn set_debug_logging(&mut self, on: bool, names: &[&CStr]) -> CallResult {
        self.logger
            .set_debug_logging(on, names)
            .map(|()| Status::Ok)
            .map_err(|e| FmiError::error(e.to_string()))
    }

    /// `fmi2SetupExperiment`.
    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> CallResult {
        if !start_time.is_finite() {
            return Err(FmiError::error(format!(
                "startTime = {start_time} is not finite"
            )));
        }
        if let Some(stop) = stop_time
            && !(stop.is_finite() && stop >= start_time)
        {
            return Err(FmiError::error(format!(
                "stopTime = {stop} must be finite and >= startTime = {start_time}"
            )));
        }
        let tolerance = tolerance.filter(|t| t.is_finite() && *t > 0.0);
        self.experiment = Experiment {
            start_time,
            stop_time,
            tolerance,
        };
        self.logger.event(&format!(
            "fmi2SetupExperiment: startTime = {start_time}, stopTime = {}, tolerance = {} \
             (fixed-step model: tolerance is informative)",
            stop_time.map_or("undefined".into(), |s| s.to_string()),
            tolerance.map_or("undefined".into(), |s| s.to_string()),
        ));
        Ok(Status::Ok)
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization_mode(&mut self) -> CallResult {
        self.time = self.experiment.start_time;
        self.last_successful_time = self.time;
        self.outputs_current = false;
        self.initial_model = None;
        self.mode = Mode::InitializationMode;
        Ok(Status::Ok)
    }

    /// `fmi2ExitInitializationMode`: build the model and compute outputs.
    pub fn exit_initialization_mode(&mut self) -> CallResult {
        let model = match self.initial_model.take() {
            Some(model) if self.outputs_current => model,
            _ => M::initialize(&self.values, &self.setup())
                .map_err(|e| FmiError::error(e.to_string()))?,
        };
        model.write_outputs(&mut self.values);
        self.model = Some(model);
        self.outputs_current = true;
        self.mode = Mode::StepComplete;
        self.logger.event(&format!(
            "fmi2ExitInitializationMode: initialised at t = {}",
            self.time
        ));
        Ok(Status::Ok)
    }

    /// `fmi2Terminate`.
    pub fn terminate(&mut self) -> CallResult {
        self.mode = Mode::Terminated;
        self.logger
            .event(&format!("fmi2Terminate: terminated at t = {}", self.time));
        Ok(Status::Ok)
    }

    /// `fmi2Reset`: back to Instantiated with every start value restored and
    /// the experiment forgotten; logger settings and resources are kept.
    pub fn reset(&mut self) -> CallResult {
        self.values = self.start_values.clone();
        self.experiment = Experiment::default();
        self.model = None;
        self.initial_model = None;
        self.time = 0.0;
        self.last_successful_time = 0.0;
        self.outputs_current = false;
        self.terminate_requested = false;
        self.mode = Mode::Instantiated;
        self.logger.event("fmi2Reset: start values restored");
        Ok(Status::Ok)
    }

    // ---- get / set ----------------------------------------------------------

    /// Recompute outputs in Initialization Mode if a parameter or input
    /// changed since they were last computed.
    fn refresh_initial_outputs(&mut self) -> Result<(), FmiError> {
        if self.mode == Mode::InitializationMode && !self.outputs_current {
            let model = M::initialize(&self.values, &self.setup()).map_err(|e| {
                FmiError::error(format!(
                    "cannot evaluate outputs in Initialization Mode: {e}"
                ))
            })?;
            model.write_outputs(&mut self.values);
            self.initial_model = Some(model);
            self.outputs_current = true;
        }
        Ok(())
    }

    /// Check that every value reference is known; returns whether any of
    /// them is computed by the model (an output, a local or a calculated
    /// parameter), i.e. whether Initialization-Mode outputs must be current.
    fn check_known(&self, ty: BaseType, vrs: &[u32]) -> Result<bool, FmiError> {
        let mut computed = false;
        for &vr in vrs {
            let variable = self.layout.lookup(ty, vr)?;
            computed |= matches!(
                variable.causality,
                Causality::Output | Causality::Local | Causality::CalculatedParameter
            );
        }
        Ok(computed)
    }

    /// Whether a Get of `vrs` (of a type with `count` variables) needs no
    /// per-variable lookup: every value reference known and the outputs
    /// current (always outside Initialization Mode).
    fn outputs_plain(&self, vrs: &[u32], count: usize) -> bool {
        (self.outputs_current || self.mode != Mode::InitializationMode)
            && vrs.iter().all(|&vr| (vr as usize) < count)
    }

    /// `fmi2GetReal`.
    pub fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> CallResult {
        // The common case (outputs current, every value reference known)
        // needs no per-variable lookup; anything else takes the checks, which
        // give the same values or the message.
        let plain = self.outputs_plain(vrs, self.values.real.len());
        if !plain && self.check_known(BaseType::Real, vrs)? {
            self.refresh_initial_outputs()?;
        }
        for (slot, &vr) in out.iter_mut().zip(vrs) {
            *slot = self.values.real[vr as usize];
        }
        Ok(Status::Ok)
    }

    /// `fmi2GetInteger`.
    pub fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> CallResult {
        let plain = self.outputs_plain(vrs, self.values.integer.len());
        if !plain && self.check_known(BaseType::Integer, vrs)? {
            self.refresh_initial_outputs()?;
        }
        for (slot, &vr) in out.iter_mut().zip(vrs) {
            *slot = self.values.integer[vr as usize];
        }
        Ok(Status::Ok)
    }

    /// `fmi2GetBoolean`: writes 1 or 0 (`fmi2Boolean` is a C int).
    pub fn get_boolean(&mut self, vrs: &[u32], out: &mut [i32]) -> CallResult {
        let plain = self.outputs_plain(vrs, self.values.boolean.len());
        if !plain && self.check_known(BaseType::Boolean, vrs)? {
            self.refresh_initial_outputs()?;
        }
        for (slot, &vr) in out.iter_mut().zip(vrs) {
            *slot = i32::from(self.values.boolean[vr as usize]);
        }
        Ok(Status::Ok)
    }

    /// `fmi2GetString`: the values as C strings in [`Instance::strings_out`],
    /// which the instance keeps until the next `fmi2GetString` (FMI 2.0
    /// §2.1.7: valid at least until the next call on the instance).
    pub fn get_string(&mut self, vrs: &[u32]) -> CallResult {
        if self.check_known(BaseType::String, vrs)? {
            self.refresh_initial_outputs()?;
        }
        let mut out = Vec::with_capacity(vrs.len());
        for &vr in vrs {
            let text = self.values.string(vr);
            // Values come from the table and from fmi2SetString (C
            // strings), so they hold no NUL; say so if one ever does.
            out.push(std::ffi::CString::new(text).map_err(|_| {
                FmiError::error(format!("String value reference {vr} holds a NUL byte"))
            })?);
        }
        self.strings_out = out;
        Ok(Status::Ok)
    }

    /// The strings of the last `fmi2GetString`, in its order.
    pub fn strings_out(&self) -> &[std::ffi::CString] {
        &self.strings_out
    }

    /// Validate a whole Set batch before anything is written: every value
    /// reference known, listed once, settable in this state, value legal.
    fn check_set_batch<T: Copy>(
        &self,
        ty: BaseType,
        vrs: &[u32],
        values: &[T],
        check_value: impl Fn(&model_description::Variable, T) -> Result<(), ValueError>,
    ) -> Result<bool, FmiError> {
        let mut tunable_touched = false;
        for (k, (&vr, &value)) in vrs.iter().zip(values).enumerate() {
            let var = self.layout.lookup(ty, vr)?;
            if vrs[..k].contains(&vr) {
                return Err(FmiError::error(format!(
                    "value reference {vr} ('{}') is listed more than once; nothing stored",
                    var.name
                )));
            }
            check_settable(var, self.mode)
                .map_err(|m| FmiError::error(format!("{m} (vr {vr}); nothing stored")))?;
            check_value(var, value)
                .map_err(|m| FmiError::error(format!("{m} (vr {vr}); nothing stored")))?;
            tunable_touched |=
                var.causality == Causality::Parameter && var.variability == Variability::Tunable;
        }
        Ok(tunable_touched)
    }

    /// After a batch is stored: the model told of a tunable parameter's
    /// change (`previous`: the values before the batch, kept only when the
    /// batch touched one), and restored if it refuses the change.
    fn after_set(&mut self, previous: Option<Values>, changed: bool) -> CallResult {
        if !changed {
            // In Initialization Mode every value set equals the one held
            // (bit for bit): the outputs computed from them are still
            // current. (Outside it `changed` is not looked for.)
            return Ok(Status::Ok);
        }
        self.outputs_current = false;
        self.initial_model = None;
        if let Some(previous) = previous
            && self.mode == Mode::StepComplete
            && let Some(model) = self.model.as_mut()
            && let Err(e) = model.tunables_changed(&self.values)
        {
            self.values = previous;
            return Err(FmiError::error(format!(
                "tunable parameter change rejected, previous values kept: {e}"
            )));
        }
        Ok(Status::Ok)
    }

    /// `fmi2SetReal`: atomic; a non-finite or out-of-range value rejects the
    /// whole batch.
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> CallResult {
        // Inputs (what a master sets every step) pass `plain_real_inputs`:
        // the checks of `check_set_batch` reduced to range comparisons, never
        // a tunable parameter. Anything else goes through the full checks.
        let tunable = !self.layout.plain_real_inputs(vrs, values)
            && self.check_set_batch(BaseType::Real, vrs, values, check_real)?;
        let previous = tunable.then(|| self.values.clone());
        let changed = self.mode != Mode::InitializationMode
            || vrs
                .iter()
                .zip(values)
                .any(|(&vr, &value)| self.values.real[vr as usize].to_bits() != value.to_bits());
        for (&vr, &value) in vrs.iter().zip(values) {
            self.values.real[vr as usize] = value;
        }
        self.after_set(previous, changed)
    }

    /// `fmi2SetInteger`.
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> CallResult {
        let tunable = self.check_set_batch(BaseType::Integer, vrs, values, check_integer)?;
        let previous = tunable.then(|| self.values.clone());
        let changed = self.mode != Mode::InitializationMode
            || vrs
                .iter()
                .zip(values)
                .any(|(&vr, &value)| self.values.integer[vr as usize] != value);
        for (&vr, &value) in vrs.iter().zip(values) {
            self.values.integer[vr as usize] = value;
        }
        self.after_set(previous, changed)
    }

    /// `fmi2SetBoolean`.
    /// Any nonzero `fmi2Boolean` is true.
    pub fn set_boolean(&mut self, vrs: &[u32], values: &[i32]) -> CallResult {
        let tunable = !self.layout.plain_boolean_inputs(vrs, values)
            && self.check_set_batch(BaseType::Boolean, vrs, values, |_, _| Ok(()))?;
        let previous = tunable.then(|| self.values.clone());
        let changed = self.mode != Mode::InitializationMode
            || vrs
                .iter()
                .zip(values)
                .any(|(&vr, &value)| self.values.boolean[vr as usize] != (value != 0));
        for (&vr, &value) in vrs.iter().zip(values) {
            self.values.boolean[vr as usize] = value != 0;
        }
        self.after_set(previous, changed)
    }

    /// Whether `vr` is a String variable settable now (checked by
    /// `fmi2SetString` before it reads the value for it).
    pub fn check_string_target(&self, vr: u32) -> Result<(), FmiError> {
        let var = self.layout.lookup(BaseType::String, vr)?;
        check_settable(var, self.mode)
            .map_err(|m| FmiError::error(format!("{m} (vr {vr}); nothing stored")))
    }

    /// `fmi2SetString`: atomic, like the other types.
    pub fn set_string(&mut self, vrs: &[u32], values: &[&str]) -> CallResult {
        let tunable = self.check_set_batch(BaseType::String, vrs, values, |_, _| Ok(()))?;
        let previous = tunable.then(|| self.values.clone());
        for (&vr, &value) in vrs.iter().zip(values) {
            self.values.set_string(vr, value);
        }
        // Always a change: a String may name a file whose contents changed.
        self.after_set(previous, true)
    }

    // ---- stepping -----------------------------------------------------------

    /// `fmi2DoStep`.
    pub fn do_step(&mut self, tc: f64, h: f64) -> CallResult {
        if !(h.is_finite() && h > 0.0) {
            return Err(FmiError::error(format!(
                "communicationStepSize = {h:e} must be finite and > 0"
            )));
        }
        if !tc.is_finite() {
            return Err(FmiError::error(format!(
                "currentCommunicationPoint = {tc} is not finite"
            )));
        }
        if !within(tc, self.time, self.time) {
            return Err(FmiError::error(format!(
                "expected currentCommunicationPoint = {:.17} but was {tc:.17}",
                self.time
            )));
        }
        if h < MIN_STEP_SIZE {
            return Err(FmiError::error(format!(
                "communicationStepSize = {h:e} is below the 1 ns time resolution of this FMU"
            )));
        }
        let t_end = tc + h;
        if t_end == tc {
            return Err(FmiError::error(format!(
                "communicationStepSize = {h:e} is too small to advance time t = {tc:e}"
            )));
        }
        if let Some(stop) = self.experiment.stop_time
            && t_end > stop
            && !within(t_end, stop, stop)
        {
            return Err(FmiError::error(format!(
                "step from t = {tc} by h = {h} ends at {t_end}, after stopTime = {stop}"
            )));
        }
        let Some(model) = self.model.as_mut() else {
            return Err(FmiError::error("internal error: no model in StepComplete"));
        };
        let outcome = if t_end.abs() > MAX_TIME {
            Err(StepFailure::Discard(format!(
                "the step would end at t = {t_end:e} s, beyond {MAX_TIME:e} s (2^53 ns), where \
                 the 1 ns time grid of this FMU is lost"
            )))
        } else {
            if self.step_grid.0 != h.to_bits() {
                self.step_grid = (h.to_bits(), model_step(h));
            }
            model.do_step(&self.values, tc, self.step_grid.1, &self.logger)
        };
        match outcome {
            Ok(report) => {
                model.write_outputs(&mut self.values);
                self.time = t_end;
                self.last_successful_time = t_end;
                for text in &report.events {
                    self.logger
                        .event(&format!("fmi2DoStep: step from t = {tc}: {text}"));
                }
                for text in &report.warnings {
                    self.logger.status(
                        Status::Warning,
                        &format!("fmi2DoStep: step from t = {tc}: {text}"),
                    );
                }
                Ok(if report.warnings.is_empty() {
                    Status::Ok
                } else {
                    Status::Warning
                })
            }
            Err(StepFailure::Discard(message)) => {
                self.logger.status(
                    Status::Discard,
                    &format!(
                        "fmi2DoStep: step from t = {tc} by h = {h} discarded: {message}; \
                         state kept at t = {tc}"
                    ),
                );
                self.mode = Mode::StepFailed;
                self.terminate_requested = true;
                self.last_successful_time = tc;
                Ok(Status::Discard)
            }
            Err(StepFailure::Error(message)) => Err(FmiError::error(message)),
        }
    }

    /// `fmi2GetStatus`: nothing is ever pending (synchronous FMU), so
    /// `fmi2DoStepStatus` and `fmi2PendingStatus` give `fmi2Discard`.
    pub fn get_status(&mut self, kind: u32) -> Result<(Status, Status), FmiError> {
        use fmi_sys::fmi2 as sys;
        match kind {
            sys::fmi2StatusKind_fmi2DoStepStatus | sys::fmi2StatusKind_fmi2PendingStatus => {
                Ok((Status::Discard, Status::Ok))
            }
            other => Err(FmiError::error(format!(
                "status kind {} is not an fmi2Status kind (use fmi2DoStepStatus or \
                 fmi2PendingStatus)",
                // fmi2StatusKind is a C enum (an int): show what the host passed.
                other as i32
            ))),
        }
    }

    /// `fmi2GetRealStatus`: `fmi2LastSuccessfulTime`.
    pub fn get_real_status(&mut self, kind: u32) -> Result<f64, FmiError> {
        use fmi_sys::fmi2 as sys;
        match kind {
            sys::fmi2StatusKind_fmi2LastSuccessfulTime => Ok(self.last_successful_time),
            other => Err(FmiError::error(format!(
                "status kind {} has no Real value (only fmi2LastSuccessfulTime)",
                // fmi2StatusKind is a C enum (an int): show what the host passed.
                other as i32
            ))),
        }
    }

    /// `fmi2GetBooleanStatus`: `fmi2Terminated` (true after a discarded step:
    /// the FMU cannot continue from there).
    pub fn get_boolean_status(&mut self, kind: u32) -> Result<bool, FmiError> {
        use fmi_sys::fmi2 as sys;
        match kind {
            sys::fmi2StatusKind_fmi2Terminated => Ok(self.terminate_requested),
            other => Err(FmiError::error(format!(
                "status kind {} has no Boolean value (only fmi2Terminated)",
                // fmi2StatusKind is a C enum (an int): show what the host passed.
                other as i32
            ))),
        }
    }

    /// `fmi2GetIntegerStatus`: FMI 2.0 defines no Integer status.
    pub fn get_integer_status(&mut self, kind: u32) -> CallResult {
        Err(FmiError::error(format!(
            "status kind {} has no Integer value (FMI 2.0 defines none)",
            kind as i32
        )))
    }

    /// `fmi2GetStringStatus`: `fmi2PendingStatus` gives `fmi2Discard`
    /// (nothing pending).
    pub fn get_string_status(&mut self, kind: u32) -> CallResult {
        use fmi_sys::fmi2 as sys;
        match kind {
            sys::fmi2StatusKind_fmi2PendingStatus => Ok(Status::Discard),
            other => Err(FmiError::error(format!(
                "status kind {} has no String value (only fmi2PendingStatus)",
                // fmi2StatusKind is a C enum (an int): show what the host passed.
                other as i32
            ))),
        }
    }

    // ---- FMU state -----------------------------------------------------------

    /// A snapshot of everything that determines the instance's future.
    pub fn snapshot(&self) -> Snapshot<M> {
        Snapshot {
            mode: self.mode,
            time: self.time,
            last_successful_time: self.last_successful_time,
            outputs_current: self.outputs_current,
            terminate_requested: self.terminate_requested,
            experiment: self.experiment,
            values: self.values.clone(),
            model: self.model.clone(),
        }
    }

    /// Whether `s` fits this FMU: value counts of the table, finite Reals,
    /// a model exactly when the mode needs one, the model's own check.
    pub fn check_snapshot(&self, s: &Snapshot<M>) -> Result<(), FmiError> {
        for ty in [BaseType::Real, BaseType::Integer, BaseType::Boolean] {
            let (have, want) = (s.values.count_of(ty), self.layout.count(ty));
            if have != want {
                return Err(FmiError::error(format!(
                    "FMU state has {have} {} values, this FMU has {want}",
                    ty.as_str()
                )));
            }
        }
        if let Some(bad) = s.values.real.iter().position(|x| !x.is_finite()) {
            let name = self
                .layout
                .variable(BaseType::Real, bad as u32)
                .map_or("?", |v| v.name);
            return Err(FmiError::error(format!(
                "FMU state: value of '{name}' is not finite"
            )));
        }
        if ![s.time, s.last_successful_time]
            .iter()
            .all(|t| t.is_finite())
        {
            return Err(FmiError::error("FMU state: time is not finite"));
        }
        let needs_model = matches!(
            s.mode,
            Mode::StepComplete | Mode::StepFailed | Mode::Terminated
        );
        if needs_model && s.model.is_none() {
            return Err(FmiError::error(format!(
                "FMU state in mode {} carries no model",
                s.mode
            )));
        }
        if matches!(s.mode, Mode::StepInProgress | Mode::Fatal) {
            return Err(FmiError::error(format!(
                "FMU state in mode {} cannot be restored",
                s.mode
            )));
        }
        if let Some(m) = &s.model {
            m.check_restored(&s.values)
                .map_err(|e| FmiError::error(format!("FMU state: {e}")))?;
        }
        Ok(())
    }

    /// Continue from `s` (checked first): `fmi2SetFMUstate`.
    pub fn restore(&mut self, s: &Snapshot<M>) -> CallResult {
        self.check_snapshot(s)?;
        self.mode = s.mode;
        self.time = s.time;
        self.last_successful_time = s.last_successful_time;
        self.outputs_current = s.outputs_current;
        self.terminate_requested = s.terminate_requested;
        self.experiment = s.experiment;
        self.values = s.values.clone();
        self.model = s.model.clone();
        self.initial_model = None;
        self.logger.event(&format!(
            "fmi2SetFMUstate: restored mode {} at t = {}",
            self.mode, self.time
        ));
        Ok(Status::Ok)
    }

    /// Unsupported optional functions: an error naming the capability flag.
    pub fn unsupported(&mut self, what: &str) -> CallResult {
        Err(FmiError::error(format!("not supported: {what}")))
    }

    /// The table's variable of `ty` at `vr` (for tests and diagnostics).
    pub fn variable(&self, ty: BaseType, vr: u32) -> Option<&'static model_description::Variable> {
        self.layout.variable(ty, vr)
    }

    /// Start value of a Real variable (for tests).
    pub fn real_start(&self, vr: u32) -> Option<f64> {
        match self.layout.variable(BaseType::Real, vr)?.ty {
            VarType::Real { start, .. } => start,
            _ => None,
        }
    }
}

impl Values {
    /// Number of values of base type `ty`.
    pub fn count_of(&self, ty: BaseType) -> usize {
        match ty {
            BaseType::Real => self.real.len(),
            BaseType::Integer => self.integer.len(),
            BaseType::Boolean => self.boolean.len(),
            BaseType::String => self.string.len(),
        }
    }
}
