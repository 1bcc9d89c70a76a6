//! The unit catalog shared by every FMU of the project.
//!
//! A variable names its unit by string; the generator emits a
//! `<UnitDefinitions>` entry for every unit that some variable uses, with the
//! SI base-unit exponents below, and build-time validation rejects a unit
//! that is not in this catalog.

/// SI base-unit exponents of a unit, plus `rad` (FMI 2.0 §2.2.2).
/// `value_SI = factor * value_unit + offset`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BaseUnit {
    /// Exponent of kilogram.
    pub kg: i8,
    /// Exponent of metre.
    pub m: i8,
    /// Exponent of second.
    pub s: i8,
    /// Exponent of radian.
    pub rad: i8,
    /// Conversion factor to the SI combination.
    pub factor: f64,
}

/// A display unit of a unit: `value_display = factor * value_unit + offset`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DisplayUnit {
    /// Name, unique within its unit.
    pub name: &'static str,
    /// Factor from the unit to the display unit.
    pub factor: f64,
    /// Offset from the unit to the display unit.
    pub offset: f64,
}

/// One `<Unit>` element.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Unit {
    /// Unit name as used in `unit="..."`.
    pub name: &'static str,
    /// SI decomposition.
    pub base: BaseUnit,
    /// Display units offered to tools.
    pub display: &'static [DisplayUnit],
}

const fn si(kg: i8, m: i8, s: i8, rad: i8) -> BaseUnit {
    BaseUnit {
        kg,
        m,
        s,
        rad,
        factor: 1.0,
    }
}

const DEG_PER_RAD: f64 = 180.0 / core::f64::consts::PI;

const DEG: &[DisplayUnit] = &[DisplayUnit {
    name: "deg",
    factor: DEG_PER_RAD,
    offset: 0.0,
}];

const DEG_PER_S: &[DisplayUnit] = &[DisplayUnit {
    name: "deg/s",
    factor: DEG_PER_RAD,
    offset: 0.0,
}];

/// Every unit the project's FMUs may use.
pub const UNITS: &[Unit] = &[
    Unit {
        name: "s",
        base: si(0, 0, 1, 0),
        display: &[],
    },
    Unit {
        name: "1/s",
        base: si(0, 0, -1, 0),
        display: &[],
    },
    Unit {
        name: "1/s2",
        base: si(0, 0, -2, 0),
        display: &[],
    },
    Unit {
        name: "m",
        base: si(0, 1, 0, 0),
        display: &[],
    },
    Unit {
        name: "m/s",
        base: si(0, 1, -1, 0),
        display: &[],
    },
    Unit {
        name: "m/s2",
        base: si(0, 1, -2, 0),
        display: &[],
    },
    Unit {
        name: "rad",
        base: si(0, 0, 0, 1),
        display: DEG,
    },
    Unit {
        name: "rad/s",
        base: si(0, 0, -1, 1),
        display: DEG_PER_S,
    },
    Unit {
        name: "rad/s2",
        base: si(0, 0, -2, 1),
        display: &[],
    },
    Unit {
        name: "m2/s3",
        base: si(0, 2, -3, 0),
        display: &[],
    },
    Unit {
        name: "m2/s5",
        base: si(0, 2, -5, 0),
        display: &[],
    },
    Unit {
        name: "rad2/s3",
        base: si(0, 0, -3, 2),
        display: &[],
    },
    Unit {
        name: "rad2/s5",
        base: si(0, 0, -5, 2),
        display: &[],
    },
    Unit {
        name: "N",
        base: si(1, 1, -2, 0),
        display: &[],
    },
    Unit {
        name: "N/s",
        base: si(1, 1, -3, 0),
        display: &[],
    },
    Unit {
        name: "N.m",
        base: si(1, 2, -2, 0),
        display: &[],
    },
    Unit {
        name: "kg",
        base: si(1, 0, 0, 0),
        display: &[],
    },
    Unit {
        name: "kg.m2",
        base: si(1, 2, 0, 0),
        display: &[],
    },
    Unit {
        name: "kg.m",
        base: si(1, 1, 0, 0),
        display: &[],
    },
    Unit {
        name: "kg/m",
        base: si(1, -1, 0, 0),
        display: &[],
    },
    Unit {
        name: "kg/rad",
        base: si(1, 0, 0, -1),
        display: &[],
    },
    Unit {
        name: "kg/rad2",
        base: si(1, 0, 0, -2),
        display: &[],
    },
    Unit {
        name: "kg/m3",
        base: si(1, -3, 0, 0),
        display: &[],
    },
    Unit {
        name: "rpm",
        base: BaseUnit {
            kg: 0,
            m: 0,
            s: -1,
            rad: 1,
            factor: core::f64::consts::PI / 30.0,
        },
        display: &[],
    },
    Unit {
        name: "kg.m/rad",
        base: si(1, 1, 0, -1),
        display: &[],
    },
    Unit {
        name: "kg.m/rad2",
        base: si(1, 1, 0, -2),
        display: &[],
    },
    Unit {
        name: "kg.m2/rad",
        base: si(1, 2, 0, -1),
        display: &[],
    },
    Unit {
        name: "kg.m2/rad2",
        base: si(1, 2, 0, -2),
        display: &[],
    },
    Unit {
        name: "kg/(m.rad)",
        base: si(1, -1, 0, -1),
        display: &[],
    },
    Unit {
        name: "kg/(m.rad2)",
        base: si(1, -1, 0, -2),
        display: &[],
    },
];

/// Look a unit up by name.
pub fn find(name: &str) -> Option<&'static Unit> {
    UNITS.iter().find(|u| u.name == name)
}
