//! Fixed-step classical Runge-Kutta (RK4) with a bounded substep.
//!
//! A step of length `h` is split into `n = ceil(h / max_substep)` equal
//! substeps with the inputs held (zero-order hold, the FMI Co-Simulation
//! semantics of an input set before `fmi2DoStep`). The drag terms `w|w|`,
//! `q|q|` have a discontinuous second derivative at zero, which lowers the
//! observed order near sign changes; at the default substep of 5 ms the
//! global error stays below 1e-8 relative (see `docs/plant-model.md`).

use crate::model::{Inputs, State, Vehicle};

/// Bounds beyond which the state is declared a runaway: the model is far
/// outside its validity (a REMUS-class vehicle moves at about 2 m/s).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StateBounds {
    /// Bound on `|u|` and `|w|` [m/s].
    pub speed: f64,
    /// Bound on `|q|` [rad/s].
    pub rate: f64,
    /// Bound on `|θ|` [rad] (many loops; only catches numerical blow-up).
    pub pitch: f64,
    /// Bound on `|z|` and `|x|` [m].
    pub position: f64,
}

impl StateBounds {
    /// The documented defaults: 100 m/s, 100 rad/s, 1e6 rad, 1e7 m.
    pub const DEFAULT: StateBounds = StateBounds {
        speed: 100.0,
        rate: 100.0,
        pitch: 1e6,
        position: 1e7,
    };

    /// The first component that is not finite or out of bounds, with its
    /// name, value and bound.
    pub fn violation(&self, s: &State) -> Option<(&'static str, f64, f64)> {
        // The common case first, in comparisons only (no table built).
        let within = |v: f64, bound: f64| v.is_finite() && v.abs() <= bound;
        if within(s.u, self.speed)
            && within(s.w, self.speed)
            && within(s.q, self.rate)
            && within(s.theta, self.pitch)
            && within(s.z, self.position)
            && within(s.x, self.position)
        {
            return None;
        }
        [
            ("u", s.u, self.speed),
            ("w", s.w, self.speed),
            ("q", s.q, self.rate),
            ("theta", s.theta, self.pitch),
            ("z", s.z, self.position),
            ("x", s.x, self.position),
        ]
        .into_iter()
        .find(|(_, v, bound)| !v.is_finite() || v.abs() > *bound)
    }
}

impl Default for StateBounds {
    fn default() -> Self {
        StateBounds::DEFAULT
    }
}

/// Why a step could not be completed. The caller keeps its state from before
/// the step.
#[derive(Clone, Debug, PartialEq)]
pub enum StepError {
    /// `h` is not finite and positive.
    BadStepSize(f64),
    /// `h / max_substep` exceeds the substep budget.
    TooManySubsteps {
        /// The requested step [s].
        h: f64,
        /// Substeps it would need.
        needed: f64,
        /// The budget.
        limit: u32,
    },
    /// The state left its bounds (or became NaN/Inf) during the step.
    Runaway {
        /// Offending state component.
        variable: &'static str,
        /// Its value.
        value: f64,
        /// The bound it broke.
        bound: f64,
        /// Time into the step at which it was detected [s].
        after: f64,
    },
    /// An input is NaN or infinite.
    BadInput(&'static str, f64),
}

impl std::fmt::Display for StepError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StepError::BadStepSize(h) => write!(f, "step size {h:e} must be finite and > 0"),
            StepError::TooManySubsteps { h, needed, limit } => write!(
                f,
                "step size {h:e} s needs {needed:e} substeps, more than the limit {limit}"
            ),
            StepError::Runaway {
                variable,
                value,
                bound,
                after,
            } => write!(
                f,
                "state {variable} = {value:e} left its bound |{variable}| <= {bound:e} \
                 {after:.6} s into the step"
            ),
            StepError::BadInput(name, v) => write!(f, "input {name} = {v} is not finite"),
        }
    }
}

impl std::error::Error for StepError {}

/// RK4 with a bounded substep.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Integrator {
    /// Largest substep [s].
    pub max_substep: f64,
    /// Largest number of substeps in one call.
    pub max_substeps: u32,
    /// Runaway detection bounds.
    pub bounds: StateBounds,
}

impl Integrator {
    /// Default substep [s]: 5 ms, two substeps per 10 ms communication step.
    pub const DEFAULT_MAX_SUBSTEP: f64 = 0.005;
    /// Default substep budget per call (1e7 substeps of 5 ms = 13.9 h).
    pub const DEFAULT_MAX_SUBSTEPS: u32 = 10_000_000;

    /// An integrator with the given substep and the default budget and bounds.
    pub fn new(max_substep: f64) -> Integrator {
        Integrator {
            max_substep,
            max_substeps: Self::DEFAULT_MAX_SUBSTEPS,
            bounds: StateBounds::DEFAULT,
        }
    }

    /// Number of substeps for a step `h`.
    pub fn substeps(&self, h: f64) -> Result<u32, StepError> {
        if !(h.is_finite() && h > 0.0) {
            return Err(StepError::BadStepSize(h));
        }
        // A tiny tolerance keeps h = 2 * max_substep (up to rounding) at 2.
        let needed = (h / self.max_substep * (1.0 - 1e-12)).ceil().max(1.0);
        if needed > f64::from(self.max_substeps) {
            return Err(StepError::TooManySubsteps {
                h,
                needed,
                limit: self.max_substeps,
            });
        }
        Ok(needed as u32)
    }

    /// Advance `state` by `h` with `inputs` held. On error the input state is
    /// untouched (it is passed by reference and only read).
    pub fn step(
        &self,
        vehicle: &Vehicle,
        state: &State,
        inputs: &Inputs,
        h: f64,
    ) -> Result<State, StepError> {
        for (name, v) in [
            ("F_P", inputs.f_p),
            ("delta", inputs.delta),
            ("Z_H", inputs.z_h),
            ("M_P", inputs.m_p),
        ] {
            if !v.is_finite() {
                return Err(StepError::BadInput(name, v));
            }
        }
        let n = self.substeps(h)?;
        let hs = h / f64::from(n);
        let mut s = *state;
        for k in 0..n {
            s = rk4(vehicle, &s, inputs, hs);
            if let Some((variable, value, bound)) = self.bounds.violation(&s) {
                return Err(StepError::Runaway {
                    variable,
                    value,
                    bound,
                    after: hs * f64::from(k + 1),
                });
            }
        }
        Ok(s)
    }
}

impl Default for Integrator {
    fn default() -> Self {
        Integrator::new(Self::DEFAULT_MAX_SUBSTEP)
    }
}

/// One classical RK4 substep.
#[inline]
pub fn rk4(vehicle: &Vehicle, s: &State, inputs: &Inputs, h: f64) -> State {
    let x0 = s.to_vector();
    let f = |x: &nalgebra::SVector<f64, 6>| {
        vehicle
            .derivatives(&State::from_vector(x), inputs)
            .to_vector()
    };
    let k1 = f(&x0);
    let k2 = f(&(x0 + k1 * (h / 2.0)));
    let k3 = f(&(x0 + k2 * (h / 2.0)));
    let k4 = f(&(x0 + k3 * h));
    State::from_vector(&(x0 + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0)))
}
