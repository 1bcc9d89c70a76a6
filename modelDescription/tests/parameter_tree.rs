//! A parameter tree expanded both ways, `parameter_tree::parameter_structs!`
//! (the structs and the default) and `model_description::parameter_tree!`
//! (the FMI rows, value references, reader and writer), on every kind of
//! item of the grammar; and the same table with one row added, which is all
//! that adding a parameter takes.

use model_description::{BaseType, ValueSink, ValueSource, VarType, Variable, parameter_tree};

/// A type used twice with other defaults and names (declared outside the
/// tables, as a funnel shape or a sensor channel is).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shape {
    /// Width.
    pub width: f64,
    /// Decay.
    pub decay: f64,
}

impl Shape {
    const WIDE: Shape = Shape {
        width: 9.0,
        decay: 0.5,
    };
}

/// A parameter set of its own table, included by the one below.
macro_rules! motor_table {
    ($callback:path, { $($head:tt)* }) => {
        $callback! { { $($head)* }
            /// A motor.
            #[derive(Clone, Copy, Debug, PartialEq)]
            pub struct Motor {
                /// Time constant.
                tau: f64 = 0.2 => real tau "Time constant" .unit("s").min(0.0);
                /// Highest speed [rev/s].
                n_max: f64 = 25.0 => real rpm_max x 60.0 "Highest speed" .unit("rpm");
            }
            /// A small motor.
            pub const SMALL;
        }
    };
}

/// The test table, with `$extra` rows appended to its top-level struct.
macro_rules! gains_table {
    ($callback:path, { $($head:tt)* } $($extra:tt)*) => {
        $callback! { { $($head)* }
            /// Every setting.
            #[derive(Clone, Copy, Debug, PartialEq)]
            pub struct Gains {
                /// A gain.
                k: f64 = 0.5 => real k "A gain" .min(0.0);
                /// A loop declared here.
                inner: /// The inner loop.
                    #[derive(Clone, Copy, Debug, PartialEq)]
                    struct Inner {
                    /// Its switch.
                    on: bool = true => boolean inner_on "Inner loop on";
                    /// Its shape.
                    shape: Shape {
                        width = 1.0 => real width_inner "Inner width" .unit("m");
                        decay = 0.1 => real decay_inner "Inner decay" .unit("1/s");
                    }
                }
                /// Weights, given out of order.
                weights: [f64; 3] {
                    [2] = 3.0 => real w2 "Third weight";
                    [0] = 1.0 => real w0 "First weight";
                    [1] = 2.0 => real w1 "Second weight";
                }
                /// Two shapes, the second from a named constant.
                shapes: [Shape; 2] {
                    [0] { width = 4.0 => real width_0 "Width 0"; decay = 0.4 => real decay_0 "Decay 0"; }
                    [1] from Shape::WIDE { width => real width_1 "Width 1"; decay => real decay_1 "Decay 1"; }
                }
                /// A mode.
                mode: i32 = 2 => integer mode "A mode" .int_range(0, 3);
                /// Not an FMI parameter.
                tag: u8 = 7;
                /// The motor's own table.
                motor: Motor = Motor::SMALL => rows motor_table;
                $($extra)*
            }
            /// The defaults.
            pub const DEFAULT;
        }
    };
}

motor_table!(parameter_tree::parameter_structs, {});

/// A value store by value reference.
#[derive(Default)]
struct Store {
    real: Vec<f64>,
    integer: Vec<i32>,
    boolean: Vec<bool>,
}

fn put<T: Copy + Default>(v: &mut Vec<T>, vr: u32, x: T) {
    let i = vr as usize;
    if v.len() <= i {
        v.resize(i + 1, T::default());
    }
    v[i] = x;
}

impl ValueSource for Store {
    fn real(&self, vr: u32) -> f64 {
        self.real[vr as usize]
    }
    fn integer(&self, vr: u32) -> i32 {
        self.integer[vr as usize]
    }
    fn boolean(&self, vr: u32) -> bool {
        self.boolean[vr as usize]
    }
}

impl ValueSink for Store {
    fn set_real(&mut self, vr: u32, value: f64) {
        put(&mut self.real, vr, value);
    }
    fn set_integer(&mut self, vr: u32, value: i32) {
        put(&mut self.integer, vr, value);
    }
    fn set_boolean(&mut self, vr: u32, value: bool) {
        put(&mut self.boolean, vr, value);
    }
}

fn real_start(v: &Variable) -> f64 {
    match v.ty {
        VarType::Real { start: Some(s), .. } => s,
        _ => panic!("{} is not a Real with a start", v.name),
    }
}

mod before {
    use super::*;

