//! The variable table as HTML, for each FMU's `documentation/index.html`
//! and for `docs/`. Generated from the same table as the XML, never
//! hand-copied.

use crate::fmu::FmuInfo;
use crate::variable::{VarType, value_reference};
use crate::xml::format_f64;

/// Escape text for HTML element content and attribute values.
pub fn escape_html(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

fn start_text(ty: &VarType) -> String {
    match *ty {
        VarType::Real { start, .. } => start.map(format_f64).unwrap_or_default(),
        VarType::Integer { start, .. } => start.map(|s| s.to_string()).unwrap_or_default(),
        VarType::Boolean { start } => start.map(|s| s.to_string()).unwrap_or_default(),
        VarType::String { start } => start.map(|s| format!("\"{s}\"")).unwrap_or_default(),
    }
}

fn range_text(ty: &VarType) -> String {
    let fmt = |lo: Option<String>, hi: Option<String>| match (lo, hi) {
        (None, None) => String::new(),
        (lo, hi) => format!(
            "[{}, {}]",
            lo.unwrap_or_else(|| "-inf".into()),
            hi.unwrap_or_else(|| "inf".into())
        ),
    };
    match *ty {
        VarType::Real { min, max, .. } => fmt(min.map(format_f64), max.map(format_f64)),
        VarType::Integer { min, max, .. } => {
            fmt(min.map(|x| x.to_string()), max.map(|x| x.to_string()))
        }
        VarType::Boolean { .. } | VarType::String { .. } => String::new(),
    }
}

/// An HTML `<table>` with one row per variable.
pub fn html_variable_table(info: &FmuInfo) -> String {
    let mut s = String::from(
        "<table class=\"variables\">\n<tr><th>name</th><th>vr</th><th>type</th>\
         <th>causality</th><th>variability</th><th>start</th><th>unit</th>\
         <th>range</th><th>description</th></tr>\n",
    );
    for (i, v) in info.variables.iter().enumerate() {
        let unit = match v.ty {
            VarType::Real {
                unit, display_unit, ..
            } => match (unit, display_unit) {
                (Some(u), Some(d)) => format!("{u} (display {d})"),
                (Some(u), None) => u.to_owned(),
                _ => String::new(),
            },
            _ => String::new(),
        };
        s.push_str(&format!(
            "<tr><td><code>{}</code></td><td>{}</td><td>{}</td><td>{}</td><td>{}</td>\
             <td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
            escape_html(v.name),
            value_reference(info.variables, i),
            v.ty.base().as_str(),
            v.causality.as_str(),
            v.variability.as_str(),
            escape_html(&start_text(&v.ty)),
            escape_html(&unit),
            escape_html(&range_text(&v.ty)),
            escape_html(v.description),
        ));
    }
    s.push_str("</table>\n");
    s
}

/// The same table as GitHub-flavoured Markdown.
pub fn markdown_variable_table(info: &FmuInfo) -> String {
    let mut s = String::from(
        "| name | vr | type | causality | variability | start | unit | range | description |\n\
         |---|---|---|---|---|---|---|---|---|\n",
    );
    for (i, v) in info.variables.iter().enumerate() {
        let unit = match v.ty {
            VarType::Real { unit: Some(u), .. } => u.to_owned(),
            _ => String::new(),
        };
        s.push_str(&format!(
            "| `{}` | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            v.name.replace('|', "\\|"),
            value_reference(info.variables, i),
            v.ty.base().as_str(),
            v.causality.as_str(),
            v.variability.as_str(),
            start_text(&v.ty),
            unit,
            range_text(&v.ty),
            v.description.replace('|', "\\|"),
        ));
    }
    s
}
