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

/// The one list of the log categories every FMU of the project declares:
/// the [`Category`] enum, its names and [`LOG_CATEGORIES`] (the XML's
/// order) come from it, so an index can never point at another category.
macro_rules! log_categories {
    ($($(#[$doc:meta])* $variant:ident => $name:literal, $description:literal;)*) => {
        /// A declared log category; its discriminant indexes [`LOG_CATEGORIES`].
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub enum Category {
            $($(#[$doc])* $variant),*
        }

        /// The categories every FMU of the project declares, in this order.
        pub const LOG_CATEGORIES: &[LogCategory] =
            &[$(LogCategory { name: $name, description: $description }),*];

        impl Category {
            /// Every category, in [`LOG_CATEGORIES`] order.
            pub const ALL: &'static [Category] = &[$(Category::$variant),*];

            /// The declared name.
            pub const fn name(self) -> &'static str {
                LOG_CATEGORIES[self as usize].name
            }
        }
    };
}

log_categories! {
    /// Life-cycle events.
    Events => "logEvents", "Life-cycle events: instantiation, initialisation, termination, reset";
    /// Messages of `fmi2Warning` calls.
    StatusWarning => "logStatusWarning", "Messages of calls that return fmi2Warning";
    /// Messages of `fmi2Discard` calls.
    StatusDiscard => "logStatusDiscard", "Messages of calls that return fmi2Discard (e.g. a rejected step)";
    /// Messages of `fmi2Error` calls.
    StatusError => "logStatusError", "Messages of calls that return fmi2Error";
    /// Messages of `fmi2Fatal` calls.
    StatusFatal => "logStatusFatal", "Messages of calls that return fmi2Fatal";
    /// The switch for every category above (`fmi2SetDebugLogging` only).
    All => "logAll", "Every category above";
}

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
