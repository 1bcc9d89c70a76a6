//! One variable table per FMU, turned into `modelDescription.xml`, its GUID
//! and the documentation table.
//!
//! This crate holds no FMI C types; it is used by each FMU's `build.rs`
//! (generation and validation) and by the runtime export layer (start values,
//! causality, bounds), so both read the very same table.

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

// Build-script code: a panic fails the build, which is what it should do.
#[allow(clippy::panic, clippy::expect_used)]
pub mod build;
pub mod doc;
pub mod fmu;
pub mod icon;
pub mod table;
pub mod units;
pub mod validate;
pub mod variable;
pub mod xml;

pub use doc::{html_variable_table, markdown_variable_table};
pub use fmu::{Capabilities, Category, DefaultExperiment, FmuInfo, LOG_CATEGORIES, LogCategory};
pub use icon::Icon;
pub use table::{MissingParameter, ValueSink, ValueSource};
pub use validate::validate;
pub use variable::{
    BaseType, Causality, Initial, VarType, Variability, Variable, concat, count_of, index_of, join,
    total_len, value_reference, vr_of,
};

use sha2::{Digest, Sha256};

/// The generated description of one FMU.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Generated {
    /// The complete `modelDescription.xml`, GUID filled in.
    pub xml: String,
    /// The GUID, `{xxxxxxxx-xxxx-8xxx-xxxx-xxxxxxxxxxxx}`.
    pub guid: String,
}

/// Why generation failed.
#[derive(Debug)]
pub enum GenerateError {
    /// The table breaks FMI rules; one message per finding.
    Invalid(Vec<String>),
    /// The serialiser failed.
    Xml(quick_xml::SeError),
}

impl std::fmt::Display for GenerateError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            GenerateError::Invalid(list) => {
                write!(f, "invalid variable table:\n  {}", list.join("\n  "))
            }
            GenerateError::Xml(e) => write!(f, "XML serialisation failed: {e}"),
        }
    }
}

impl std::error::Error for GenerateError {}

/// GUID of an XML text: SHA-256 of the text, first 128 bits, formatted as a
/// UUID with version 8 (custom) and the RFC 4122 variant.
pub fn guid_of(text: &str) -> String {
    let digest = Sha256::digest(text.as_bytes());
    let mut b = [0u8; 16];
    b.copy_from_slice(&digest[..16]);
    b[6] = (b[6] & 0x0f) | 0x80;
    b[8] = (b[8] & 0x3f) | 0x80;
    let hex: String = b.iter().map(|x| format!("{x:02x}")).collect();
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &hex[0..8],
        &hex[8..12],
        &hex[12..16],
        &hex[16..20],
        &hex[20..32]
    )
}

/// Validate `info` and generate its XML. The GUID is the hash of the XML
/// rendered with an empty GUID, so any change of the interface (a variable,
/// a unit, a start value, a flag) changes the GUID, and identical tables give
/// identical GUIDs. No timestamp is written: builds are reproducible.
pub fn generate(info: &FmuInfo) -> Result<Generated, GenerateError> {
    let findings = validate(info);
    if !findings.is_empty() {
        return Err(GenerateError::Invalid(findings));
    }
    let unsigned = xml::render(info, "").map_err(GenerateError::Xml)?;
    let guid = guid_of(&unsigned);
    let xml = xml::render(info, &guid).map_err(GenerateError::Xml)?;
    Ok(Generated { xml, guid })
}
