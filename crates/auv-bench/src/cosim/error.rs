//! The master's errors: each names the FMU instance and the variable or
//! call concerned.

use std::fmt;
use std::path::PathBuf;

/// What can go wrong in a co-simulation; each names the FMU instance and
/// the variable or call concerned.
#[derive(Debug, Clone, PartialEq)]
pub enum MasterError {
    /// An archive could not be extracted or loaded, or its model
    /// description read.
    Load {
        /// The archive.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// An instance, connection, signal or record names something that is
    /// not there.
    Unknown {
        /// What was looked for (`"instance"`, `"variable"`).
        what: &'static str,
        /// `fmu.variable` or the instance name.
        name: String,
    },
    /// A value cannot be given to a variable of this type.
    BadValue {
        /// `fmu.variable`.
        name: String,
        /// The value as given.
        value: String,
    },
    /// The system description itself is inconsistent.
    Description(String),
    /// An FMI call returned Discard, Error or Fatal (or `fmi2Instantiate`
    /// NULL).
    Call {
        /// The instance.
        fmu: String,
        /// The function.
        call: &'static str,
        /// Communication time.
        time: f64,
        /// The status returned.
        status: u32,
        /// The last messages the instance logged.
        log: Vec<String>,
    },
}

impl fmt::Display for MasterError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MasterError::Load { path, reason } => write!(f, "{}: {reason}", path.display()),
            MasterError::Unknown { what, name } => write!(f, "no {what} '{name}'"),
            MasterError::BadValue { name, value } => write!(f, "{name}: cannot set {value}"),
            MasterError::Description(text) => write!(f, "system description: {text}"),
            MasterError::Call {
                fmu,
                call,
                time,
                status,
                log,
            } => {
                let status = ["OK", "Warning", "Discard", "Error", "Fatal", "Pending"]
                    .get(*status as usize)
                    .copied()
                    .unwrap_or("unknown status");
                write!(f, "{fmu}: {call} at t = {time} returned {status}")?;
                for line in log {
                    write!(f, "\n  {line}")?;
                }
                Ok(())
            }
        }
    }
}

impl std::error::Error for MasterError {}
