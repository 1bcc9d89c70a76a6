//! Generates `modelDescription.xml`, the GUID, `documentation/index.html`
//! and `model.png` from the FMU's variable table (`fmu_tables::guidance`, the
//! same table the runtime uses), and restricts the exported symbols to
//! `fmi2*`.

fn main() {
    model_description::build::build_fmu(&fmu_tables::guidance::INFO, "doc/body.html");
}
