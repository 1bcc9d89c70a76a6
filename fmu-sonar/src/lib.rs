//! AuvSonar: a two-beam sonar altimeter (`auv_devices::sonar`) over a
//! seabed profile (`auv_devices::seabed`) as an FMI 2.0 Co-Simulation FMU.
//!
//! `fmi2DoStep(t, h)` takes the pose set for the step as the pose at its
//! end (the plant's outputs at `t + h` in a Gauss-Seidel master that steps
//! the plant first, as the AuvDepthSensor does), pings at `t0 + k / rate`
//! and holds the readings; no output depends on an input at the same
//! communication point. `docs/sonar.md` has the geometry and the model.

// Code reachable from an exported FMI function must not panic on purpose:
// errors are values (statuses at the edge). Enforced by clippy in CI and by
// crates/fmi2-export/tests/no_panics.rs.
#![cfg_attr(
    not(test),
    deny(
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::panic,
        clippy::todo,
        clippy::unimplemented,
        clippy::unreachable
    )
)]

pub use fmu_tables::sonar as variables;

use std::path::{Path, PathBuf};

use auv_devices::seabed::{Profile, read_profile};
use auv_devices::sonar::{Pose, Reading, Sonar};
use fmi2_export::{FmuModel, Logger, ModelError, Setup, StepFailure, StepReport, Values};
use model_description::FmuInfo;
use variables::SonarSettings;

fmi2_export::generated_description!();

/// Value references, resolved from the table at compile time.
#[allow(missing_docs, non_upper_case_globals)]
pub mod vr {
    use super::variables::VARIABLES as T;
    use model_description::BaseType::{Boolean, Real, String};
    use model_description::vr_of;

    pub const x: u32 = vr_of(T, "x", Real);
    pub const z: u32 = vr_of(T, "z", Real);
    pub const theta: u32 = vr_of(T, "theta", Real);
    pub const range_down: u32 = vr_of(T, "range_down", Real);
    pub const valid_down: u32 = vr_of(T, "valid_down", Boolean);
    pub const range_forward: u32 = vr_of(T, "range_forward", Real);
    pub const valid_forward: u32 = vr_of(T, "valid_forward", Boolean);
    pub const altitude_true: u32 = vr_of(T, "altitude_true", Real);
    pub const seabed_file: u32 = vr_of(T, "seabed_file", String);
    // The settings' value references, emitted by their table.
    pub use super::variables::param_vr::*;
}

/// Why the seabed cannot be set up from `seabed_profile` and `seabed_file`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum SeabedChoice {
    /// `seabed_profile = 5` without a file.
    NoFile,
    /// A file given with a built-in profile selected.
    FileIgnored {
        /// The file.
        file: String,
        /// The selected profile's number.
        profile: i32,
    },
    /// A relative file, and the importer gave no resource directory.
    NoResources {
        /// The file.
        file: String,
    },
}

impl std::fmt::Display for SeabedChoice {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SeabedChoice::NoFile => {
                write!(
                    f,
                    "seabed_profile = 5 (points from a file) but seabed_file is empty"
                )
            }
            SeabedChoice::FileIgnored { file, profile } => write!(
                f,
                "seabed_file = '{file}' is set but seabed_profile = {profile} is a built-in \
                 profile; set seabed_profile = 5 to use the file, or clear seabed_file"
            ),
            SeabedChoice::NoResources { file } => write!(
                f,
                "seabed_file = '{file}' is relative, and the importer gave no file URI for \
                 the FMU's resources/ folder; give an absolute path"
            ),
        }
    }
}

impl std::error::Error for SeabedChoice {}

/// The FMU model: the settings, the sonar, its clock and held outputs.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SonarFmu {
    settings: SonarSettings,
    /// The seabed file as given (empty for a built-in profile).
    file: String,
    sonar: Sonar,
    clock: f64,
    out: [Reading; 2],
    altitude: f64,
}

fn settings(v: &Values) -> SonarSettings {
    let mut s = variables::SonarSettings::DEFAULT;
    variables::read_params(v, &mut s);
    s
}

