//! `modelDescription.xml` as typed records serialised with `quick-xml`'s
//! serde support.
//!
//! The records mirror `fmi2ModelDescription.xsd` (v2.0.5) field by field and
//! in the schema's element order; serde writes the fields in declaration
//! order and `quick-xml` does the escaping. (The `fmi-schema` crate's FMI 2
//! types were considered: they serialise the top-level children in an order
//! the XSD rejects, cannot express `dependencies=""` as distinct from an
//! absent attribute, and have no `unit`/`min`/`max` on `<Real>`.)

use serde::Serialize;

use crate::fmu::{FmuInfo, LOG_CATEGORIES};
use crate::units;
use crate::validate::is_initial_unknown;
use crate::variable::{Causality, VarType, value_reference};

/// Format a double so that it parses back to the same value (shortest
/// round-trip representation; exponent form for very large/small numbers).
pub fn format_f64(x: f64) -> String {
    let a = x.abs();
    if a != 0.0 && !(1e-5..1e16).contains(&a) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

fn flag(b: bool) -> Option<&'static str> {
    b.then_some("true")
}

#[derive(Serialize)]
#[serde(rename = "fmiModelDescription")]
struct ModelDescription {
    #[serde(rename = "@fmiVersion")]
    fmi_version: &'static str,
    #[serde(rename = "@modelName")]
    model_name: &'static str,
    #[serde(rename = "@guid")]
    guid: String,
    #[serde(rename = "@description")]
    description: &'static str,
    #[serde(rename = "@author")]
    author: &'static str,
    #[serde(rename = "@version")]
    version: &'static str,
    #[serde(rename = "@license")]
    license: &'static str,
    #[serde(rename = "@generationTool")]
    generation_tool: &'static str,
    #[serde(rename = "@variableNamingConvention")]
    naming: &'static str,
    #[serde(rename = "@numberOfEventIndicators")]
    event_indicators: u32,
    #[serde(rename = "CoSimulation")]
    co_simulation: CoSimulation,
    #[serde(rename = "UnitDefinitions", skip_serializing_if = "Option::is_none")]
    unit_definitions: Option<UnitDefinitions>,
    #[serde(rename = "LogCategories")]
    log_categories: LogCategories,
    #[serde(rename = "DefaultExperiment")]
    default_experiment: DefaultExperiment,
    #[serde(rename = "ModelVariables")]
    model_variables: ModelVariables,
    #[serde(rename = "ModelStructure")]
    model_structure: ModelStructure,
}

#[derive(Serialize)]
struct CoSimulation {
    #[serde(rename = "@modelIdentifier")]
    model_identifier: &'static str,
    #[serde(rename = "@needsExecutionTool")]
    needs_execution_tool: &'static str,
    #[serde(
        rename = "@canHandleVariableCommunicationStepSize",
        skip_serializing_if = "Option::is_none"
    )]
    variable_step: Option<&'static str>,
    #[serde(rename = "@canInterpolateInputs")]
    can_interpolate_inputs: &'static str,
    #[serde(rename = "@maxOutputDerivativeOrder")]
    max_output_derivative_order: u32,
    #[serde(rename = "@canRunAsynchronuously")]
    can_run_asynchronuously: &'static str,
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess")]
    once_per_process: &'static str,
    #[serde(rename = "@canNotUseMemoryManagementFunctions")]
    no_memory_functions: &'static str,
    #[serde(
        rename = "@canGetAndSetFMUstate",
        skip_serializing_if = "Option::is_none"
    )]
    get_set_state: Option<&'static str>,
    #[serde(
        rename = "@canSerializeFMUstate",
        skip_serializing_if = "Option::is_none"
    )]
    serialize_state: Option<&'static str>,
    #[serde(rename = "@providesDirectionalDerivative")]
    directional_derivative: &'static str,
}

#[derive(Serialize)]
struct UnitDefinitions {
    #[serde(rename = "Unit")]
    units: Vec<UnitXml>,
}

#[derive(Serialize)]
struct UnitXml {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "BaseUnit")]
    base: BaseUnitXml,
    #[serde(rename = "DisplayUnit")]
    display: Vec<DisplayUnitXml>,
}

#[derive(Serialize)]
struct BaseUnitXml {
    #[serde(rename = "@kg", skip_serializing_if = "Option::is_none")]
    kg: Option<i8>,
    #[serde(rename = "@m", skip_serializing_if = "Option::is_none")]
    m: Option<i8>,
    #[serde(rename = "@s", skip_serializing_if = "Option::is_none")]
    s: Option<i8>,
    #[serde(rename = "@rad", skip_serializing_if = "Option::is_none")]
    rad: Option<i8>,
    #[serde(rename = "@factor", skip_serializing_if = "Option::is_none")]
    factor: Option<String>,
}

