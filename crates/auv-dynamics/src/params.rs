//! Vehicle parameters: Table 1 of the paper (REMUS-class AUV), in SI units.
//!
//! Naming: the paper's hydrodynamic derivative `X_{wq}` is `x_wq`, a dotted
//! derivative `Z_{\dot w}` is `z_wdot`, a quadratic drag `Z_{w|w|}` is
//! `z_wabsw`, and the fin derivatives written `Z_{uu}`, `M_{uu}` in eq. (1)
//! (they multiply `u^2 delta`) are `z_uudelta`, `m_uudelta`.
//!
//! Every parameter is declared once, in [`vehicle_parameter_table!`]: that
//! one table emits [`VehicleParams`] (a field with its documentation), its
//! Table 1 value in [`VehicleParams::REMUS`], its symbol (the FMI name) in
//! [`VehicleParams::named`] and its kind for the scalings; the crate
//! `vehicle-params` reads the same table to emit the FMI variables and
//! their reader. Adding a parameter is one line in the table.

/// The one declaration of the vehicle parameters (Table 1 of the paper plus
/// `X_u|u|`), as an X-macro: `vehicle_parameter_table!(callback)` expands
/// to `callback! { rows }`, one row per parameter:
///
/// `field "Symbol" = value "unit" Kind [lower bound, if any] "description";`
///
/// * `field`: the [`VehicleParams`] field; `Symbol`: the paper's symbol as
///   an identifier, used as the FMI variable name and in error messages;
/// * `value`: as printed in Table 1 (`X_u|u|` is not printed: 0);
/// * `unit`: FMI 2.0 unit syntax (`kg.m/rad2`);
/// * `Kind`: [`ParameterKind`] (which scaling multiplies it);
/// * the lower bound, when the parameter has one (FMI `min`).
#[macro_export]
#[rustfmt::skip]
macro_rules! vehicle_parameter_table {
    ($callback:ident) => {
        $callback! {
            // --- Table 1: rigid body and hydrostatics ----------------------
            weight "W" = 299.0 "N" RigidBody [0.0] "Weight (Table 1)";
            buoyancy "B" = 306.0 "N" RigidBody [0.0] "Buoyancy (Table 1)";
            mass "m" = 30.48 "kg" RigidBody [0.0] "Mass (Table 1)";
            iyy "Iyy" = 3.45 "kg.m2" RigidBody [0.0] "Pitch moment of inertia (Table 1)";
            x_g "xG" = 0.0 "m" RigidBody [] "Centre of gravity, body x (Table 1)";
            y_g "yG" = 0.0 "m" RigidBody [] "Centre of gravity, body y (Table 1; no effect in the vertical plane)";
            z_g "zG" = 0.0 "m" RigidBody [] "Centre of gravity, body z (Table 1)";
            x_b "xB" = 0.0 "m" RigidBody [] "Centre of buoyancy, body x (Table 1)";
            y_b "yB" = 0.0 "m" RigidBody [] "Centre of buoyancy, body y (Table 1; no effect in the vertical plane)";
            z_b "zB" = -0.0196 "m" RigidBody [] "Centre of buoyancy, body z; negative = above CG (Table 1)";
            // --- Table 1: surge derivatives ------------------------------------
            x_qq "X_qq" = -1.5 "kg.m/rad2" Hydrodynamic [] "Surge force from q^2 (Table 1 X_qq)";
            x_udot "X_udot" = -16.0 "kg" Hydrodynamic [] "Surge added mass (Table 1 X_u_dot)";
            x_wq "X_wq" = -20.0 "kg/rad" Hydrodynamic [] "Surge force from w q (Table 1 X_wq)";
            x_qdelta "X_qdelta" = 2.5 "kg/rad2" Hydrodynamic [] "Surge force from u q delta (Table 1 X_q_delta)";
            x_ww "X_ww" = 17.0 "kg/m" Hydrodynamic [] "Surge force from w^2 (Table 1 X_ww)";
            x_wdelta "X_wdelta" = 4.6 "kg/(m.rad)" Hydrodynamic [] "Surge force from u w delta (Table 1 X_w_delta)";
            x_deltadelta "X_deltadelta" = 1.0 "kg/(m.rad2)" Hydrodynamic [] "Fin drag, u^2 delta^2 (Table 1 X_delta_delta)";
            x_uabsu "X_uabsu" = 0.0 "kg/m" Hydrodynamic [] "Surge drag X_u|u|, multiplies u|u| (not in Table 1: 0 as printed; about -1.62 for a REMUS hull)";
            // --- Table 1: heave derivatives ------------------------------------
            z_qdot "Z_qdot" = -1.93 "kg.m/rad" Hydrodynamic [] "Heave added mass from q_dot (Table 1 Z_q_dot)";
            z_wdot "Z_wdot" = -35.5 "kg" Hydrodynamic [] "Heave added mass (Table 1 Z_w_dot)";
            z_uq "Z_uq" = -5.22 "kg/rad" Hydrodynamic [] "Heave force from u q (Table 1 Z_uq)";
            z_uw "Z_uw" = -28.6 "kg/m" Hydrodynamic [] "Heave force from u w (Table 1 Z_uw)";
            z_uudelta "Z_uudelta" = -6.15 "kg/(m.rad)" Hydrodynamic [] "Fin lift, u^2 delta (Table 1 Z_uu)";
            z_wabsw "Z_wabsw" = -131.0 "kg/m" Hydrodynamic [] "Heave cross-flow drag, w|w| (Table 1 Z_w|w|)";
            z_qabsq "Z_qabsq" = -0.632 "kg.m/rad2" Hydrodynamic [] "Heave drag from q|q| (Table 1 Z_q|q|)";
            // --- Table 1: pitch derivatives ------------------------------------
            m_qdot "M_qdot" = -4.88 "kg.m2/rad" Hydrodynamic [] "Pitch added inertia (Table 1 M_q_dot)";
            m_wdot "M_wdot" = -1.93 "kg.m" Hydrodynamic [] "Pitch added mass from w_dot (Table 1 M_w_dot)";
            m_uq "M_uq" = -2.0 "kg.m/rad" Hydrodynamic [] "Pitch moment from u q (Table 1 M_uq)";
            m_uw "M_uw" = 24.0 "kg" Hydrodynamic [] "Munk moment, u w (Table 1 M_uw)";
            m_uudelta "M_uudelta" = -6.15 "kg/rad" Hydrodynamic [] "Fin moment, u^2 delta (Table 1 M_uu)";
            m_wabsw "M_wabsw" = -3.18 "kg" Hydrodynamic [] "Pitch moment from w|w| (Table 1 M_w|w|, -3.18 as printed)";
            m_qabsq "M_qabsq" = -188.0 "kg.m2/rad2" Hydrodynamic [] "Pitch damping, q|q| (Table 1 M_q|q|)";
        }
    };
}

