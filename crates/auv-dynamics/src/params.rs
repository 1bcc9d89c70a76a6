//! Vehicle parameters: Table 1 of the paper (REMUS-class AUV), in SI units.
//!
//! Naming: the paper's hydrodynamic derivative `X_{wq}` is `x_wq`, a dotted
//! derivative `Z_{\dot w}` is `z_wdot`, a quadratic drag `Z_{w|w|}` is
//! `z_wabsw`, and the fin derivatives written `Z_{uu}`, `M_{uu}` in eq. (1)
//! (they multiply `u^2 delta`) are `z_uudelta`, `m_uudelta`.

/// Rigid-body, hydrostatic and hydrodynamic parameters of the vertical-plane
/// model of eq. (1). Angles are in radians, everything else SI.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct VehicleParams {
    /// Weight `W` [N].
    pub weight: f64,
    /// Buoyancy `B` [N].
    pub buoyancy: f64,
    /// Mass `m` [kg].
    pub mass: f64,
    /// Pitch moment of inertia `I_yy` [kg m^2].
    pub iyy: f64,
    /// Centre of gravity, body x [m].
    pub x_g: f64,
    /// Centre of gravity, body y [m] (Table 1; no effect in the vertical plane).
    pub y_g: f64,
    /// Centre of gravity, body z [m].
    pub z_g: f64,
    /// Centre of buoyancy, body x [m].
    pub x_b: f64,
    /// Centre of buoyancy, body y [m] (Table 1; no effect in the vertical plane).
    pub y_b: f64,
    /// Centre of buoyancy, body z [m] (negative: above the centre of gravity).
    pub z_b: f64,
    /// `X_qq` [kg m/rad^2]: surge force from pitch rate squared.
    pub x_qq: f64,
    /// `X_u̇` [kg]: surge added mass.
    pub x_udot: f64,
    /// `X_wq` [kg/rad]: surge force from heave velocity times pitch rate.
    pub x_wq: f64,
    /// `X_qδ` [kg/rad^2]: surge force from `u q delta`.
    pub x_qdelta: f64,
    /// `X_ww` [kg/m]: surge force from heave velocity squared.
    pub x_ww: f64,
    /// `X_wδ` [kg/(m rad)]: surge force from `u w delta`.
    pub x_wdelta: f64,
    /// `X_δδ` [kg/(m rad^2)]: fin drag, multiplies `u^2 delta^2`.
    pub x_deltadelta: f64,
    /// `X_u|u|` [kg/m]: surge drag (not in Table 1; default 0 as printed,
    /// set it to about -1.62 for a realistic REMUS hull).
    pub x_uabsu: f64,
    /// `Z_q̇` [kg m/rad]: heave added mass from pitch acceleration.
    pub z_qdot: f64,
    /// `Z_ẇ` [kg]: heave added mass.
    pub z_wdot: f64,
    /// `Z_uq` [kg/rad]: heave force from `u q`.
    pub z_uq: f64,
    /// `Z_uw` [kg/m]: heave force from `u w` (body lift).
    pub z_uw: f64,
    /// `Z_uuδ` [kg/(m rad)]: fin lift, multiplies `u^2 delta` (Table 1 `Z_uu`).
    pub z_uudelta: f64,
    /// `Z_w|w|` [kg/m]: heave cross-flow drag.
    pub z_wabsw: f64,
    /// `Z_q|q|` [kg m/rad^2]: heave drag from pitch rate.
    pub z_qabsq: f64,
    /// `M_q̇` [kg m^2/rad]: pitch added inertia.
    pub m_qdot: f64,
    /// `M_ẇ` [kg m]: pitch added mass from heave acceleration.
    pub m_wdot: f64,
    /// `M_uq` [kg m/rad]: pitch moment from `u q`.
    pub m_uq: f64,
    /// `M_uw` [kg]: pitch moment from `u w` (Munk moment).
    pub m_uw: f64,
    /// `M_uuδ` [kg/rad]: fin moment, multiplies `u^2 delta` (Table 1 `M_uu`).
    pub m_uudelta: f64,
    /// `M_w|w|` [kg]: pitch moment from heave cross-flow.
    pub m_wabsw: f64,
    /// `M_q|q|` [kg m^2/rad^2]: pitch damping.
    pub m_qabsq: f64,
}

impl VehicleParams {
    /// Table 1 of the paper, exactly as printed (including `M_w|w| = -3.18`
    /// and no surge drag, `X_u|u| = 0`).
    pub const REMUS: VehicleParams = VehicleParams {
        weight: 299.0,
        buoyancy: 306.0,
        mass: 30.48,
        iyy: 3.45,
        x_g: 0.0,
        y_g: 0.0,
        z_g: 0.0,
        x_b: 0.0,
        y_b: 0.0,
        z_b: -0.0196,
        x_qq: -1.5,
        x_udot: -16.0,
        x_wq: -20.0,
        x_qdelta: 2.5,
        x_ww: 17.0,
        x_wdelta: 4.6,
        x_deltadelta: 1.0,
        x_uabsu: 0.0,
        z_qdot: -1.93,
        z_wdot: -35.5,
        z_uq: -5.22,
        z_uw: -28.6,
        z_uudelta: -6.15,
        z_wabsw: -131.0,
        z_qabsq: -0.632,
        m_qdot: -4.88,
        m_wdot: -1.93,
        m_uq: -2.0,
        m_uw: 24.0,
        m_uudelta: -6.15,
        m_wabsw: -3.18,
        m_qabsq: -188.0,
    };

    /// A copy with every hydrodynamic coefficient (the `X_*`, `Z_*`, `M_*`
    /// derivatives, including added mass) multiplied by `factor`.
    pub fn scale_hydrodynamics(&self, factor: f64) -> VehicleParams {
        let mut p = *self;
        for c in [
            &mut p.x_qq,
            &mut p.x_udot,
            &mut p.x_wq,
            &mut p.x_qdelta,
            &mut p.x_ww,
            &mut p.x_wdelta,
            &mut p.x_deltadelta,
            &mut p.x_uabsu,
            &mut p.z_qdot,
            &mut p.z_wdot,
            &mut p.z_uq,
            &mut p.z_uw,
            &mut p.z_uudelta,
            &mut p.z_wabsw,
            &mut p.z_qabsq,
            &mut p.m_qdot,
            &mut p.m_wdot,
            &mut p.m_uq,
            &mut p.m_uw,
            &mut p.m_uudelta,
            &mut p.m_wabsw,
            &mut p.m_qabsq,
        ] {
            *c *= factor;
        }
        p
    }

    /// A copy with every parameter, rigid-body and hydrostatic ones included,
    /// multiplied by `factor`.
    pub fn scale_all(&self, factor: f64) -> VehicleParams {
        let mut p = self.scale_hydrodynamics(factor);
        for c in [
            &mut p.weight,
            &mut p.buoyancy,
            &mut p.mass,
            &mut p.iyy,
            &mut p.x_g,
            &mut p.y_g,
            &mut p.z_g,
            &mut p.x_b,
            &mut p.y_b,
            &mut p.z_b,
        ] {
            *c *= factor;
        }
        p
    }
}

impl Default for VehicleParams {
    fn default() -> Self {
        VehicleParams::REMUS
    }
}