    gains_table!(parameter_tree::parameter_structs, {});
    const D: Gains = Gains::DEFAULT;
    pub const VARIABLES: &[Variable] = ROWS;
    gains_table!(parameter_tree, {
        params Gains = D, in VARIABLES;
        rows ROWS, vr vr, read read, write write;
    });
}

mod after {
    use super::*;

    // The one row that adds a parameter.
    gains_table!(parameter_tree::parameter_structs, {}
        /// An added gain.
        added: f64 = 0.25 => real added "An added gain" .range(0.0, 1.0););
    const D: Gains = Gains::DEFAULT;
    pub const VARIABLES: &[Variable] = ROWS;
    gains_table!(parameter_tree, {
        params Gains = D, in VARIABLES;
        rows ROWS, vr vr, read read, write write;
    }
        /// An added gain.
        added: f64 = 0.25 => real added "An added gain" .range(0.0, 1.0););
}

#[test]
fn the_structs_take_the_defaults_of_the_table() {
    let d = before::Gains::DEFAULT;
    assert_eq!(d.k, 0.5);
    assert!(d.inner.on);
    assert_eq!(
        d.inner.shape,
        Shape {
            width: 1.0,
            decay: 0.1
        }
    );
    assert_eq!(d.weights, [1.0, 2.0, 3.0]);
    assert_eq!(
        d.shapes,
        [
            Shape {
                width: 4.0,
                decay: 0.4
            },
            Shape::WIDE
        ]
    );
    assert_eq!((d.mode, d.tag), (2, 7));
    assert_eq!(d.motor, Motor::SMALL);
    assert_eq!((Motor::SMALL.tau, Motor::SMALL.n_max), (0.2, 25.0));
}

#[test]
fn the_rows_follow_the_tree_with_the_defaults_as_start_values() {
    let names: Vec<_> = before::VARIABLES.iter().map(|v| v.name).collect();
    assert_eq!(
        names,
        [
            "k",
            "inner_on",
            "width_inner",
            "decay_inner",
            "w2",
            "w0",
            "w1",
            "width_0",
            "decay_0",
            "width_1",
            "decay_1",
            "mode",
            "tau",
            "rpm_max"
        ]
    );
    let start = |name: &str| {
        real_start(
            before::VARIABLES
                .iter()
                .find(|v| v.name == name)
                .expect(name),
        )
    };
    assert_eq!(
        [
            start("w0"),
            start("w1"),
            start("w2"),
            start("width_1"),
            start("rpm_max")
        ],
        [1.0, 2.0, 3.0, 9.0, 1500.0]
    );
    let tau = before::VARIABLES
        .iter()
        .find(|v| v.name == "tau")
        .expect("tau");
    assert!(
        matches!(tau.ty, VarType::Real { min: Some(0.0), .. }),
        "{:?}",
        tau.ty
    );
    assert_eq!(before::vr::mode, 0, "the first Integer");
    assert_eq!(before::vr::inner_on, 0, "the first Boolean");
    assert_eq!(before::vr::rpm_max, 11, "the twelfth Real");
}

#[test]
fn each_row_reads_and_writes_its_own_field() {
    let mut changed = before::Gains::DEFAULT;
    changed.k = 10.0;
    changed.inner.on = false;
    changed.inner.shape = Shape {
        width: 11.0,
        decay: 12.0,
    };
    changed.weights = [13.0, 14.0, 15.0];
    changed.shapes = [
        Shape {
            width: 16.0,
            decay: 17.0,
        },
        Shape {
            width: 18.0,
            decay: 19.0,
        },
    ];
    changed.mode = 3;
    changed.motor = Motor {
        tau: 20.0,
        n_max: 21.0,
    };
    let mut store = Store::default();
    before::write(&changed, &mut store);
    assert_eq!(
        store.real[before::vr::rpm_max as usize],
        21.0 * 60.0,
        "shown in rpm"
    );
    assert_eq!(store.real[before::vr::w1 as usize], 14.0);
    let mut back = before::Gains::DEFAULT;
    before::read(&store, &mut back);
    assert_eq!(
        back, changed,
        "the opaque field keeps its value, every other one is read"
    );
}

#[test]
fn one_row_adds_the_field_its_default_its_variable_and_its_binding() {
    assert_eq!(after::VARIABLES.len(), before::VARIABLES.len() + 1);
    let added = after::VARIABLES.last().expect("rows");
    assert_eq!(
        (added.name, added.ty.base(), real_start(added)),
        ("added", BaseType::Real, 0.25)
    );
    assert_eq!(after::Gains::DEFAULT.added, 0.25);
    let mut p = after::Gains::DEFAULT;
    p.added = 0.75;
    let mut store = Store::default();
    after::write(&p, &mut store);
    assert_eq!(store.real[after::vr::added as usize], 0.75);
    let mut back = after::Gains::DEFAULT;
    after::read(&store, &mut back);
    assert_eq!(back.added, 0.75);
}