/// Which scaling of a model-error study multiplies a parameter.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParameterKind {
    /// Rigid body and hydrostatics (weight, buoyancy, mass, inertia,
    /// centres of gravity and buoyancy): scaled by
    /// [`VehicleParams::scale_all`] only.
    RigidBody,
    /// A hydrodynamic derivative (`X_*`, `Z_*`, `M_*`, added mass included):
    /// scaled by [`VehicleParams::scale_hydrodynamics`].
    Hydrodynamic,
}

/// Emits [`VehicleParams`] and its table-driven items from the rows of
/// [`vehicle_parameter_table!`].
macro_rules! define_vehicle_params {
    ($( $field:ident $symbol:literal = $value:literal $unit:literal $kind:ident
        [$($min:literal)?] $desc:literal; )*) => {
        /// Rigid-body, hydrostatic and hydrodynamic parameters of the
        /// vertical-plane model of eq. (1). Angles are in radians, everything
        /// else SI.
        #[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
        pub struct VehicleParams {
            $(
                #[doc = concat!("`", $symbol, "` [", $unit, "]: ", $desc, ".")]
                pub $field: f64,
            )*
        }

        impl VehicleParams {
            /// Number of parameters.
            pub const COUNT: usize = [$($symbol),*].len();

            /// Table 1 of the paper, exactly as printed (including
            /// `M_w|w| = -3.18` and no surge drag, `X_u|u| = 0`).
            pub const REMUS: VehicleParams = VehicleParams { $($field: $value,)* };

            /// Each parameter with its symbol (the FMI name), in table order.
            pub fn named(&self) -> [(&'static str, f64); Self::COUNT] {
                [$(($symbol, self.$field)),*]
            }

            /// Each parameter's kind and place, in table order.
            pub fn kinds_mut(&mut self) -> [(ParameterKind, &mut f64); Self::COUNT] {
                [$((ParameterKind::$kind, &mut self.$field)),*]
            }
        }
    };
}

vehicle_parameter_table!(define_vehicle_params);

impl VehicleParams {
    /// A copy with every hydrodynamic coefficient (the `X_*`, `Z_*`, `M_*`
    /// derivatives, including added mass) multiplied by `factor`.
    pub fn scale_hydrodynamics(&self, factor: f64) -> VehicleParams {
        self.scaled(factor, |k| k == ParameterKind::Hydrodynamic)
    }

    /// A copy with every parameter, rigid-body and hydrostatic ones included,
    /// multiplied by `factor`.
    pub fn scale_all(&self, factor: f64) -> VehicleParams {
        self.scaled(factor, |_| true)
    }

    fn scaled(&self, factor: f64, which: impl Fn(ParameterKind) -> bool) -> VehicleParams {
        let mut p = *self;
        for (kind, c) in p.kinds_mut() {
            if which(kind) {
                *c *= factor;
            }
        }
        p
    }
}

impl Default for VehicleParams {
    fn default() -> Self {
        VehicleParams::REMUS
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The scalings against the paper's grouping, written out: the 22
    /// hydrodynamic derivatives are the `X_`, `Z_`, `M_` symbols.
    #[test]
    fn kinds_follow_the_symbols() {
        let mut p = VehicleParams::REMUS;
        let names = VehicleParams::REMUS.named();
        for ((name, _), (kind, _)) in names.iter().zip(p.kinds_mut()) {
            let hydro = ["X_", "Z_", "M_"].iter().any(|s| name.starts_with(s));
            assert_eq!(kind == ParameterKind::Hydrodynamic, hydro, "{name}");
        }
        let s = VehicleParams::REMUS.scale_hydrodynamics(2.0);
        assert_eq!(s.mass, VehicleParams::REMUS.mass);
        assert_eq!(s.z_wdot, 2.0 * VehicleParams::REMUS.z_wdot);
        let a = VehicleParams::REMUS.scale_all(0.5);
        assert_eq!(a.z_b, 0.5 * VehicleParams::REMUS.z_b);
        assert_eq!(a.m_qabsq, 0.5 * VehicleParams::REMUS.m_qabsq);
        assert_eq!(VehicleParams::COUNT, 32);
    }
}
