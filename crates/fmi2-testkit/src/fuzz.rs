//! Call-sequence fuzzing: proptest draws random sequences of FMI calls with
//! random arguments, runs them through the exported C functions, and checks
//! every returned status, and at the end the state the FMU reports, against
//! an oracle built from the independent state table of [`crate::table`] and
//! the variable table (causality, variability, ranges).
//!
//! The oracle tracks the state letter, the time the next `fmi2DoStep` must
//! start at, the stop time, and the FMU states saved by the host (each with
//! the state and time it holds). Where the outcome depends on the model, not
//! on the call sequence, the oracle accepts both documented outcomes:
//! `fmi2ExitInitializationMode` and `fmi2GetReal` of a computed variable in
//! Initialization Mode may fail (`fmi2Error`) for parameter values the
//! model refuses, and a step may be discarded (`fmi2Discard`, e.g. a
//! runaway). Everything else must match exactly.
//!
//! Budget: `FMI_FUZZ_CASES` sequences per FMU (default
//! [`DEFAULT_CASES`]), seeded by `FMI_FUZZ_SEED` (default fixed, so CI is
//! reproducible); `scripts/fuzz.sh` runs the dedicated 100,000-sequence
//! campaign in release mode.

use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestCaseError, TestRng, TestRunner};

use model_description::{BaseType, Causality, VarType, Variability, Variable, value_reference};

use crate::Host;
use crate::api::{DISCARD, ERROR, Instance, OK, State};
use crate::conformance::Subject;
use crate::state_machine::{DISCARDED_STEP, call, legal_outcome, probe_state};
use crate::table::{LEGAL, is_legal, state_name};

/// Sequences per FMU when `FMI_FUZZ_CASES` is not set (the CI budget).
pub const DEFAULT_CASES: u32 = 300;

/// Longest drawn sequence.
pub const MAX_LEN: usize = 40;

/// A communication point relative to the expected one.
#[derive(Clone, Copy, Debug)]
pub enum Point {
    /// The time the FMU expects.
    Expected,
    /// Off by this much (never within the tolerance).
    Off(f64),
}

/// One drawn call.
#[derive(Clone, Debug)]
pub enum Action {
    /// `fmi2SetupExperiment(start, stop)`.
    Setup {
        /// `startTime` [s].
        start: f64,
        /// `stopTime` [s], if defined.
        stop: Option<f64>,
    },
    /// `fmi2EnterInitializationMode`.
    EnterInit,
    /// `fmi2ExitInitializationMode`.
    ExitInit,
    /// `fmi2DoStep(point, h)`.
    DoStep {
        /// `currentCommunicationPoint`.
        point: Point,
        /// `communicationStepSize` [s].
        h: f64,
    },
    /// `fmi2SetReal` of variable `pick` (modulo the Real count plus a few
    /// unknown references) to `value`; twice in one batch when `twice`.
    SetReal {
        /// Variable index (modulo the Reals plus unknown references).
        pick: usize,
        /// The value.
        value: RealValue,
        /// The same reference twice in one batch.
        twice: bool,
    },
    /// `fmi2GetReal` of the picked variables.
    GetReal {
        /// Variable indices.
        picks: Vec<usize>,
    },
    /// `fmi2SetInteger` of variable `pick` to `value`.
    SetInteger {
        /// Variable index.
        pick: usize,
        /// The value.
        value: i32,
    },
    /// `fmi2SetBoolean` of variable `pick` to `value` (any int; nonzero is true).
    SetBoolean {
        /// Variable index.
        pick: usize,
        /// The value.
        value: i32,
    },
    /// `fmi2GetFMUstate` into a new handle.
    SaveState,
    /// `fmi2GetFMUstate` into saved handle `pick` (overwrites it).
    OverwriteState {
        /// Index among the saved handles (modulo their number).
        pick: usize,
    },
    /// `fmi2SetFMUstate` of saved handle `pick`.
    RestoreState {
        /// Index among the saved handles.
        pick: usize,
    },
    /// `fmi2FreeFMUstate` of saved handle `pick`.
    FreeState {
        /// Index among the saved handles.
        pick: usize,
    },
    /// Serialise saved handle `pick` and deserialise it into a new handle.
    Roundtrip {
        /// Index among the saved handles.
        pick: usize,
    },
    /// `fmi2Terminate`.
    Terminate,
    /// `fmi2Reset`.
    Reset,
    /// `fmi2FreeInstance` (after freeing every saved handle), then a new instance.
    Reinstantiate,
    /// Any other function of [`LEGAL`], by index, with valid arguments.
    Other(usize),
    /// The call a well-behaved master makes next in the current state
    /// (setup, enter, exit, a 10 ms step, terminate after a discard, reset
    /// after terminate or an error), so that sequences reach deep states.
    Advance,
}

