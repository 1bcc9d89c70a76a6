//! The Co-Simulation state machine of FMI 2.0 §4.2.4 (checklist section C):
//! which function may be called in which state.

use std::fmt;

/// Instance states. `S` (no instance) is not a state of an instance: an
/// instance exists from `fmi2Instantiate` to `fmi2FreeInstance`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum Mode {
    /// After `fmi2Instantiate` or `fmi2Reset` (I).
    Instantiated,
    /// Between `fmi2EnterInitializationMode` and `fmi2ExitInitializationMode` (N).
    InitializationMode,
    /// Ready for `fmi2DoStep` (C).
    StepComplete,
    /// An asynchronous step is running (P); never entered by these FMUs.
    StepInProgress,
    /// `fmi2DoStep` returned `fmi2Discard` (F).
    StepFailed,
    /// A step was cancelled (X); never entered by these FMUs.
    StepCanceled,
    /// After `fmi2Terminate` (T).
    Terminated,
    /// A call returned `fmi2Error` (E).
    Error,
    /// A call returned `fmi2Fatal` (Z).
    Fatal,
}

impl Mode {
    /// All states, for exhaustive tests.
    pub const ALL: [Mode; 9] = [
        Mode::Instantiated,
        Mode::InitializationMode,
        Mode::StepComplete,
        Mode::StepInProgress,
        Mode::StepFailed,
        Mode::StepCanceled,
        Mode::Terminated,
        Mode::Error,
        Mode::Fatal,
    ];

    #[inline]
    const fn bit(self) -> u16 {
        1 << (self as u16)
    }

    /// Name used in messages.
    pub const fn name(self) -> &'static str {
        match self {
            Mode::Instantiated => "Instantiated",
            Mode::InitializationMode => "InitializationMode",
            Mode::StepComplete => "StepComplete",
            Mode::StepInProgress => "StepInProgress",
            Mode::StepFailed => "StepFailed",
            Mode::StepCanceled => "StepCanceled",
            Mode::Terminated => "Terminated",
            Mode::Error => "Error",
            Mode::Fatal => "Fatal",
        }
    }
}

impl fmt::Display for Mode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

use Mode as S;

const fn mask(states: &[Mode]) -> u16 {
    let mut m = 0;
    let mut i = 0;
    while i < states.len() {
        m |= states[i].bit();
        i += 1;
    }
    m
}

/// The one list of the FMI 2.0 functions that take an instance: the enum,
/// [`Func::ALL`] and each function's exported name (`fmi2` + the variant)
/// come from it.
macro_rules! functions {
    ($($variant:ident),* $(,)?) => {
        /// Every FMI 2.0 function that takes an instance.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        #[allow(missing_docs)]
        pub enum Func {
            $($variant),*
        }

        impl Func {
            /// Every function, for exhaustive tests.
            pub const ALL: &'static [Func] = &[$(Func::$variant),*];

            /// The exported C name.
            pub const fn name(self) -> &'static str {
                match self {
                    $(Func::$variant => concat!("fmi2", stringify!($variant))),*
                }
            }
        }
    };
}

functions!(
    SetDebugLogging,
    FreeInstance,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    GetReal,
    GetInteger,
    GetBoolean,
    GetString,
    SetReal,
    SetInteger,
    SetBoolean,
    SetString,
    GetFMUstate,
    SetFMUstate,
    FreeFMUstate,
    SerializedFMUstateSize,
    SerializeFMUstate,
    DeSerializeFMUstate,
    GetDirectionalDerivative,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    CancelStep,
    GetStatus,
    GetRealStatus,
    GetIntegerStatus,
    GetBooleanStatus,
    GetStringStatus,
);

const GET: u16 = mask(&[
    S::InitializationMode,
    S::StepComplete,
    S::StepFailed,
    S::StepCanceled,
    S::Terminated,
    S::Error,
]);
const SET: u16 = mask(&[S::Instantiated, S::InitializationMode, S::StepComplete]);
const STATE_FNS: u16 = mask(&[
    S::Instantiated,
    S::InitializationMode,
    S::StepComplete,
    S::StepFailed,
    S::StepCanceled,
    S::Terminated,
    S::Error,
]);
const STATUS: u16 = mask(&[
    S::StepComplete,
    S::StepInProgress,
    S::StepFailed,
    S::Terminated,
]);

impl Func {
    /// The set of states in which the function may be called (§4.2.4).
    #[inline]
    const fn allowed_mask(self) -> u16 {
        match self {
            Func::SetDebugLogging => mask(&[
                S::Instantiated,
                S::InitializationMode,
                S::StepComplete,
                S::StepInProgress,
                S::StepFailed,
                S::StepCanceled,
                S::Terminated,
                S::Error,
            ]),
            // Freeing is always safe for these FMUs; the standard lists every
            // state but P and Z, and refusing there would only leak memory.
            Func::FreeInstance => u16::MAX,
            Func::SetupExperiment | Func::EnterInitializationMode => mask(&[S::Instantiated]),
            Func::ExitInitializationMode => mask(&[S::InitializationMode]),
            Func::Terminate => mask(&[S::StepComplete, S::StepFailed]),
            Func::Reset => STATE_FNS,
            Func::GetReal | Func::GetInteger | Func::GetBoolean | Func::GetString => GET,
            Func::SetReal | Func::SetInteger | Func::SetBoolean | Func::SetString => SET,
            Func::GetFMUstate
            | Func::SetFMUstate
            | Func::FreeFMUstate
            | Func::SerializedFMUstateSize
            | Func::SerializeFMUstate
            | Func::DeSerializeFMUstate => STATE_FNS,
            Func::GetDirectionalDerivative => mask(&[
                S::InitializationMode,
                S::StepComplete,
                S::StepFailed,
                S::StepCanceled,
                S::Terminated,
                S::Error,
            ]),
            Func::SetRealInputDerivatives => {
                mask(&[S::Instantiated, S::InitializationMode, S::StepComplete])
            }
            Func::GetRealOutputDerivatives => mask(&[
                S::StepComplete,
                S::StepFailed,
                S::StepCanceled,
                S::Terminated,
                S::Error,
            ]),
            Func::DoStep => mask(&[S::StepComplete]),
            Func::CancelStep => mask(&[S::StepInProgress]),
            Func::GetStatus
            | Func::GetRealStatus
            | Func::GetIntegerStatus
            | Func::GetBooleanStatus
            | Func::GetStringStatus => STATUS,
        }
    }

    /// Whether the function may be called in `state`.
    #[inline]
    pub const fn allowed_in(self, state: Mode) -> bool {
        self.allowed_mask() & state.bit() != 0
    }
}
