//! `cargo xtask <command>`: project tasks.
//!
//! * `package [--out DIR] [--profile release|dev]`: build every FMU crate and
//!   write `DIR/<modelIdentifier>.fmu` (default `dist/`, release profile).
//! * `docs`: regenerate `docs/generated/*.md` from the variable tables.

use std::collections::HashMap;
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use model_description::FmuInfo;

// The FMU crates' variable tables (the FMU crates themselves are not
// linked: each exports the fmi2* symbols).
use fmu_tables::{
    controller as controller_variables, guidance as guidance_variables, plant as plant_variables,
    sensor as sensor_variables, sonar as sonar_variables, thruster as thruster_variables,
};

/// An FMU crate of the workspace.
struct FmuCrate {
    /// Cargo package name.
    package: &'static str,
    /// Library target name (the cdylib is `lib<target>.so`).
    lib_target: &'static str,
    /// The variable table (for the generated docs).
    info: &'static FmuInfo,
    /// A folder of the crate packed as the archive's `resources/`.
    resources: Option<&'static str>,
}

const FMUS: &[FmuCrate] = &[
    FmuCrate {
        package: "fmu-plant",
        lib_target: "auv_plant",
        info: &plant_variables::INFO,
        resources: None,
    },
    FmuCrate {
        package: "fmu-controller",
        lib_target: "auv_controller",
        info: &controller_variables::INFO,
        resources: None,
    },
    FmuCrate {
        package: "fmu-thruster",
        lib_target: "auv_thruster",
        info: &thruster_variables::INFO,
        resources: None,
    },
    FmuCrate {
        package: "fmu-sensor",
        lib_target: "auv_depth_sensor",
        info: &sensor_variables::INFO,
        resources: None,
    },
    FmuCrate {
        package: "fmu-sonar",
        lib_target: "auv_sonar",
        info: &sonar_variables::INFO,
        resources: Some("fmu-sonar/resources"),
    },
    FmuCrate {
        package: "fmu-guidance",
        lib_target: "auv_guidance",
        info: &guidance_variables::INFO,
        resources: None,
    },
];

const USAGE: &str = "usage: cargo xtask <command>

commands:
  package [--out DIR] [--profile release|dev]
        build the FMU crates and write DIR/<modelIdentifier>.fmu (default DIR = dist,
        profile release); each archive holds modelDescription.xml,
        binaries/linux64/<modelIdentifier>.so, documentation/index.html, model.png
        and, for AuvSonar, resources/ (its seabed profiles)
  docs  regenerate docs/generated/<model>-variables.md from the variable tables
  help  print this text";

fn workspace_root() -> PathBuf {
    let here = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    here.parent().map(Path::to_path_buf).unwrap_or(here)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        Some("package") => package(&args[1..]),
        Some("docs") => docs(),
        Some("help" | "--help" | "-h") | None => {
            println!("{USAGE}");
            Ok(())
        }
        Some(other) => Err(format!("unknown command '{other}'\n\n{USAGE}")),
    };
    if let Err(e) = result {
        eprintln!("xtask: {e}");
        std::process::exit(1);
    }
}

/// What `cargo build --message-format=json` reports for one FMU crate.
#[derive(Default)]
struct BuildOutput {
    out_dir: Option<PathBuf>,
    cdylib: Option<PathBuf>,
}

fn build(profile: &str) -> Result<HashMap<&'static str, BuildOutput>, String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let mut cmd = Command::new(cargo);
    cmd.current_dir(workspace_root()).args([
        "build",
        "--message-format=json-render-diagnostics",
        "--profile",
        profile,
    ]);
    for f in FMUS {
        cmd.args(["--package", f.package]);
    }
    let mut child = cmd
        .stdout(Stdio::piped())
        .spawn()
        .map_err(|e| format!("cannot run cargo: {e}"))?;
    let stdout = child.stdout.take().ok_or("no cargo stdout")?;
    let mut outputs: HashMap<&'static str, BuildOutput> = HashMap::new();
    for line in BufReader::new(stdout).lines() {
        let line = line.map_err(|e| e.to_string())?;
        let Ok(msg) = serde_json::from_str::<serde_json::Value>(&line) else {
            continue;
        };
        let package_id = msg["package_id"].as_str().unwrap_or_default();
        for f in FMUS {
            // package ids look like "path+file:///…/fmu-plant#0.1.0"
            if !package_id.contains(&format!("/{}#", f.package)) {
                continue;
            }
            let entry = outputs.entry(f.package).or_default();
            match msg["reason"].as_str() {
                Some("build-script-executed") => {
                    entry.out_dir = msg["out_dir"].as_str().map(PathBuf::from);
                }
                Some("compiler-artifact") if msg["target"]["name"] == f.lib_target => {
                    let files = msg["filenames"].as_array().cloned().unwrap_or_default();
                    entry.cdylib = files
                        .iter()
                        .filter_map(|p| p.as_str())
                        .find(|p| p.ends_with(".so"))
                        .map(PathBuf::from);
                }
                _ => {}
            }
        }
    }
    let status = child.wait().map_err(|e| e.to_string())?;
    if !status.success() {
        return Err(format!("cargo build failed ({status})"));
    }
    Ok(outputs)
}

