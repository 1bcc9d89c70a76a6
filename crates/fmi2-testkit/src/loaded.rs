//! An FMU's shared library loaded at run time (`dlopen` through
//! libloading), as a compiled host does: the [`Api`] of a packaged `.fmu`.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use crate::Api;

/// A loaded FMU binary and its function table; the library stays loaded as
/// long as this value lives.
pub struct LoadedFmu {
    /// The function table (pointers into the library).
    pub api: Api,
    /// `modelDescription.xml` of the archive.
    pub model_description: String,
    /// The GUID from `modelDescription.xml`.
    pub guid: String,
    /// Value reference by variable name (read from the XML once).
    value_references: HashMap<String, u32>,
    _dir: PathBuf,
    _lib: libloading::Library,
}

/// Every `<ScalarVariable name="..." ... valueReference="...">` of `xml`
/// (this project's generated XML writes `name` first).
fn value_references(xml: &str) -> HashMap<String, u32> {
    const OPEN: &str = "<ScalarVariable name=\"";
    let mut out = HashMap::new();
    for (at, _) in xml.match_indices(OPEN) {
        let rest = &xml[at + OPEN.len()..];
        let Some(tag) = rest.find('>').map(|end| &rest[..end]) else {
            continue;
        };
        let Some(name) = tag.split('"').next() else {
            continue;
        };
        let vr = tag
            .split("valueReference=\"")
            .nth(1)
            .and_then(|v| v.split('"').next())
            .and_then(|v| v.parse().ok());
        if let Some(vr) = vr {
            out.insert(name.to_owned(), vr);
        }
    }
    out
}

fn attribute<'a>(xml: &'a str, element: &str, name: &str) -> Option<&'a str> {
    let start = xml.find(&format!("<{element}"))?;
    let rest = &xml[start..];
    let end = rest.find('>')?;
    let tag = &rest[..end];
    let key = format!(" {name}=\"");
    let at = tag.find(&key)? + key.len();
    tag[at..].split('"').next()
}

/// A name part no other process or thread uses at the same time (process
/// id, thread, clock), for a cache's partial folders: processes in other
/// PID namespaces may share the cache.
fn unique_suffix() -> String {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    format!(
        "{}.{:?}.{nanos}",
        std::process::id(),
        std::thread::current().id()
    )
}

/// The bytes of the archive `fmu`.
fn read(fmu: &Path) -> Result<Vec<u8>, String> {
    std::fs::read(fmu).map_err(|e| format!("{}: {e}", fmu.display()))
}

/// Unpack `bytes` (the archive `fmu`, named in messages) into `dir`.
fn extract(fmu: &Path, bytes: &[u8], dir: &Path) -> Result<(), String> {
    zip::ZipArchive::new(std::io::Cursor::new(bytes))
        .and_then(|mut archive| archive.extract(dir))
        .map_err(|e| format!("{}: {e}", fmu.display()))
}

impl LoadedFmu {
    /// Extract `fmu` (a `.fmu` archive) into `work` and load
    /// `binaries/linux64/<modelIdentifier>.so`.
    pub fn open(fmu: &Path, work: &Path) -> Result<LoadedFmu, String> {
        let stem = fmu.file_stem().and_then(|s| s.to_str()).unwrap_or("fmu");
        let dir = work.join(stem);
        extract(fmu, &read(fmu)?, &dir)?;
        LoadedFmu::load(fmu, dir)
    }

    /// [`LoadedFmu::open`] through a cache of extracted archives shared by
    /// the processes that name the same `cache` folder: the archive goes
    /// to `cache/<hash>-<length>/` (a 64-bit SipHash of its bytes, 2
    /// instructions a byte where SHA-256 costs as much as the unpacking)
    /// the first time, unpacked from the bytes that were hashed into a
    /// folder of this process's own beside it and renamed into place, so
    /// that a concurrent process sees a whole folder or none, and is loaded
    /// from there every time. A folder without its `modelDescription.xml`
    /// is an error naming it.
    pub fn open_cached(fmu: &Path, cache: &Path) -> Result<LoadedFmu, String> {
        use std::hash::Hasher;
        let bytes = read(fmu)?;
        let mut hasher = std::hash::DefaultHasher::new();
        hasher.write(&bytes);
        let key = format!("{:016x}-{}", hasher.finish(), bytes.len());
        let dir = cache.join(&key);
        if !dir.is_dir() {
            let partial = cache.join(format!(".{key}.{}", unique_suffix()));
            if let Err(e) = extract(fmu, &bytes, &partial) {
                let _ = std::fs::remove_dir_all(&partial);
                return Err(e);
            }
            if std::fs::rename(&partial, &dir).is_err() {
                // Another process put the same archive in place first.
                let _ = std::fs::remove_dir_all(&partial);
                if !dir.is_dir() {
                    return Err(format!(
                        "{}: cannot cache it in {}",
                        fmu.display(),
                        dir.display()
                    ));
                }
            }
        }
        if !dir.join("modelDescription.xml").is_file() {
            return Err(format!(
                "{}: the cached copy {} has no modelDescription.xml (damaged: remove it)",
                fmu.display(),
                dir.display()
            ));
        }
        LoadedFmu::load(fmu, dir)
    }