/// A Real value to set: relative to the start value, or a special one.
#[derive(Clone, Copy, Debug)]
pub enum RealValue {
    /// `start * factor` (or `factor - 1` for a zero start).
    Scaled(f64),
    /// A value given as is (NaN, infinities, huge, subnormal, ...).
    Raw(f64),
}

fn special_real() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(1e308),
        Just(-1e308),
        Just(-0.0),
        Just(f64::MIN_POSITIVE / 4.0),
        -1e3..1e3f64,
    ]
}

fn step_size() -> impl Strategy<Value = f64> {
    prop_oneof![
        6 => Just(0.01),
        3 => 1e-3..0.5f64,
        1 => prop_oneof![
            Just(0.0),
            Just(-1.0),
            Just(f64::NAN),
            Just(f64::INFINITY),
            Just(1e-300),
            Just(DISCARDED_STEP),
        ],
    ]
}

fn action() -> impl Strategy<Value = Action> {
    let others: Vec<usize> = (0..LEGAL.len())
        .filter(|&k| {
            ![
                "fmi2FreeInstance",
                "fmi2SetupExperiment",
                "fmi2EnterInitializationMode",
                "fmi2ExitInitializationMode",
                "fmi2DoStep",
                "fmi2Terminate",
                "fmi2Reset",
                "fmi2GetReal",
                "fmi2SetReal",
                "fmi2SetInteger",
                "fmi2SetBoolean",
            ]
            .contains(&LEGAL[k].0)
        })
        .collect();
    prop_oneof![
        3 => (prop_oneof![Just(0.0), 0.0..100.0f64], proptest::option::of(0.05..5.0f64))
            .prop_map(|(start, span)| Action::Setup { start, stop: span.map(|s| start + s) }),
        3 => Just(Action::EnterInit),
        3 => Just(Action::ExitInit),
        10 => (
            prop_oneof![
                9 => Just(Point::Expected),
                1 => prop_oneof![Just(-1.0), Just(0.5), Just(1e-6)].prop_map(Point::Off),
            ],
            step_size(),
        )
            .prop_map(|(point, h)| Action::DoStep { point, h }),
        5 => (
            any::<usize>(),
            prop_oneof![
                4 => (0.9..1.1f64).prop_map(RealValue::Scaled),
                1 => special_real().prop_map(RealValue::Raw),
            ],
            proptest::bool::weighted(0.05),
        )
            .prop_map(|(pick, value, twice)| Action::SetReal { pick, value, twice }),
        4 => proptest::collection::vec(any::<usize>(), 0..4)
            .prop_map(|picks| Action::GetReal { picks }),
        1 => (any::<usize>(), prop_oneof![Just(0), Just(1), Just(-1), Just(7), any::<i32>()])
            .prop_map(|(pick, value)| Action::SetInteger { pick, value }),
        1 => (any::<usize>(), prop_oneof![Just(0), Just(1), Just(2), Just(-1)])
            .prop_map(|(pick, value)| Action::SetBoolean { pick, value }),
        2 => Just(Action::SaveState),
        1 => any::<usize>().prop_map(|pick| Action::OverwriteState { pick }),
        2 => any::<usize>().prop_map(|pick| Action::RestoreState { pick }),
        1 => any::<usize>().prop_map(|pick| Action::FreeState { pick }),
        1 => any::<usize>().prop_map(|pick| Action::Roundtrip { pick }),
        2 => Just(Action::Terminate),
        2 => Just(Action::Reset),
        1 => Just(Action::Reinstantiate),
        3 => proptest::sample::select(others).prop_map(Action::Other),
        25 => Just(Action::Advance),
    ]
}

/// What the oracle knows about the instance.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Mode {
    letter: char,
    /// Where the next `fmi2DoStep` must start.
    time: f64,
    /// `stopTime` of the experiment, if any.
    stop: Option<f64>,
    /// `startTime` set by `fmi2SetupExperiment`.
    start: f64,
    /// Whether `fmi2SetupExperiment` was called since instantiation or reset.
    set_up: bool,
}