fn read(path: &Path) -> Result<Vec<u8>, String> {
    std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))
}

fn package(args: &[String]) -> Result<(), String> {
    let mut out = workspace_root().join("dist");
    let mut profile = "release".to_owned();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--out" => out = PathBuf::from(it.next().ok_or("--out needs a directory")?),
            "--profile" => profile = it.next().ok_or("--profile needs a name")?.clone(),
            other => return Err(format!("unknown option '{other}'\n\n{USAGE}")),
        }
    }
    let outputs = build(&profile)?;
    std::fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;
    for f in FMUS {
        let built = outputs
            .get(f.package)
            .ok_or_else(|| format!("cargo reported nothing for {}", f.package))?;
        let out_dir = built
            .out_dir
            .as_ref()
            .ok_or("no build-script output directory")?;
        let so = built.cdylib.as_ref().ok_or("no cdylib artifact")?;
        let xml = read(&out_dir.join("modelDescription.xml"))?;
        let guid =
            String::from_utf8(read(&out_dir.join("guid.txt"))?).map_err(|e| e.to_string())?;
        let doc = read(&out_dir.join("index.html"))?;
        let icon = read(&out_dir.join("model.png"))?;
        let binary = read(so)?;
        if !binary.windows(guid.len()).any(|w| w == guid.as_bytes()) {
            return Err(format!(
                "{}: the binary does not contain the GUID {guid} of its modelDescription.xml",
                so.display()
            ));
        }
        let id = f.info.model_identifier;
        let path = out.join(format!("{id}.fmu"));
        let so_name = format!("binaries/linux64/{id}.so");
        let mut entries: Vec<(String, Vec<u8>, u32)> = vec![
            ("modelDescription.xml".into(), xml, 0o644),
            (so_name, binary, 0o755),
            ("documentation/index.html".into(), doc, 0o644),
            ("model.png".into(), icon, 0o644),
        ];
        if let Some(dir) = f.resources {
            entries.extend(resource_entries(&workspace_root().join(dir))?);
        }
        let borrowed: Vec<(&str, &[u8], u32)> = entries
            .iter()
            .map(|(n, d, m)| (n.as_str(), d.as_slice(), *m))
            .collect();
        write_fmu(&path, &borrowed)?;
        println!(
            "{}  ({} bytes, GUID {guid})",
            path.display(),
            std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0)
        );
    }
    Ok(())
}

/// The files of `dir` (not recursive), sorted, as `resources/<name>`.
fn resource_entries(dir: &Path) -> Result<Vec<(String, Vec<u8>, u32)>, String> {
    let mut names: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| format!("{}: {e}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file())
        .collect();
    names.sort();
    names
        .into_iter()
        .map(|p| {
            let name = p
                .file_name()
                .and_then(|n| n.to_str())
                .ok_or_else(|| format!("{}: not a UTF-8 file name", p.display()))?;
            Ok((format!("resources/{name}"), read(&p)?, 0o644))
        })
        .collect()
}

/// Write a ZIP that every FMI importer reads: deflate, no ZIP64, `/`
/// separators, fixed timestamps (reproducible archives).
fn write_fmu(path: &Path, entries: &[(&str, &[u8], u32)]) -> Result<(), String> {
    use zip::write::SimpleFileOptions;
    let file = std::fs::File::create(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    for (name, data, mode) in entries {
        let options = SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated)
            .large_file(false)
            .last_modified_time(zip::DateTime::default())
            .unix_permissions(*mode);
        zip.start_file(*name, options).map_err(|e| e.to_string())?;
        zip.write_all(data).map_err(|e| e.to_string())?;
    }
    zip.finish().map_err(|e| e.to_string())?;
    Ok(())
}

fn docs() -> Result<(), String> {
    let dir = workspace_root().join("docs").join("generated");
    std::fs::create_dir_all(&dir).map_err(|e| e.to_string())?;
    for f in FMUS {
        let path = dir.join(format!("{}-variables.md", f.info.model_identifier));
        std::fs::write(&path, generated_doc(f.info)).map_err(|e| e.to_string())?;
        println!("{}", path.display());
    }
    Ok(())
}

/// The generated variable-table page for one FMU.
fn generated_doc(info: &FmuInfo) -> String {
    format!(
        "# {} variables\n\n<!-- generated by `cargo xtask docs` from the variable table; do not edit -->\n\n{}\n",
        info.model_name,
        model_description::markdown_variable_table(info)
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `docs/generated/` is committed; it must equal what the variable tables
    /// produce now (run `cargo xtask docs` after changing a table).
    #[test]
    fn generated_docs_are_current() {
        for f in FMUS {
            let path = workspace_root()
                .join("docs/generated")
                .join(format!("{}-variables.md", f.info.model_identifier));
            let on_disk = std::fs::read_to_string(&path).unwrap_or_default();
            assert!(
                on_disk == generated_doc(f.info),
                "{} is stale: run `cargo xtask docs`",
                path.display()
            );
        }
    }
}