    /// Load the extracted archive `dir` (of `fmu`, named in messages).
    fn load(fmu: &Path, dir: PathBuf) -> Result<LoadedFmu, String> {
        let xml = std::fs::read_to_string(dir.join("modelDescription.xml"))
            .map_err(|e| format!("{}: modelDescription.xml: {e}", fmu.display()))?;
        let id = attribute(&xml, "CoSimulation", "modelIdentifier")
            .ok_or("no CoSimulation modelIdentifier")?
            .to_owned();
        let guid = attribute(&xml, "fmiModelDescription", "guid")
            .ok_or("no guid")?
            .to_owned();
        let so = dir.join("binaries/linux64").join(format!("{id}.so"));
        // SAFETY: loading an FMU binary runs no initialisers of concern
        // (Rust cdylib); its functions are resolved by name below.
        let lib = unsafe { libloading::Library::new(&so) }
            .map_err(|e| format!("{}: {e}", so.display()))?;
        macro_rules! sym {
            ($name:literal) => {
                // SAFETY: the symbol has the FMI 2.0 signature of the field
                // it is stored in (checked by name); the library outlives
                // the pointer (both live in the returned value).
                Some(unsafe {
                    *lib.get(concat!($name, "\0").as_bytes())
                        .map_err(|e| format!("{}: {}: {e}", so.display(), $name))?
                })
            };
        }
        let api = Api {
            get_types_platform: sym!("fmi2GetTypesPlatform"),
            get_version: sym!("fmi2GetVersion"),
            set_debug_logging: sym!("fmi2SetDebugLogging"),
            instantiate: sym!("fmi2Instantiate"),
            free_instance: sym!("fmi2FreeInstance"),
            setup_experiment: sym!("fmi2SetupExperiment"),
            enter_initialization_mode: sym!("fmi2EnterInitializationMode"),
            exit_initialization_mode: sym!("fmi2ExitInitializationMode"),
            terminate: sym!("fmi2Terminate"),
            reset: sym!("fmi2Reset"),
            get_real: sym!("fmi2GetReal"),
            get_integer: sym!("fmi2GetInteger"),
            get_boolean: sym!("fmi2GetBoolean"),
            get_string: sym!("fmi2GetString"),
            set_real: sym!("fmi2SetReal"),
            set_integer: sym!("fmi2SetInteger"),
            set_boolean: sym!("fmi2SetBoolean"),
            set_string: sym!("fmi2SetString"),
            get_fmu_state: sym!("fmi2GetFMUstate"),
            set_fmu_state: sym!("fmi2SetFMUstate"),
            free_fmu_state: sym!("fmi2FreeFMUstate"),
            serialized_fmu_state_size: sym!("fmi2SerializedFMUstateSize"),
            serialize_fmu_state: sym!("fmi2SerializeFMUstate"),
            deserialize_fmu_state: sym!("fmi2DeSerializeFMUstate"),
            get_directional_derivative: sym!("fmi2GetDirectionalDerivative"),
            set_real_input_derivatives: sym!("fmi2SetRealInputDerivatives"),
            get_real_output_derivatives: sym!("fmi2GetRealOutputDerivatives"),
            do_step: sym!("fmi2DoStep"),
            cancel_step: sym!("fmi2CancelStep"),
            get_status: sym!("fmi2GetStatus"),
            get_real_status: sym!("fmi2GetRealStatus"),
            get_integer_status: sym!("fmi2GetIntegerStatus"),
            get_boolean_status: sym!("fmi2GetBooleanStatus"),
            get_string_status: sym!("fmi2GetStringStatus"),
        };
        Ok(LoadedFmu {
            api,
            value_references: value_references(&xml),
            model_description: xml,
            guid,
            _dir: dir,
            _lib: lib,
        })
    }

    /// The folder the archive was extracted to (its `resources/` is the
    /// instance's resource location).
    pub fn directory(&self) -> &Path {
        &self._dir
    }

    /// Value reference of the variable called `name` (this project's
    /// generated XML writes `name` first in `<ScalarVariable>`).
    pub fn vr(&self, name: &str) -> Option<u32> {
        self.value_references.get(name).copied()
    }
}
