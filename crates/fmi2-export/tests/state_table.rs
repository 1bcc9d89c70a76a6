//! The export layer's allowed-state table against the independent
//! transcription of FMI 2.0 §4.2.4 in `fmi2_testkit::table` (checklist
//! section C).

use fmi2_export::{Func, Mode};
use fmi2_testkit::table::{LEGAL, is_legal};

fn letter(s: Mode) -> char {
    match s {
        Mode::Instantiated => 'I',
        Mode::InitializationMode => 'N',
        Mode::StepComplete => 'C',
        Mode::StepInProgress => 'P',
        Mode::StepFailed => 'F',
        Mode::StepCanceled => 'X',
        Mode::Terminated => 'T',
        Mode::Error => 'E',
        Mode::Fatal => 'Z',
    }
}

#[test]
fn allowed_states_match_the_standard() {
    let mut checked = 0;
    for &func in Func::ALL {
        for state in Mode::ALL {
            let want = is_legal(func.name(), letter(state));
            assert_eq!(func.allowed_in(state), want, "{} in {state}", func.name());
            checked += 1;
        }
    }
    assert_eq!(checked, 31 * 9);
}

#[test]
fn both_tables_name_the_same_functions() {
    let mut ours: Vec<&str> = Func::ALL.iter().map(|f| f.name()).collect();
    let mut theirs: Vec<&str> = LEGAL.iter().map(|(n, _)| *n).collect();
    ours.sort_unstable();
    theirs.sort_unstable();
    assert_eq!(ours, theirs);
}

#[test]
fn nothing_but_free_is_allowed_in_fatal() {
    for &func in Func::ALL {
        assert_eq!(
            func.allowed_in(Mode::Fatal),
            func == Func::FreeInstance,
            "{}",
            func.name()
        );
    }
}
