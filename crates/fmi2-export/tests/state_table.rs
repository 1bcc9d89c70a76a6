//! The allowed-state table against FMI 2.0 §4.2.4 as transcribed in the
//! project's checklist (section B/C), written out independently here.

use fmi2_export::{Func, ModelState};

/// Legal states per function; letters as in the checklist:
/// I instantiated, N initMode, C stepComplete, P stepInProgress,
/// F stepFailed, X stepCanceled, T terminated, E error, Z fatal.
fn legal(func: Func) -> &'static str {
    match func {
        Func::SetDebugLogging => "INCPFXTE",
        // Freeing is accepted everywhere (documented leniency: never leak).
        Func::FreeInstance => "INCPFXTEZ",
        Func::SetupExperiment | Func::EnterInitializationMode => "I",
        Func::ExitInitializationMode => "N",
        Func::Terminate => "CF",
        Func::Reset => "INCFXTE",
        Func::GetReal | Func::GetInteger | Func::GetBoolean | Func::GetString => "NCFXTE",
        Func::SetReal | Func::SetInteger | Func::SetBoolean | Func::SetString => "INC",
        Func::GetFMUstate
        | Func::SetFMUstate
        | Func::FreeFMUstate
        | Func::SerializedFMUstateSize
        | Func::SerializeFMUstate
        | Func::DeSerializeFMUstate => "INCFXTE",
        Func::GetDirectionalDerivative => "NCFXTE",
        Func::SetRealInputDerivatives => "INC",
        Func::GetRealOutputDerivatives => "CFXTE",
        Func::DoStep => "C",
        Func::CancelStep => "P",
        Func::GetStatus
        | Func::GetRealStatus
        | Func::GetIntegerStatus
        | Func::GetBooleanStatus
        | Func::GetStringStatus => "CPFT",
    }
}

fn letter(s: ModelState) -> char {
    match s {
        ModelState::Instantiated => 'I',
        ModelState::InitializationMode => 'N',
        ModelState::StepComplete => 'C',
        ModelState::StepInProgress => 'P',
        ModelState::StepFailed => 'F',
        ModelState::StepCanceled => 'X',
        ModelState::Terminated => 'T',
        ModelState::Error => 'E',
        ModelState::Fatal => 'Z',
    }
}

#[test]
fn allowed_states_match_the_standard() {
    let mut checked = 0;
    for func in Func::ALL {
        for state in ModelState::ALL {
            let want = legal(func).contains(letter(state));
            assert_eq!(func.allowed_in(state), want, "{} in {state}", func.name());
            checked += 1;
        }
    }
    assert_eq!(checked, 31 * 9);
}

#[test]
fn nothing_but_free_is_allowed_in_fatal() {
    for func in Func::ALL {
        assert_eq!(
            func.allowed_in(ModelState::Fatal),
            func == Func::FreeInstance,
            "{}",
            func.name()
        );
    }
}