impl Mode {
    const FRESH: Mode = Mode {
        letter: 'I',
        time: 0.0,
        stop: None,
        start: 0.0,
        set_up: false,
    };
}

/// The statuses the oracle accepts for a call, and the mode after each.
struct Expect {
    outcomes: Vec<(u32, Mode)>,
    /// A fragment the error message must contain (illegal calls).
    message: Option<String>,
}

impl Expect {
    fn one(status: u32, mode: Mode) -> Expect {
        Expect {
            outcomes: vec![(status, mode)],
            message: None,
        }
    }
    fn error(mode: Mode) -> Expect {
        Expect::one(
            ERROR,
            Mode {
                letter: 'E',
                ..mode
            },
        )
    }
    fn or(mut self, status: u32, mode: Mode) -> Expect {
        self.outcomes.push((status, mode));
        self
    }
}

fn vars_of(table: &[Variable], ty: BaseType) -> Vec<(u32, &Variable)> {
    table
        .iter()
        .enumerate()
        .filter(|(_, v)| v.ty.base() == ty)
        .map(|(k, v)| (value_reference(table, k), v))
        .collect()
}

/// Settable in a state, from FMI 2.0 §2.2.7 (not from the export layer).
fn settable(v: &Variable, letter: char) -> bool {
    match (v.causality, v.variability) {
        (_, Variability::Constant) => false,
        (Causality::Input, _) => true,
        (Causality::Parameter, Variability::Tunable) => true,
        (Causality::Parameter, Variability::Fixed) => matches!(letter, 'I' | 'N'),
        _ => false,
    }
}

fn computed(v: &Variable) -> bool {
    matches!(
        v.causality,
        Causality::Output | Causality::Local | Causality::CalculatedParameter
    )
}

/// One fuzzing session against one FMU.
struct Session<'a, 's> {
    s: &'s Subject<'a>,
    host: &'s Host,
    f: Instance<'a>,
    mode: Mode,
    saved: Vec<(State, Mode)>,
    reals: Vec<(u32, &'a Variable)>,
    integers: Vec<(u32, &'a Variable)>,
    booleans: Vec<(u32, &'a Variable)>,
}

/// Value references that no variable has.
const UNKNOWN: [u32; 2] = [9_999, u32::MAX];

fn pick_vr<'v>(vars: &[(u32, &'v Variable)], pick: usize) -> (u32, Option<&'v Variable>) {
    let n = vars.len() + UNKNOWN.len();
    let k = pick % n;
    match vars.get(k) {
        Some(&(vr, v)) => (vr, Some(v)),
        None => (UNKNOWN[k - vars.len()], None),
    }
}

impl<'a, 's> Session<'a, 's> {
    fn new(s: &'s Subject<'a>, host: &'s Host) -> Session<'a, 's> {
        Session {
            s,
            host,
            f: Instance::new(s.api, host, "fuzz", s.guid),
            mode: Mode::FRESH,
            saved: Vec::new(),
            reals: vars_of(s.variables, BaseType::Real),
            integers: vars_of(s.variables, BaseType::Integer),
            booleans: vars_of(s.variables, BaseType::Boolean),
        }
    }

    fn illegal(&self, function: &str) -> Expect {
        Expect {
            message: Some(format!(
                "{function}: illegal call sequence: not allowed in state {}",
                state_name(self.mode.letter)
            )),
            ..Expect::error(self.mode)
        }
    }

