//! Generates `modelDescription.xml`, the GUID and `documentation/index.html`
//! from the variable table in `src/variables.rs` (the same file the runtime
//! compiles), and restricts the exported symbols to `fmi2*`.

#[path = "src/variables.rs"]
#[allow(dead_code, missing_docs)]
mod variables;

fn main() {
    model_description::build::build_fmu(&variables::INFO, "doc/body.html");
}