#[derive(Serialize)]
struct DisplayUnitXml {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "@factor")]
    factor: String,
    #[serde(rename = "@offset", skip_serializing_if = "Option::is_none")]
    offset: Option<String>,
}

#[derive(Serialize)]
struct LogCategories {
    #[serde(rename = "Category")]
    categories: Vec<CategoryXml>,
}

#[derive(Serialize)]
struct CategoryXml {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "@description")]
    description: &'static str,
}

#[derive(Serialize)]
struct DefaultExperiment {
    #[serde(rename = "@startTime")]
    start_time: String,
    #[serde(rename = "@stopTime")]
    stop_time: String,
    #[serde(rename = "@tolerance")]
    tolerance: String,
    #[serde(rename = "@stepSize")]
    step_size: String,
}

#[derive(Serialize)]
struct ModelVariables {
    #[serde(rename = "ScalarVariable")]
    variables: Vec<ScalarVariable>,
}

#[derive(Serialize)]
struct ScalarVariable {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "@valueReference")]
    value_reference: u32,
    #[serde(rename = "@description", skip_serializing_if = "str::is_empty")]
    description: &'static str,
    #[serde(rename = "@causality")]
    causality: &'static str,
    #[serde(rename = "@variability")]
    variability: &'static str,
    #[serde(rename = "@initial", skip_serializing_if = "Option::is_none")]
    initial: Option<&'static str>,
    #[serde(rename = "$value")]
    ty: TypeXml,
}

#[derive(Serialize)]
enum TypeXml {
    Real {
        #[serde(rename = "@unit", skip_serializing_if = "Option::is_none")]
        unit: Option<&'static str>,
        #[serde(rename = "@displayUnit", skip_serializing_if = "Option::is_none")]
        display_unit: Option<&'static str>,
        #[serde(rename = "@min", skip_serializing_if = "Option::is_none")]
        min: Option<String>,
        #[serde(rename = "@max", skip_serializing_if = "Option::is_none")]
        max: Option<String>,
        #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
        start: Option<String>,
    },
    Integer {
        #[serde(rename = "@min", skip_serializing_if = "Option::is_none")]
        min: Option<i32>,
        #[serde(rename = "@max", skip_serializing_if = "Option::is_none")]
        max: Option<i32>,
        #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
        start: Option<i32>,
    },
    Boolean {
        #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
        start: Option<&'static str>,
    },
    String {
        #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
        start: Option<&'static str>,
    },
}

#[derive(Serialize)]
struct ModelStructure {
    #[serde(rename = "Outputs", skip_serializing_if = "Option::is_none")]
    outputs: Option<UnknownList>,
    #[serde(rename = "InitialUnknowns", skip_serializing_if = "Option::is_none")]
    initial_unknowns: Option<UnknownList>,
}

#[derive(Serialize)]
struct UnknownList {
    #[serde(rename = "Unknown")]
    unknowns: Vec<Unknown>,
}

#[derive(Serialize)]
struct Unknown {
    #[serde(rename = "@index")]
    index: usize,
    /// An empty string means "depends on no known"; absent means "depends
    /// on every known".
    #[serde(rename = "@dependencies", skip_serializing_if = "Option::is_none")]
    dependencies: Option<String>,
}

fn opt_nonzero(x: i8) -> Option<i8> {
    (x != 0).then_some(x)
}

fn unit_definitions(info: &FmuInfo) -> Option<UnitDefinitions> {
    let mut used: Vec<&'static str> = Vec::new();
    for v in info.variables {
        if let VarType::Real { unit: Some(u), .. } = v.ty
            && !used.contains(&u)
        {
            used.push(u);
        }
    }
    // Catalog order keeps the output stable when the table is reordered.
    let units: Vec<UnitXml> = units::UNITS
        .iter()
        .filter(|u| used.contains(&u.name))
        .map(|u| UnitXml {
            name: u.name,
            base: BaseUnitXml {
                kg: opt_nonzero(u.base.kg),
                m: opt_nonzero(u.base.m),
                s: opt_nonzero(u.base.s),
                rad: opt_nonzero(u.base.rad),
                factor: (u.base.factor != 1.0).then(|| format_f64(u.base.factor)),
            },
            display: u
                .display
                .iter()
                .map(|d| DisplayUnitXml {
                    name: d.name,
                    factor: format_f64(d.factor),
                    offset: (d.offset != 0.0).then(|| format_f64(d.offset)),
                })
                .collect(),
        })
        .collect();
    (!units.is_empty()).then_some(UnitDefinitions { units })
}

