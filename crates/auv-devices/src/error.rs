//! Why a device cannot be built or stepped (the FMU crates turn these into
//! `fmi2Error` / `fmi2Discard` with the text of [`DeviceError`]'s `Display`).

use std::fmt;

/// A device setting or step that is refused.
#[derive(Clone, Debug, PartialEq)]
pub enum DeviceError {
    /// A setting is not finite.
    NotFinite {
        /// The parameter's FMI name.
        name: String,
        /// Its value.
        value: f64,
    },
    /// A setting that must be `>= 0` is negative.
    Negative {
        /// The parameter's FMI name.
        name: String,
        /// Its value.
        value: f64,
    },
    /// A setting that must be `> 0` is not.
    NotPositive {
        /// The parameter's FMI name.
        name: String,
        /// Its value.
        value: f64,
    },
    /// A setting outside its range.
    Range {
        /// The parameter's FMI name.
        name: String,
        /// Its value.
        value: f64,
        /// The range `[lower, upper]`.
        range: (f64, f64),
    },
    /// A seabed from points has none.
    NoPoints,
    /// A seabed file cannot be read or parsed.
    SeabedFile {
        /// The file's path.
        file: String,
        /// The 1-based line (0: the file as a whole).
        line: usize,
        /// What is wrong.
        what: String,
    },
    /// A beam's window on a sampled seabed needs too many vertices.
    Window {
        /// Window start [m].
        a: f64,
        /// Window end [m].
        b: f64,
    },
    /// The propeller's geometry or `K_T(0)` is not positive.
    PropellerGeometry {
        /// `rho`, `D_prop`, `K_T0`.
        values: [f64; 3],
    },
    /// `K_T1`, `tau_motor` negative or `wake_fraction` outside `[0, 1)`.
    PropellerShape {
        /// `K_T1`, `tau_motor`, `wake_fraction`.
        values: [f64; 3],
    },
    /// The rpm or thrust limits do not bracket 0.
    Limits {
        /// `rpm_min`, `rpm_max` [rpm], `thrust_min`, `thrust_max` [N].
        values: [f64; 4],
    },
    /// The latency needs more buffered values than a channel keeps.
    HistoryFull {
        /// The channel's latency [s].
        latency: f64,
        /// The buffer's size.
        capacity: usize,
    },
    /// The step ends at a sample index beyond the exact range.
    SampleIndex {
        /// The step's end [s].
        t_end: f64,
        /// Its sample index.
        index: f64,
        /// The sample rate [Hz].
        rate: f64,
        /// The largest index allowed.
        max: f64,
    },
}

impl fmt::Display for DeviceError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DeviceError::NotFinite { name, value } => write!(f, "{name} = {value} is not finite"),
            DeviceError::Negative { name, value } => write!(f, "{name} = {value} must be >= 0"),
            DeviceError::NotPositive { name, value } => write!(f, "{name} = {value} must be > 0"),
            DeviceError::Range {
                name,
                value,
                range: (lo, hi),
            } => write!(f, "{name} = {value} is outside [{lo}, {hi}]"),
            DeviceError::NoPoints => write!(f, "the seabed profile has no points"),
            DeviceError::SeabedFile {
                file,
                line: 0,
                what,
            } => {
                write!(f, "seabed file '{file}': {what}")
            }
            DeviceError::SeabedFile { file, line, what } => {
                write!(f, "seabed file '{file}', line {line}: {what}")
            }
            DeviceError::Window { a, b } => write!(
                f,
                "the seabed window [{a}, {b}] m needs more than {} vertices",
                crate::seabed::MAX_VERTICES
            ),
            DeviceError::PropellerGeometry { values: [a, b, c] } => {
                write!(f, "need rho > 0, D_prop > 0, K_T0 > 0; got {a}, {b}, {c}")
            }
            DeviceError::PropellerShape { values: [a, b, c] } => write!(
                f,
                "need K_T1 >= 0, tau_motor >= 0, 0 <= wake_fraction < 1; got {a}, {b}, {c}"
            ),
            DeviceError::Limits {
                values: [a, b, c, d],
            } => write!(
                f,
                "need rpm_min <= 0 <= rpm_max and thrust_min <= 0 <= thrust_max; got [{a}, {b}] \
                 rpm, [{c}, {d}] N"
            ),
            DeviceError::HistoryFull { latency, capacity } => write!(
                f,
                "latency {latency} s needs more than {capacity} buffered values at this step size"
            ),
            DeviceError::SampleIndex {
                t_end,
                index,
                rate,
                max,
            } => write!(
                f,
                "t = {t_end} s is sample {index:e} at {rate} Hz, beyond {max:e}"
            ),
        }
    }
}

impl std::error::Error for DeviceError {}
