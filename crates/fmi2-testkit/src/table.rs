//! The FMI 2.0 Co-Simulation state machine (§4.2.4) as the project's
//! checklist transcribes it (section C), written out here independently of
//! the export layer's own table so that tests compare two transcriptions.
//!
//! Letters: I instantiated, N initMode, C stepComplete, P stepInProgress,
//! F stepFailed, X stepCanceled, T terminated, E error, Z fatal.

/// Every FMI 2.0 function that takes an instance, by its C name, with the
/// states in which it may be called.
pub const LEGAL: [(&str, &str); 31] = [
    ("fmi2SetDebugLogging", "INCPFXTE"),
    // The standard lists every state but P and Z; these FMUs also accept it
    // there (documented leniency: refusing would only leak memory).
    ("fmi2FreeInstance", "INCPFXTEZ"),
    ("fmi2SetupExperiment", "I"),
    ("fmi2EnterInitializationMode", "I"),
    ("fmi2ExitInitializationMode", "N"),
    ("fmi2Terminate", "CF"),
    ("fmi2Reset", "INCFXTE"),
    ("fmi2GetReal", "NCFXTE"),
    ("fmi2GetInteger", "NCFXTE"),
    ("fmi2GetBoolean", "NCFXTE"),
    ("fmi2GetString", "NCFXTE"),
    ("fmi2SetReal", "INC"),
    ("fmi2SetInteger", "INC"),
    ("fmi2SetBoolean", "INC"),
    ("fmi2SetString", "INC"),
    ("fmi2GetFMUstate", "INCFXTE"),
    ("fmi2SetFMUstate", "INCFXTE"),
    ("fmi2FreeFMUstate", "INCFXTE"),
    ("fmi2SerializedFMUstateSize", "INCFXTE"),
    ("fmi2SerializeFMUstate", "INCFXTE"),
    ("fmi2DeSerializeFMUstate", "INCFXTE"),
    ("fmi2GetDirectionalDerivative", "NCFXTE"),
    ("fmi2SetRealInputDerivatives", "INC"),
    ("fmi2GetRealOutputDerivatives", "CFXTE"),
    ("fmi2DoStep", "C"),
    ("fmi2CancelStep", "P"),
    ("fmi2GetStatus", "CPFT"),
    ("fmi2GetRealStatus", "CPFT"),
    ("fmi2GetIntegerStatus", "CPFT"),
    ("fmi2GetBooleanStatus", "CPFT"),
    ("fmi2GetStringStatus", "CPFT"),
];

/// The states an instance of a synchronous FMU can reach. P and X need an
/// asynchronous step (`fmi2DoStep` never returns `fmi2Pending`), and Z
/// needs an `fmi2Fatal`, which these FMUs never return (no call can corrupt
/// an instance beyond what `fmi2Reset` repairs).
pub const REACHABLE: [char; 6] = ['I', 'N', 'C', 'F', 'T', 'E'];

/// Whether `function` may be called in the state with letter `state`.
///
/// # Panics
/// For a name that is not in [`LEGAL`] (a typo in a test).
pub fn is_legal(function: &str, state: char) -> bool {
    LEGAL
        .iter()
        .find(|(name, _)| *name == function)
        .map(|(_, letters)| letters.contains(state))
        .unwrap_or_else(|| panic!("{function} is not an FMI 2.0 instance function"))
}

/// The state name the FMUs use in their messages, for a letter.
///
/// # Panics
/// For a letter that is not a state.
pub fn state_name(letter: char) -> &'static str {
    match letter {
        'I' => "Instantiated",
        'N' => "InitializationMode",
        'C' => "StepComplete",
        'P' => "StepInProgress",
        'F' => "StepFailed",
        'X' => "StepCanceled",
        'T' => "Terminated",
        'E' => "Error",
        'Z' => "Fatal",
        other => panic!("{other} is not a state letter"),
    }
}
