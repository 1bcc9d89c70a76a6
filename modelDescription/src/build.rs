//! The body of an FMU crate's `build.rs`: validate the variable table, write
//! `modelDescription.xml`, `guid.txt`, `index.html` and `model.png` to
//! `OUT_DIR`, and restrict the cdylib's exported symbols to `fmi2*`.

use std::path::PathBuf;

use crate::doc::escape_html;
use crate::fmu::FmuInfo;
use crate::{generate, html_variable_table};

const STYLE: &str = "body { font-family: sans-serif; max-width: 60em; margin: 2em auto; \
line-height: 1.4; }\npre { background: #f4f4f4; padding: 1em; overflow-x: auto; }\n\
table.variables { border-collapse: collapse; font-size: 90%; }\n\
table.variables td, table.variables th { border: 1px solid #ccc; padding: 2px 6px; \
vertical-align: top; }\n";

/// `documentation/index.html`: a page with the FMU's identity, the body
/// fragment `body` (the model's equations, written by hand) and the
/// generated variable table.
pub fn html_page(info: &FmuInfo, guid: &str, body: &str) -> String {
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <title>{name} FMU</title>\n<style>\n{STYLE}</style>\n</head>\n<body>\n\
         <h1>{name}</h1>\n<p>FMI 2.0 Co-Simulation FMU, version {version}, GUID \
         <code>{guid}</code>.</p>\n{body}\n<h2>Variables</h2>\n{table}</body>\n</html>\n",
        name = escape_html(info.model_name),
        version = escape_html(info.version),
        guid = escape_html(guid),
        table = html_variable_table(info),
    )
}

/// Run from an FMU crate's `build.rs` with its table and the path of its
/// documentation body fragment (relative to the crate). Panics (failing the
/// build) on an invalid table or an I/O error: this runs at build time only.
pub fn build_fmu(info: &FmuInfo, body_fragment: &str) {
    println!("cargo:rerun-if-changed={body_fragment}");
    // Hide every symbol that comes from a dependency's archive (e.g. the
    // `callback_log` helper of fmi-sys): the FMU exports only fmi2*.
    println!("cargo:rustc-cdylib-link-arg=-Wl,--exclude-libs,ALL");
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    let generated = match generate(info) {
        Ok(g) => g,
        Err(e) => panic!("{} variable table: {e}", info.model_identifier),
    };
    let body =
        std::fs::read_to_string(body_fragment).unwrap_or_else(|e| panic!("{body_fragment}: {e}"));
    let write = |name: &str, text: &str| {
        std::fs::write(out.join(name), text).unwrap_or_else(|e| panic!("{name}: {e}"));
    };
    write("modelDescription.xml", &generated.xml);
    write("guid.txt", &generated.guid);
    write("index.html", &html_page(info, &generated.guid, &body));
    let png = crate::icon::model_png(info.icon, info.model_name);
    std::fs::write(out.join("model.png"), png).unwrap_or_else(|e| panic!("model.png: {e}"));
}