fn pose(v: &Values) -> Pose {
    Pose {
        x: v.real(vr::x),
        z: v.real(vr::z),
        theta: v.real(vr::theta),
    }
}

/// The file a `seabed_file` value names: absolute as given, relative to
/// the resources/ folder otherwise.
fn seabed_path(file: &str, resources: Option<&Path>) -> Result<PathBuf, SeabedChoice> {
    let given = Path::new(file);
    if given.is_absolute() {
        return Ok(given.to_path_buf());
    }
    resources
        .map(|dir| dir.join(given))
        .ok_or_else(|| SeabedChoice::NoResources { file: file.into() })
}

/// The seabed the settings choose.
fn seabed(s: &SonarSettings, file: &str, resources: Option<&Path>) -> Result<Profile, ModelError> {
    match (s.seabed.profile(), file.is_empty()) {
        (Some(p), true) => Ok(p),
        (Some(_), false) => Err(ModelError::model(SeabedChoice::FileIgnored {
            file: file.into(),
            profile: s.seabed.kind as i32,
        })),
        (None, true) => Err(ModelError::model(SeabedChoice::NoFile)),
        (None, false) => {
            let path = seabed_path(file, resources).map_err(ModelError::model)?;
            read_profile(&path).map_err(ModelError::model)
        }
    }
}

impl SonarFmu {
    fn exact(&self, p: &Pose) -> Result<[Reading; 2], auv_devices::DeviceError> {
        Ok([self.sonar.exact(0, p)?, self.sonar.exact(1, p)?])
    }
}

impl FmuModel for SonarFmu {
    const INFO: &'static FmuInfo = &variables::INFO;
    const GUID: &'static str = GUID;

    fn initialize(v: &Values, setup: &Setup) -> Result<Self, ModelError> {
        let s = settings(v);
        let file = v.string(vr::seabed_file).to_owned();
        let profile = seabed(&s, &file, setup.resources)?;
        let p = pose(v);
        // The Integer parameter's bits, so every seed is distinct.
        let seed = u64::from(s.seed as u32);
        let sonar =
            Sonar::new(s.sonar, profile, seed, setup.start_time, p).map_err(ModelError::model)?;
        let mut fmu = SonarFmu {
            settings: s,
            file,
            out: sonar.readings(),
            altitude: sonar.altitude(&p).map_err(ModelError::model)?,
            sonar,
            clock: setup.start_time,
        };
        if s.ideal {
            fmu.out = fmu.exact(&p).map_err(ModelError::model)?;
        }
        Ok(fmu)
    }

    fn write_outputs(&self, v: &mut Values) {
        let [down, forward] = self.out;
        v.set_real(vr::range_down, down.range);
        v.set_boolean(vr::valid_down, down.valid);
        v.set_real(vr::range_forward, forward.range);
        v.set_boolean(vr::valid_forward, forward.valid);
        v.set_real(vr::altitude_true, self.altitude);
    }

    fn check_restored(&self, v: &Values) -> Result<(), ModelError> {
        if settings(v) != self.settings || v.string(vr::seabed_file) != self.file {
            return Err(ModelError::Mismatch("sonar"));
        }
        if !self.clock.is_finite() {
            return Err(ModelError::NotFinite("sonar clock"));
        }
        Ok(())
    }

    fn do_step(
        &mut self,
        v: &Values,
        _t: f64,
        h: f64,
        _log: &Logger,
    ) -> Result<StepReport, StepFailure> {
        let t_end = self.clock + h;
        let p = pose(v);
        let discard = |e: auv_devices::DeviceError| StepFailure::Discard(e.to_string());
        let altitude = self.sonar.altitude(&p).map_err(discard)?;
        if self.settings.ideal {
            self.out = self.exact(&p).map_err(discard)?;
        } else {
            // `Sonar::step` changes nothing when it refuses.
            self.sonar.step(t_end, p).map_err(discard)?;
            self.out = self.sonar.readings();
        }
        self.altitude = altitude;
        self.clock = t_end;
        Ok(StepReport::plain())
    }
}

fmi2_export::export_fmi2!(SonarFmu);
