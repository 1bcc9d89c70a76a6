//! The system description `auv-master` reads (JSON, as
//! `auvsim.native.describe` writes it) and the variables of a model
//! description.

use std::collections::HashMap;
use std::path::PathBuf;

use serde::Deserialize;
use serde_json::Value;

/// The base type of a variable (an Enumeration is set and read as an
/// Integer).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// `fmi2Real`.
    Real,
    /// `fmi2Integer` (and Enumeration).
    Integer,
    /// `fmi2Boolean`.
    Boolean,
    /// `fmi2String`.
    String,
}

/// The kinds in the order the fmpy master sets them.
pub(super) const SET_ORDER: [Kind; 4] = [Kind::Real, Kind::Integer, Kind::Boolean, Kind::String];

/// A variable of a model description: its value reference and base type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Variable {
    /// `valueReference`.
    pub vr: u32,
    /// The base type.
    pub kind: Kind,
}

/// The variables of a `modelDescription.xml` by name.
pub fn variables(xml: &str) -> Result<HashMap<String, Variable>, String> {
    use quick_xml::events::Event;
    let mut reader = quick_xml::Reader::from_str(xml);
    let mut out = HashMap::new();
    let mut open: Option<(String, u32)> = None;
    loop {
        let event = reader.read_event().map_err(|e| e.to_string())?;
        let element = match &event {
            Event::Start(e) | Event::Empty(e) => e,
            Event::Eof => return Ok(out),
            _ => continue,
        };
        let attribute = |key: &str| -> Result<Option<String>, String> {
            for a in element.attributes() {
                let a = a.map_err(|e| e.to_string())?;
                if a.key.0 == key {
                    let v = a
                        .normalized_value(quick_xml::XmlVersion::Implicit1_0)
                        .map_err(|e| e.to_string())?;
                    return Ok(Some(v.into_owned()));
                }
            }
            Ok(None)
        };
        match element.name().0 {
            "ScalarVariable" => {
                let name = attribute("name")?.ok_or("a ScalarVariable has no name")?;
                let vr = attribute("valueReference")?
                    .and_then(|v| v.parse().ok())
                    .ok_or_else(|| format!("{name}: no valueReference"))?;
                open = Some((name, vr));
            }
            tag => {
                let kind = match tag {
                    "Real" => Kind::Real,
                    "Integer" | "Enumeration" => Kind::Integer,
                    "Boolean" => Kind::Boolean,
                    "String" => Kind::String,
                    _ => continue,
                };
                if let Some((name, vr)) = open.take() {
                    out.insert(name, Variable { vr, kind });
                }
            }
        }
    }
}

/// An input signal, a function of the communication time `t`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum Signal {
    /// `value`.
    Constant {
        /// The value.
        value: f64,
    },
    /// `amplitude * sin(omega * t + phase)`.
    Sine {
        /// Amplitude.
        amplitude: f64,
        /// Angular frequency [rad/s].
        omega: f64,
        /// Phase [rad].
        phase: f64,
    },
    /// `amplitude * cos(omega * t + phase)`.
    Cosine {
        /// Amplitude.
        amplitude: f64,
        /// Angular frequency [rad/s].
        omega: f64,
        /// Phase [rad].
        phase: f64,
    },
    /// `values[k]` at `t = start + k step` (the communication points; the
    /// system's start and step, checked when the run is wired).
    Samples {
        /// Time of the first value [s].
        start: f64,
        /// Spacing [s].
        step: f64,
        /// One value per communication point.
        values: Vec<f64>,
    },
}

impl Signal {
    /// The value at `t` (the same expression as `auvsim.master`'s signal
    /// classes, so the same bits).
    pub fn at(&self, t: f64) -> f64 {
        match *self {
            Signal::Constant { value } => value,
            Signal::Samples {
                start,
                step,
                ref values,
            } => {
                let k = ((t - start) / step).round().max(0.0) as usize;
                values.get(k).or(values.last()).copied().unwrap_or(f64::NAN)
            }
            Signal::Sine {
                amplitude,
                omega,
                phase,
            } => amplitude * (omega * t + phase).sin(),
            Signal::Cosine {
                amplitude,
                omega,
                phase,
            } => amplitude * (omega * t + phase).cos(),
        }
    }
}

/// How the FMUs exchange values within a communication step.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum Coupling {
    /// One after the other in `order`, each from the latest outputs.
    #[default]
    GaussSeidel,
    /// All from the outputs at the start of the step.
    Jacobi,
}

/// A co-simulation as `auvsim.scenarios.System` describes it, with the run's
/// times. Maps are lists of pairs so that their order is the Python dicts'.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct System {
    /// Instance name and archive, in the order the FMUs are instantiated.
    pub fmus: Vec<(String, PathBuf)>,
    /// `"a.x -> b.y"`: `b.y := a.x` at every communication point.
    pub connections: Vec<String>,
    /// Stepping order (instance names).
    pub order: Vec<String>,
    /// Gauss-Seidel (default) or Jacobi.
    #[serde(default)]
    pub coupling: Coupling,
    /// Start values per instance (numbers, booleans or strings, converted
    /// to each variable's type as the fmpy master does).
    #[serde(default)]
    pub start_values: Vec<(String, Vec<(String, Value)>)>,
    /// Input signals per instance.
    #[serde(default)]
    pub signals: Vec<(String, Vec<(String, Signal)>)>,
    /// Recorded variables per instance (the columns after `time`).
    pub record: Vec<(String, Vec<String>)>,
    /// Start time [s].
    #[serde(default)]
    pub start_time: f64,
    /// Stop time [s], a whole number of steps after the start.
    pub stop_time: f64,
    /// Communication step [s].
    pub step: f64,
}