/// 1-based ScalarVariable indices of `names`, ascending, space separated.
fn index_list(info: &FmuInfo, names: &[&str]) -> String {
    let mut idx: Vec<usize> = names
        .iter()
        .filter_map(|n| info.variables.iter().position(|v| v.name == *n))
        .map(|i| i + 1)
        .collect();
    idx.sort_unstable();
    idx.dedup();
    idx.iter()
        .map(usize::to_string)
        .collect::<Vec<_>>()
        .join(" ")
}

fn model_structure(info: &FmuInfo) -> ModelStructure {
    let outputs: Vec<Unknown> = info
        .variables
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Output)
        .map(|(i, v)| Unknown {
            index: i + 1,
            dependencies: Some(index_list(info, v.depends_on)),
        })
        .collect();
    let initial: Vec<Unknown> = info
        .variables
        .iter()
        .enumerate()
        .filter(|(_, v)| is_initial_unknown(v))
        .map(|(i, v)| Unknown {
            index: i + 1,
            dependencies: (!v.initial_depends_on_all)
                .then(|| index_list(info, v.initial_depends_on)),
        })
        .collect();
    ModelStructure {
        outputs: (!outputs.is_empty()).then_some(UnknownList { unknowns: outputs }),
        initial_unknowns: (!initial.is_empty()).then_some(UnknownList { unknowns: initial }),
    }
}

fn scalar_variables(info: &FmuInfo) -> Vec<ScalarVariable> {
    info.variables
        .iter()
        .enumerate()
        .map(|(i, v)| ScalarVariable {
            name: v.name,
            value_reference: value_reference(info.variables, i),
            description: v.description,
            causality: v.causality.as_str(),
            variability: v.variability.as_str(),
            initial: v.initial.map(|x| x.as_str()),
            ty: match v.ty {
                VarType::Real {
                    start,
                    unit,
                    display_unit,
                    min,
                    max,
                } => TypeXml::Real {
                    unit,
                    display_unit,
                    min: min.map(format_f64),
                    max: max.map(format_f64),
                    start: start.map(format_f64),
                },
                VarType::Integer { start, min, max } => TypeXml::Integer { min, max, start },
                VarType::Boolean { start } => TypeXml::Boolean {
                    start: start.map(|b| if b { "true" } else { "false" }),
                },
                VarType::String { start } => TypeXml::String { start },
            },
        })
        .collect()
}

/// Serialise `info` with the given GUID.
pub fn render(info: &FmuInfo, guid: &str) -> Result<String, quick_xml::SeError> {
    let caps = info.capabilities;
    let d = info.default_experiment;
    let doc = ModelDescription {
        fmi_version: "2.0",
        model_name: info.model_name,
        guid: guid.to_owned(),
        description: info.description,
        author: info.author,
        version: info.version,
        license: info.license,
        generation_tool: info.generation_tool,
        naming: "flat",
        event_indicators: 0,
        co_simulation: CoSimulation {
            model_identifier: info.model_identifier,
            needs_execution_tool: "false",
            variable_step: flag(caps.variable_step),
            can_interpolate_inputs: "false",
            max_output_derivative_order: 0,
            can_run_asynchronuously: "false",
            once_per_process: "false",
            no_memory_functions: "true",
            get_set_state: flag(caps.get_set_state),
            serialize_state: flag(caps.serialize_state),
            directional_derivative: "false",
        },
        unit_definitions: unit_definitions(info),
        log_categories: LogCategories {
            categories: LOG_CATEGORIES
                .iter()
                .map(|c| CategoryXml {
                    name: c.name,
                    description: c.description,
                })
                .collect(),
        },
        default_experiment: DefaultExperiment {
            start_time: format_f64(d.start_time),
            stop_time: format_f64(d.stop_time),
            tolerance: format_f64(d.tolerance),
            step_size: format_f64(d.step_size),
        },
        model_variables: ModelVariables {
            variables: scalar_variables(info),
        },
        model_structure: model_structure(info),
    };
    let mut body = String::new();
    let mut ser = quick_xml::se::Serializer::new(&mut body);
    ser.indent(' ', 2);
    doc.serialize(ser)?;
    Ok(format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n{body}\n"
    ))
}
