//! Every workspace crate linked into an FMU denies, outside tests, the
//! clippy lints for explicit panics (`unwrap`, `expect`, `panic!`, `todo!`,
//! `unimplemented!`, `unreachable!`); CI runs `cargo clippy -- -D warnings`,
//! so none of them is reachable from an exported function. This test keeps
//! the attribute from being dropped, and keeps the list of linked crates
//! complete by following the FMU crates' path dependencies.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

const LINTS: [&str; 6] = [
    "clippy::unwrap_used",
    "clippy::expect_used",
    "clippy::panic",
    "clippy::todo",
    "clippy::unimplemented",
    "clippy::unreachable",
];

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Workspace crate directories reachable from `dir` through `[dependencies]`
/// (not dev- or build-dependencies) on workspace members.
fn linked(dir: &Path, seen: &mut BTreeSet<PathBuf>) {
    let dir = dir.canonicalize().expect("crate directory");
    if !seen.insert(dir.clone()) {
        return;
    }
    let manifest = std::fs::read_to_string(dir.join("Cargo.toml")).expect("Cargo.toml");
    let workspace = std::fs::read_to_string(root().join("Cargo.toml")).expect("workspace");
    let mut section = String::new();
    for line in manifest.lines().map(str::trim) {
        if line.starts_with('[') {
            section = line.to_owned();
            continue;
        }
        if section != "[dependencies]" {
            continue;
        }
        let Some(name) = line.split(['.', '=', ' ']).next().filter(|n| !n.is_empty()) else {
            continue;
        };
        // A workspace dependency with a path: `name = { path = "..." }` in
        // the workspace's [workspace.dependencies].
        let path = workspace
            .lines()
            .find(|l| l.trim_start().starts_with(&format!("{name} ")) && l.contains("path"))
            .and_then(|l| l.split("path").nth(1))
            .and_then(|rest| rest.split('"').nth(1));
        if let Some(path) = path {
            linked(&root().join(path), seen);
        }
    }
}

#[test]
fn every_crate_linked_into_an_fmu_denies_explicit_panics() {
    let mut crates = BTreeSet::new();
    for fmu in ["fmu-plant", "fmu-controller", "fmu-thruster", "fmu-sensor"] {
        linked(&root().join(fmu), &mut crates);
    }
    let names: Vec<String> = crates
        .iter()
        .map(|d| {
            d.file_name()
                .unwrap_or_default()
                .to_string_lossy()
                .into_owned()
        })
        .collect();
    for expected in [
        "fmu-plant",
        "fmu-controller",
        "fmi2-export",
        "auv-dynamics",
        "auv-control",
    ] {
        assert!(
            names.iter().any(|n| n == expected),
            "{expected} in {names:?}"
        );
    }
    for dir in &crates {
        let lib = std::fs::read_to_string(dir.join("src/lib.rs")).expect("lib.rs");
        let attr = lib
            .split("#![cfg_attr(")
            .nth(1)
            .and_then(|rest| rest.split(")]").next())
            .unwrap_or_else(|| panic!("{}: no #![cfg_attr(not(test), deny(..))]", dir.display()));
        assert!(attr.contains("not(test)"), "{}", dir.display());
        for lint in LINTS {
            assert!(attr.contains(lint), "{}: {lint} not denied", dir.display());
        }
    }
    println!("{} crates deny explicit panics: {names:?}", crates.len());
}
