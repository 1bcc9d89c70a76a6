//! The vehicle parameters of Table 1 (plus `X_u|u|`) as FMI variables.
//!
//! Both AuvPlant (the vehicle) and AuvController (its internal model) declare
//! them with the same names, units and defaults; this crate holds the one
//! declaration and the mapping from the FMU value store back to
//! [`VehicleParams`].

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

use auv_dynamics::VehicleParams;
use model_description::{BaseType, Variable, index_of, value_reference};

const P: VehicleParams = VehicleParams::REMUS;

/// Number of vehicle parameters.
pub const COUNT: usize = 32;

/// The Table 1 parameters as fixed FMI parameters, defaults as printed.
#[rustfmt::skip]
pub const VEHICLE_PARAMETERS: [Variable; COUNT] = [
    // --- Table 1: rigid body and hydrostatics --------------------------------
    Variable::real_parameter("W", P.weight, "Weight (Table 1)").unit("N").min(0.0),
    Variable::real_parameter("B", P.buoyancy, "Buoyancy (Table 1)").unit("N").min(0.0),
    Variable::real_parameter("m", P.mass, "Mass (Table 1)").unit("kg").min(0.0),
    Variable::real_parameter("Iyy", P.iyy, "Pitch moment of inertia (Table 1)").unit("kg.m2").min(0.0),
    Variable::real_parameter("xG", P.x_g, "Centre of gravity, body x (Table 1)").unit("m"),
    Variable::real_parameter("yG", P.y_g, "Centre of gravity, body y (Table 1; no effect in the vertical plane)").unit("m"),
    Variable::real_parameter("zG", P.z_g, "Centre of gravity, body z (Table 1)").unit("m"),
    Variable::real_parameter("xB", P.x_b, "Centre of buoyancy, body x (Table 1)").unit("m"),
    Variable::real_parameter("yB", P.y_b, "Centre of buoyancy, body y (Table 1; no effect in the vertical plane)").unit("m"),
    Variable::real_parameter("zB", P.z_b, "Centre of buoyancy, body z; negative = above CG (Table 1)").unit("m"),
    // --- Table 1: surge derivatives --------------------------------------
    Variable::real_parameter("X_qq", P.x_qq, "Surge force from q^2 (Table 1 X_qq)").unit("kg.m/rad2"),
    Variable::real_parameter("X_udot", P.x_udot, "Surge added mass (Table 1 X_u_dot)").unit("kg"),
    Variable::real_parameter("X_wq", P.x_wq, "Surge force from w q (Table 1 X_wq)").unit("kg/rad"),
    Variable::real_parameter("X_qdelta", P.x_qdelta, "Surge force from u q delta (Table 1 X_q_delta)").unit("kg/rad2"),
    Variable::real_parameter("X_ww", P.x_ww, "Surge force from w^2 (Table 1 X_ww)").unit("kg/m"),
    Variable::real_parameter("X_wdelta", P.x_wdelta, "Surge force from u w delta (Table 1 X_w_delta)").unit("kg/(m.rad)"),
    Variable::real_parameter("X_deltadelta", P.x_deltadelta, "Fin drag, u^2 delta^2 (Table 1 X_delta_delta)").unit("kg/(m.rad2)"),
    Variable::real_parameter("X_uabsu", P.x_uabsu, "Surge drag X_u|u|, multiplies u|u| (not in Table 1: 0 as printed; about -1.62 for a REMUS hull)").unit("kg/m"),
    // --- Table 1: heave derivatives ----------------------------------------
    Variable::real_parameter("Z_qdot", P.z_qdot, "Heave added mass from q_dot (Table 1 Z_q_dot)").unit("kg.m/rad"),
    Variable::real_parameter("Z_wdot", P.z_wdot, "Heave added mass (Table 1 Z_w_dot)").unit("kg"),
    Variable::real_parameter("Z_uq", P.z_uq, "Heave force from u q (Table 1 Z_uq)").unit("kg/rad"),
    Variable::real_parameter("Z_uw", P.z_uw, "Heave force from u w (Table 1 Z_uw)").unit("kg/m"),
    Variable::real_parameter("Z_uudelta", P.z_uudelta, "Fin lift, u^2 delta (Table 1 Z_uu)").unit("kg/(m.rad)"),
    Variable::real_parameter("Z_wabsw", P.z_wabsw, "Heave cross-flow drag, w|w| (Table 1 Z_w|w|)").unit("kg/m"),
    Variable::real_parameter("Z_qabsq", P.z_qabsq, "Heave drag from q|q| (Table 1 Z_q|q|)").unit("kg.m/rad2"),
    // --- Table 1: pitch derivatives ----------------------------------------
    Variable::real_parameter("M_qdot", P.m_qdot, "Pitch added inertia (Table 1 M_q_dot)").unit("kg.m2/rad"),
    Variable::real_parameter("M_wdot", P.m_wdot, "Pitch added mass from w_dot (Table 1 M_w_dot)").unit("kg.m"),
    Variable::real_parameter("M_uq", P.m_uq, "Pitch moment from u q (Table 1 M_uq)").unit("kg.m/rad"),
    Variable::real_parameter("M_uw", P.m_uw, "Munk moment, u w (Table 1 M_uw)").unit("kg"),
    Variable::real_parameter("M_uudelta", P.m_uudelta, "Fin moment, u^2 delta (Table 1 M_uu)").unit("kg/rad"),
    Variable::real_parameter("M_wabsw", P.m_wabsw, "Pitch moment from w|w| (Table 1 M_w|w|, -3.18 as printed)").unit("kg"),
    Variable::real_parameter("M_qabsq", P.m_qabsq, "Pitch damping, q|q| (Table 1 M_q|q|)").unit("kg.m2/rad2"),
];

