//! What the controller did that its user should know of. The controller
//! records them as values; the FMU turns each into a logged message (a
//! recovery is an `fmi2Warning`, counted in the output `recoveries`).

use std::fmt;

/// An event of one command or prediction.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum ControllerEvent {
    /// No level-flight trim exists at the design speed `u` [m/s] for the
    /// internal model: the estimator's design point is level flight at
    /// rest and the look-ahead has no trim feed-forward (a recovery).
    NoTrim {
        /// The design speed [m/s].
        u: f64,
    },
    /// The depth law's fin command was not finite; 0 was commanded (a
    /// recovery).
    NonFiniteFin,
    /// The speed law's thrust command was not finite; 0 was commanded (a
    /// recovery).
    NonFiniteThrust,
    /// The estimate was not finite after a measurement update (or, with
    /// `after_prediction`, after the prediction over the step): it was
    /// restarted at the measurements (a recovery).
    EstimatorRestarted {
        /// Whether the prediction (not the update) produced it.
        after_prediction: bool,
    },
    /// Depth control engaged (the speed reached `u_min`): the estimator
    /// restarted at the measured depth and speed by design
    /// (docs/controller.md §3); not a recovery.
    DepthEngaged,
}

impl ControllerEvent {
    /// Whether the event is a recovery from something that went wrong
    /// (logged as a warning and counted), rather than a designed step.
    pub const fn is_recovery(self) -> bool {
        !matches!(self, ControllerEvent::DepthEngaged)
    }
}

impl fmt::Display for ControllerEvent {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ControllerEvent::NoTrim { u } => write!(
                f,
                "no level-flight trim of the internal model at u = {u} m/s: the estimator is \
                 designed at level flight at rest and the depth law has no trim feed-forward \
                 (check the vehicle parameters)"
            ),
            ControllerEvent::NonFiniteFin => {
                f.write_str("the fin command was not finite; delta = 0 commanded")
            }
            ControllerEvent::NonFiniteThrust => {
                f.write_str("the thrust command was not finite; F_P = 0 commanded")
            }
            ControllerEvent::EstimatorRestarted { after_prediction } => write!(
                f,
                "the estimate was not finite after the {}; the estimator restarted at the \
                 measured depth and speed",
                if *after_prediction {
                    "prediction over the step"
                } else {
                    "measurement update"
                }
            ),
            ControllerEvent::DepthEngaged => f.write_str(
                "depth control engaged (u >= u_min): the estimator restarted at the measured \
                 depth and speed",
            ),
        }
    }
}
