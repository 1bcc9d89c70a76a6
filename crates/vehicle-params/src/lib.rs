//! The vehicle parameters of Table 1 (plus `X_u|u|`) as FMI variables.
//!
//! Both AuvPlant (the vehicle) and AuvController (its internal model) declare
//! them with the same names, units and defaults. The one declaration is
//! `auv_dynamics::vehicle_parameter_table!`; this crate expands it into the
//! FMI variables and the mapping from the FMU value store back to
//! [`VehicleParams`], each variable bound to its field by the same row.

// Code reachable from an exported FMI function must not panic on purpose:
// errors are values (statuses at the edge). Enforced by clippy in CI and by
// crates/fmi2-export/tests/no_panics.rs.
#![cfg_attr(
    not(test),
    deny(
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::panic,
        clippy::todo,
        clippy::unimplemented,
        clippy::unreachable
    )
)]

use auv_dynamics::{VehicleParams, vehicle_parameter_table};
use model_description::{BaseType, Variable, index_of, value_reference};

pub use model_description::MissingParameter;

/// Number of vehicle parameters.
pub const COUNT: usize = VehicleParams::COUNT;

type Field = fn(&mut VehicleParams) -> &mut f64;

/// Emits [`VEHICLE_PARAMETERS`] and [`FIELDS`] from the one table of
/// `auv_dynamics` (field, symbol, value, unit, lower bound, description):
/// the variable and the field it sets come from the same row.
macro_rules! vehicle_variables {
    ($( $field:ident $symbol:literal = $value:literal $unit:literal $kind:ident
        [$($min:literal)?] $desc:literal; )*) => {
        /// The Table 1 parameters as fixed FMI parameters, defaults as printed.
        pub const VEHICLE_PARAMETERS: [Variable; COUNT] = [$(
            Variable::real_parameter($symbol, VehicleParams::REMUS.$field, $desc)
                .unit($unit)
                $(.min($min))?
        ),*];

        /// `FIELDS[i]` is the field that `VEHICLE_PARAMETERS[i]` sets.
        const FIELDS: [Field; COUNT] = [$(|p| &mut p.$field),*];
    };
}

vehicle_parameter_table!(vehicle_variables);

/// Read the vehicle parameters of an FMU. `table` is that FMU's variable
/// table, which must contain every entry of [`VEHICLE_PARAMETERS`]; `real`
/// returns the current value of a Real value reference.
pub fn vehicle_params(
    table: &[Variable],
    real: impl Fn(u32) -> f64,
) -> Result<VehicleParams, MissingParameter> {
    let mut p = VehicleParams::REMUS;
    for (var, field) in VEHICLE_PARAMETERS.iter().zip(FIELDS) {
        let index = index_of(table, var.name)
            .filter(|&i| table[i].ty.base() == BaseType::Real)
            .ok_or(MissingParameter(var.name))?;
        *field(&mut p) = real(value_reference(table, index));
    }
    Ok(p)
}

#[cfg(test)]
mod tests {
    use super::*;
    use model_description::VarType;

    fn starts(table: &[Variable]) -> Vec<f64> {
        table.iter().map(start).collect()
    }

    fn start(v: &Variable) -> f64 {
        match v.ty {
            VarType::Real { start: Some(s), .. } => s,
            _ => panic!("{} has no Real start", v.name),
        }
    }

    /// Each table entry drives exactly its own field: setting entry i to a
    /// marker changes field i only.
    #[test]
    fn table_and_fields_are_aligned() {
        let table: &'static [Variable] = &VEHICLE_PARAMETERS;
        let defaults = starts(table);
        let p = vehicle_params(table, |vr| defaults[vr as usize]);
        assert_eq!(p.ok(), Some(VehicleParams::REMUS));
        for i in 0..COUNT {
            let mut values = defaults.clone();
            values[i] = 1234.5;
            let p = vehicle_params(table, |vr| values[vr as usize]).expect("complete table");
            let mut expected = VehicleParams::REMUS;
            *FIELDS[i](&mut expected) = 1234.5;
            assert_eq!(p, expected, "{}", table[i].name);
            assert_eq!(
                *FIELDS[i](&mut VehicleParams::REMUS.clone()),
                start(&table[i])
            );
        }
    }

    #[test]
    fn a_table_without_the_parameters_is_an_error() {
        static TABLE: [Variable; 1] = [Variable::real_input("u", 0.0, "")];
        let table: &'static [Variable] = &TABLE;
        assert!(vehicle_params(table, |_| 0.0).is_err());
    }
}