type Field = fn(&mut VehicleParams) -> &mut f64;

/// `FIELDS[i]` is the field that `VEHICLE_PARAMETERS[i]` sets.
#[rustfmt::skip]
const FIELDS: [Field; COUNT] = [
    |p| &mut p.weight, // W
    |p| &mut p.buoyancy, // B
    |p| &mut p.mass, // m
    |p| &mut p.iyy, // Iyy
    |p| &mut p.x_g, // xG
    |p| &mut p.y_g, // yG
    |p| &mut p.z_g, // zG
    |p| &mut p.x_b, // xB
    |p| &mut p.y_b, // yB
    |p| &mut p.z_b, // zB
    |p| &mut p.x_qq, // X_qq
    |p| &mut p.x_udot, // X_udot
    |p| &mut p.x_wq, // X_wq
    |p| &mut p.x_qdelta, // X_qdelta
    |p| &mut p.x_ww, // X_ww
    |p| &mut p.x_wdelta, // X_wdelta
    |p| &mut p.x_deltadelta, // X_deltadelta
    |p| &mut p.x_uabsu, // X_uabsu
    |p| &mut p.z_qdot, // Z_qdot
    |p| &mut p.z_wdot, // Z_wdot
    |p| &mut p.z_uq, // Z_uq
    |p| &mut p.z_uw, // Z_uw
    |p| &mut p.z_uudelta, // Z_uudelta
    |p| &mut p.z_wabsw, // Z_wabsw
    |p| &mut p.z_qabsq, // Z_qabsq
    |p| &mut p.m_qdot, // M_qdot
    |p| &mut p.m_wdot, // M_wdot
    |p| &mut p.m_uq, // M_uq
    |p| &mut p.m_uw, // M_uw
    |p| &mut p.m_uudelta, // M_uudelta
    |p| &mut p.m_wabsw, // M_wabsw
    |p| &mut p.m_qabsq, // M_qabsq
];

/// A table without one of the Table 1 parameters (an FMU built wrongly).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MissingParameter(pub &'static str);

impl std::fmt::Display for MissingParameter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "table has no Real parameter '{}'", self.0)
    }
}

impl std::error::Error for MissingParameter {}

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