    /// Run one action; returns the function name, the status and the oracle.
    fn run(&mut self, action: &Action) -> (&'static str, u32, Expect) {
        let m = self.mode;
        let ok = |letter: char| Mode { letter, ..m };
        macro_rules! guarded {
            ($name:literal, $expect:expr, $call:expr) => {{
                let expect = if is_legal($name, m.letter) {
                    $expect
                } else {
                    self.illegal($name)
                };
                let status = $call;
                ($name, status, expect)
            }};
        }
        match action {
            Action::Setup { start, stop } => guarded!(
                "fmi2SetupExperiment",
                Expect::one(
                    OK,
                    Mode {
                        letter: 'I',
                        time: *start,
                        start: *start,
                        stop: *stop,
                        set_up: true,
                    }
                ),
                self.f.setup(*start, *stop)
            ),
            Action::EnterInit => guarded!(
                "fmi2EnterInitializationMode",
                Expect::one(
                    OK,
                    Mode {
                        letter: 'N',
                        time: m.start,
                        ..m
                    }
                ),
                self.f.enter_init()
            ),
            Action::ExitInit => guarded!(
                "fmi2ExitInitializationMode",
                Expect::one(OK, ok('C')).or(ERROR, ok('E')),
                self.f.exit_init()
            ),
            Action::DoStep { point, h } => {
                let tc = match point {
                    Point::Expected => m.time,
                    Point::Off(d) => m.time + d,
                };
                let expect = {
                    let t_end = tc + h;
                    let past_stop = m.stop.is_some_and(|s| t_end > s + 1e-9 * s.abs().max(1.0));
                    if !(h.is_finite() && *h >= 1e-9) || matches!(point, Point::Off(_)) || past_stop
                    {
                        Expect::error(m)
                    } else if *h == DISCARDED_STEP {
                        Expect::one(DISCARD, ok('F'))
                    } else {
                        Expect::one(
                            OK,
                            Mode {
                                letter: 'C',
                                time: t_end,
                                ..m
                            },
                        )
                        .or(DISCARD, ok('F'))
                    }
                };
                guarded!("fmi2DoStep", expect, self.f.do_step(tc, *h))
            }
            Action::SetReal { pick, value, twice } => {
                let (vr, var) = pick_vr(&self.reals, *pick);
                let v = match (value, var.map(|v| v.ty)) {
                    (RealValue::Scaled(k), Some(VarType::Real { start: Some(s), .. })) => {
                        if s == 0.0 { k - 1.0 } else { s * k }
                    }
                    (RealValue::Scaled(k), _) => *k,
                    (RealValue::Raw(x), _) => *x,
                };
                let expect = match var {
                    Some(var) if !*twice && settable(var, m.letter) && real_ok(var, v) => {
                        let tunable = var.causality == Causality::Parameter
                            && var.variability == Variability::Tunable
                            && m.letter == 'C';
                        let e = Expect::one(OK, m);
                        if tunable { e.or(ERROR, ok('E')) } else { e }
                    }
                    _ => Expect::error(m),
                };
                let (vrs, vals) = if *twice {
                    (vec![vr, vr], vec![v, v])
                } else {
                    (vec![vr], vec![v])
                };
                guarded!("fmi2SetReal", expect, self.f.set_real(&vrs, &vals))
            }
            Action::GetReal { picks } => {
                let chosen: Vec<(u32, Option<&Variable>)> =
                    picks.iter().map(|p| pick_vr(&self.reals, *p)).collect();
                let expect = if chosen.iter().any(|(_, v)| v.is_none()) {
                    Expect::error(m)
                } else if m.letter == 'N' && chosen.iter().any(|(_, v)| v.is_some_and(computed)) {
                    Expect::one(OK, m).or(ERROR, ok('E'))
                } else {
                    Expect::one(OK, m)
                };
                let vrs: Vec<u32> = chosen.iter().map(|(vr, _)| *vr).collect();
                guarded!("fmi2GetReal", expect, self.f.get_real(&vrs).0)
            }
            Action::SetInteger { pick, value } => {
                let (vr, var) = pick_vr(&self.integers, *pick);
                let expect = match var {
                    Some(var) if settable(var, m.letter) && integer_ok(var, *value) => {
                        Expect::one(OK, m)
                    }
                    _ => Expect::error(m),
                };
                guarded!(
                    "fmi2SetInteger",
                    expect,
                    self.f.set_integer(&[vr], &[*value])
                )
            }
            Action::SetBoolean { pick, value } => {
                let (vr, var) = pick_vr(&self.booleans, *pick);
                let expect = match var {
                    Some(var) if settable(var, m.letter) => Expect::one(OK, m),
                    _ => Expect::error(m),
                };
                guarded!(
                    "fmi2SetBoolean",
                    expect,
                    self.f.set_boolean(&[vr], &[*value])
                )
            }
            Action::SaveState => {
                let legal = is_legal("fmi2GetFMUstate", m.letter);
                let (status, handle) = self.f.get_state();
                if legal && status == OK {
                    self.saved.push((handle, m));
                }
                let expect = if legal {
                    Expect::one(OK, m)
                } else {
                    self.illegal("fmi2GetFMUstate")
                };
                ("fmi2GetFMUstate", status, expect)
            }
            Action::OverwriteState { pick } => self.with_saved(*pick, |session, k| {
                let legal = is_legal("fmi2GetFMUstate", m.letter);
                let status = session.f.get_state_into(&mut session.saved[k].0);
                if legal && status == OK {
                    session.saved[k].1 = m;
                }
                let expect = if legal {
                    Expect::one(OK, m)
                } else {
                    session.illegal("fmi2GetFMUstate")
                };
                ("fmi2GetFMUstate", status, expect)
            }),
            Action::RestoreState { pick } => self.with_saved(*pick, |session, k| {
                let (handle, held) = session.saved[k];
                let expect = if is_legal("fmi2SetFMUstate", m.letter) {
                    Expect::one(OK, held)
                } else {
                    session.illegal("fmi2SetFMUstate")
                };
                ("fmi2SetFMUstate", session.f.set_state(handle), expect)
            }),
            Action::FreeState { pick } => self.with_saved(*pick, |session, k| {
                let legal = is_legal("fmi2FreeFMUstate", m.letter);
                let mut handle = session.saved[k].0;
                let status = session.f.free_state(&mut handle);
                if status == OK {
                    session.saved.remove(k);
                }
                let expect = if legal {
                    Expect::one(OK, m)
                } else {
                    session.illegal("fmi2FreeFMUstate")
                };
                ("fmi2FreeFMUstate", status, expect)
            }),
            Action::Roundtrip { pick } => self.with_saved(*pick, |session, k| {
                let (handle, held) = session.saved[k];
                let legal = is_legal("fmi2SerializeFMUstate", m.letter);
                let (status, blob) = session.f.serialize(handle);
                if !legal || status != OK {
                    let expect = if legal {
                        Expect::one(OK, m)
                    } else {
                        session.illegal("fmi2SerializedFMUstateSize")
                    };
                    return ("fmi2SerializeFMUstate", status, expect);
                }
                let (status, back) = session.f.deserialize(&blob);
                if status == OK {
                    session.saved.push((back, held));
                }
                ("fmi2DeSerializeFMUstate", status, Expect::one(OK, m))
            }),
            Action::Terminate => guarded!(
                "fmi2Terminate",
                Expect::one(OK, ok('T')),
                self.f.terminate()
            ),
            Action::Reset => guarded!("fmi2Reset", Expect::one(OK, Mode::FRESH), self.f.reset()),
            Action::Reinstantiate => {
                self.free_saved();
                self.f = Instance::new(self.s.api, self.host, "fuzz", self.s.guid);
                ("fmi2Instantiate", OK, Expect::one(OK, Mode::FRESH))
            }
            Action::Advance => {
                let next = match m.letter {
                    'I' if !m.set_up => Action::Setup {
                        start: 0.0,
                        stop: None,
                    },
                    'I' => Action::EnterInit,
                    'N' => Action::ExitInit,
                    'C' => Action::DoStep {
                        point: Point::Expected,
                        h: 0.01,
                    },
                    'F' => Action::Terminate,
                    _ => Action::Reset,
                };
                self.run(&next)
            }
            Action::Other(k) => {
                let function = LEGAL[*k].0;
                let expect = if is_legal(function, m.letter) {
                    let (status, letter, _) = legal_outcome(function, m.letter);
                    Expect::one(status, ok(letter))
                } else {
                    self.illegal(function)
                };
                (function, call(&self.f, self.s, function, m.time), expect)
            }
        }
    }

