//! Generates `modelDescription.xml`, the GUID and `documentation/index.html`
//! from the variable table in `src/variables.rs` (the same file the runtime
//! compiles), and restricts the exported symbols to `fmi2*`.

use std::path::PathBuf;

#[path = "src/variables.rs"]
#[allow(dead_code, missing_docs)]
mod variables;

fn main() {
    println!("cargo:rerun-if-changed=src/variables.rs");
    println!("cargo:rerun-if-changed=doc/index.html");
    // Hide every symbol that comes from a dependency's archive (e.g. the
    // `callback_log` helper of fmi-sys): the FMU exports only fmi2*.
    println!("cargo:rustc-cdylib-link-arg=-Wl,--exclude-libs,ALL");

    let out = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    let generated = match model_description::generate(&variables::INFO) {
        Ok(g) => g,
        Err(e) => panic!("AuvController variable table: {e}"),
    };
    let template = std::fs::read_to_string("doc/index.html").expect("doc/index.html");
    let html = template
        .replace("{{GUID}}", &generated.guid)
        .replace("{{VERSION}}", variables::INFO.version)
        .replace(
            "{{VARIABLES}}",
            &model_description::html_variable_table(&variables::INFO),
        );
    std::fs::write(out.join("modelDescription.xml"), &generated.xml).expect("write XML");
    std::fs::write(out.join("guid.txt"), &generated.guid).expect("write GUID");
    std::fs::write(out.join("index.html"), html).expect("write documentation");
}
