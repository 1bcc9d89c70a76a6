//! Optional actuator saturation applied by the plant to its inputs.

use crate::model::Inputs;

/// Fin-angle and thrust limits. `None` means "no limit".
#[derive(Clone, Copy, Debug, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct ActuatorLimits {
    /// Largest `|δ|` [rad].
    pub delta_max: Option<f64>,
    /// Thrust range `[min, max]` [N].
    pub thrust: Option<(f64, f64)>,
}

impl ActuatorLimits {
    /// The inputs after saturation.
    pub fn apply(&self, i: &Inputs) -> Inputs {
        let mut out = *i;
        if let Some(d) = self.delta_max {
            out.delta = i.delta.clamp(-d, d);
        }
        if let Some((lo, hi)) = self.thrust {
            out.f_p = i.f_p.clamp(lo, hi);
        }
        out
    }
}