    /// Run `body` with the index of saved handle `pick`, or do nothing (a
    /// harmless `fmi2GetReal` with no variables) when none is saved.
    fn with_saved(
        &mut self,
        pick: usize,
        body: impl FnOnce(&mut Self, usize) -> (&'static str, u32, Expect),
    ) -> (&'static str, u32, Expect) {
        if self.saved.is_empty() {
            return self.run(&Action::GetReal { picks: vec![] });
        }
        let k = pick % self.saved.len();
        body(self, k)
    }

    /// Free every saved handle (legal in every reachable state).
    fn free_saved(&mut self) {
        for (mut handle, _) in self.saved.drain(..) {
            assert_eq!(self.f.free_state(&mut handle), OK);
        }
    }
}

fn real_ok(v: &Variable, x: f64) -> bool {
    let VarType::Real { min, max, .. } = v.ty else {
        return false;
    };
    x.is_finite() && min.is_none_or(|lo| x >= lo) && max.is_none_or(|hi| x <= hi)
}

fn integer_ok(v: &Variable, x: i32) -> bool {
    let VarType::Integer { min, max, .. } = v.ty else {
        return false;
    };
    min.is_none_or(|lo| x >= lo) && max.is_none_or(|hi| x <= hi)
}

/// Counts over a fuzzing run.
#[derive(Clone, Copy, Debug, Default)]
pub struct Stats {
    /// Sequences run.
    pub sequences: u64,
    /// Calls made.
    pub calls: u64,
    /// Calls the table says are illegal (each refused as it should be).
    pub illegal: u64,
    /// Calls by returned status: OK, Warning, Discard, Error.
    pub by_status: [u64; 4],
}

/// Run one sequence; an `Err` describes the first disagreement.
pub fn run_sequence(s: &Subject, actions: &[Action]) -> Result<(), TestCaseError> {
    run_counted(s, actions, &mut Stats::default())
}

fn run_counted(s: &Subject, actions: &[Action], stats: &mut Stats) -> Result<(), TestCaseError> {
    stats.sequences += 1;
    let host = Host::new();
    let mut session = Session::new(s, &host);
    let mut trace = Vec::new();
    for action in actions {
        host.take();
        let before = session.mode;
        let (function, status, expect) = session.run(action);
        let messages = host.take();
        stats.calls += 1;
        stats.illegal += u64::from(expect.message.is_some());
        if let Some(n) = stats.by_status.get_mut(status as usize) {
            *n += 1;
        }
        trace.push(format!("{action:?} in {} -> {status}", before.letter));
        let context = || format!("{}\nmessages: {messages:?}", trace.join("\n"));
        let Some(&(_, after)) = expect.outcomes.iter().find(|(st, _)| *st == status) else {
            return Err(TestCaseError::fail(format!(
                "{function}: status {status}, the table allows {:?}\n{}",
                expect
                    .outcomes
                    .iter()
                    .map(|(st, _)| *st)
                    .collect::<Vec<_>>(),
                context()
            )));
        };
        if let Some(want) = &expect.message
            && !messages
                .iter()
                .any(|m| m.status == ERROR && m.text == *want)
        {
            return Err(TestCaseError::fail(format!(
                "missing '{want}'\n{}",
                context()
            )));
        }
        if messages.iter().any(|m| m.text.contains("panic")) {
            return Err(TestCaseError::fail(format!(
                "a panic was caught\n{}",
                context()
            )));
        }
        session.mode = after;
    }
    let expected = state_name(session.mode.letter);
    session.free_saved();
    let reported = probe_state(&session.f, &host);
    prop_assert_eq!(
        reported.as_str(),
        expected,
        "final state\n{}",
        trace.join("\n")
    );
    Ok(())
}

/// Number of sequences from `FMI_FUZZ_CASES`.
pub fn budget() -> u32 {
    std::env::var("FMI_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(DEFAULT_CASES)
}

/// The fuzzing test body: `budget()` random sequences, each checked by
/// [`run_sequence`]; panics with the shrunk failing sequence.
pub fn call_sequences_agree_with_the_table(s: Subject) {
    let seed: u64 = std::env::var("FMI_FUZZ_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(0x5eed_f312);
    let mut seed_bytes = [0u8; 32];
    seed_bytes[..8].copy_from_slice(&seed.to_le_bytes());
    let config = Config {
        cases: budget(),
        failure_persistence: None,
        ..Config::default()
    };
    let mut runner = TestRunner::new_with_rng(
        config,
        TestRng::from_seed(RngAlgorithm::ChaCha, &seed_bytes),
    );
    let strategy = proptest::collection::vec(action(), 1..=MAX_LEN);
    let stats = std::cell::RefCell::new(Stats::default());
    if let Err(e) = runner.run(&strategy, |actions| {
        run_counted(&s, &actions, &mut stats.borrow_mut())
    }) {
        panic!("call-sequence fuzzing (seed {seed}): {e}");
    }
    let stats = stats.into_inner();
    println!("call-sequence fuzzing (seed {seed}): {stats:?}");
    assert!(stats.sequences >= u64::from(budget()));
    let [ok, _, discard, error] = stats.by_status;
    assert!(budget() < 50 || (stats.illegal > 0 && ok > 0 && discard > 0 && error > 0));
}
