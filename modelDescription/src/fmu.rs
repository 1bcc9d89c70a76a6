//! FMU-level metadata: identity, capabilities, default experiment and the
//! log categories every FMU of the project declares.

use crate::icon::Icon;
use crate::variable::Variable;

/// `<DefaultExperiment>` (§2.2.5). For Co-Simulation `step_size` is the
/// preferred communication step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DefaultExperiment {
    /// Start time [s].
    pub start_time: f64,
    /// Stop time [s].
    pub stop_time: f64,
    /// Relative tolerance (informative for fixed-step models).
    pub tolerance: f64,
    /// Preferred communication step [s].
    pub step_size: f64,
}

/// Co-Simulation capability flags that differ from the FMI defaults.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Capabilities {
    /// `canHandleVariableCommunicationStepSize`.
    pub variable_step: bool,
    /// `canGetAndSetFMUstate`.
    pub get_set_state: bool,
    /// `canSerializeFMUstate` (implies `get_set_state`).
    pub serialize_state: bool,
}

/// A log category (§2.2.4).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LogCategory {
    /// Category name passed to the logger.
    pub name: &'static str,
    /// What the category carries.
    pub description: &'static str,
}

/// The categories every FMU of the project declares, in this order. The
/// runtime's category enum indexes this slice.
pub const LOG_CATEGORIES: &[LogCategory] = &[
    LogCategory {
        name: "logEvents",
        description: "Life-cycle events: instantiation, initialisation, termination, reset",
    },
    LogCategory {
        name: "logStatusWarning",
        description: "Messages of calls that return fmi2Warning",
    },
    LogCategory {
        name: "logStatusDiscard",
        description: "Messages of calls that return fmi2Discard (e.g. a rejected step)",
    },
    LogCategory {
        name: "logStatusError",
        description: "Messages of calls that return fmi2Error",
    },
    LogCategory {
        name: "logStatusFatal",
        description: "Messages of calls that return fmi2Fatal",
    },
    LogCategory {
        name: "logAll",
        description: "Every category above",
    },
];

/// Everything `build.rs` needs to write one modelDescription.xml.
#[derive(Clone, Copy, Debug)]
pub struct FmuInfo {
    /// `modelName`.
    pub model_name: &'static str,
    /// `CoSimulation/@modelIdentifier`; also the shared-object basename.
    pub model_identifier: &'static str,
    /// One-line description.
    pub description: &'static str,
    /// FMU version string.
    pub version: &'static str,
    /// Author / organisation.
    pub author: &'static str,
    /// Licence.
    pub license: &'static str,
    /// Generating tool.
    pub generation_tool: &'static str,
    /// The variable table.
    pub variables: &'static [Variable],
    /// Default experiment.
    pub default_experiment: DefaultExperiment,
    /// Capability flags.
    pub capabilities: Capabilities,
    /// The glyph of `model.png`.
    pub icon: Icon,
}

impl FmuInfo {
    /// An FMU of this project: `modelName` = `modelIdentifier`, the
    /// project's author and licence, the paper's default experiment (0-90 s,
    /// tolerance 1e-6, 10 ms steps), variable communication steps and FMU
    /// state (get/set and serialisation) supported.
    pub const fn project(
        model_identifier: &'static str,
        description: &'static str,
        version: &'static str,
        generation_tool: &'static str,
        variables: &'static [Variable],
    ) -> FmuInfo {
        FmuInfo {
            model_name: model_identifier,
            model_identifier,
            description,
            version,
            author: "AUV FMU project",
            license: "MIT OR Apache-2.0",
            generation_tool,
            variables,
            default_experiment: DefaultExperiment {
                start_time: 0.0,
                stop_time: 90.0,
                tolerance: 1e-6,
                step_size: 0.01,
            },
            capabilities: Capabilities {
                variable_step: true,
                get_set_state: true,
                serialize_state: true,
            },
            icon: Icon::Name,
        }
    }

    /// The same FMU with `icon` as the glyph of its `model.png`.
    pub const fn with_icon(mut self, icon: Icon) -> FmuInfo {
        self.icon = icon;
        self
    }
}
