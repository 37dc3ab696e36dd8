//! `modelDescription.xml`, generated from the variable table, and the GUID
//! derived from it.

use std::collections::BTreeSet;
use std::fmt::Write;

use super::logging::CATEGORIES;
use super::model::{Fmi2Model, ModelInfo};
use super::variables::{Causality, Initial, Kind, Start};

/// Fixed namespace of our GUIDs (a v4 UUID drawn once).
const GUID_NAMESPACE: uuid::Uuid = uuid::Uuid::from_u128(0x6c4b_5d0e_2f3a_4e51_9a7c_1b2d_3e4f_5a6b);
const GUID_PLACEHOLDER: &str = "{GUID}";

pub(crate) fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;").replace('\'', "&apos;")
}

/// Shortest round-trip text of a Real, as XML wants it.
pub(crate) fn real(v: f64) -> String {
    let s = format!("{v:?}");
    s.strip_suffix(".0").map(str::to_string).unwrap_or(s)
}

/// The GUID of model `M`: a name-based (v5) UUID of its description text, so
/// it changes exactly when the table or the model's facts change.
///
/// Rendered and hashed once per model: `fmi2Instantiate` compares it on
/// every call, and rendering the description costs ≈3 M instructions (the
/// 10,000-instance leak check spent three of its four minutes under
/// valgrind there). The cache is a fixed table, not a map, so that it holds
/// nothing on the heap a library unloaded by its master would leak.
pub fn guid<M: Fmi2Model>() -> String {
    type Slot = Option<(std::any::TypeId, uuid::Uuid)>;
    static CACHE: std::sync::Mutex<[Slot; 8]> = std::sync::Mutex::new([None; 8]);
    let id = std::any::TypeId::of::<M>();
    let cached = CACHE.lock().ok().and_then(|c| c.iter().flatten().find(|(t, _)| *t == id).map(|(_, u)| *u));
    let uuid = cached.unwrap_or_else(|| {
        let u = uuid::Uuid::new_v5(&GUID_NAMESPACE, render::<M>(GUID_PLACEHOLDER).as_bytes());
        if let Ok(mut c) = CACHE.lock()
            && let Some(free) = c.iter_mut().find(|s| s.is_none())
        {
            *free = Some((id, u));
        }
        u
    });
    format!("{{{uuid}}}")
}

/// A variable's type attributes, each after a space, as both standards
/// write them: a declared type, unit, min and max, then the start value.
pub(crate) fn type_attributes<M>(kind: &Kind<M>, start: Option<Start>) -> String {
    let mut e = String::new();
    match kind {
        Kind::Real { unit, min, max, .. } => {
            if let Some(u) = unit {
                e += &format!(r#" unit="{}""#, xml_escape(u));
            }
            if let Some(m) = min {
                e += &format!(r#" min="{}""#, real(*m));
            }
            if let Some(m) = max {
                e += &format!(r#" max="{}""#, real(*m));
            }
        }
        Kind::Integer { min, max, .. } => {
            if let Some(m) = min {
                e += &format!(r#" min="{m}""#);
            }
            if let Some(m) = max {
                e += &format!(r#" max="{m}""#);
            }
        }
        Kind::Enumeration { declared_type, .. } => {
            e += &format!(r#" declaredType="{}""#, xml_escape(declared_type.name))
        }
        Kind::Boolean { .. } => {}
    }
    match start {
        Some(Start::Real(s)) => e += &format!(r#" start="{}""#, real(s)),
        Some(Start::Integer(s)) => e += &format!(r#" start="{s}""#),
        Some(Start::Boolean(s)) => e += &format!(r#" start="{s}""#),
        None => {}
    }
    e
}

/// `<LogCategories>` and `<DefaultExperiment>`, which both standards write
/// alike and in this order.
pub(crate) fn log_categories_and_default_experiment(w: &mut String, info: &ModelInfo) {
    let _ = writeln!(w, "  <LogCategories>");
    for (name, description) in CATEGORIES {
        let _ = writeln!(w, r#"    <Category name="{name}" description="{}"/>"#, xml_escape(description));
    }
    let _ = writeln!(w, "  </LogCategories>");
    let (start, stop, step) = info.default_experiment;
    let _ = writeln!(
        w,
        r#"  <DefaultExperiment startTime="{}" stopTime="{}" stepSize="{}"/>"#,
        real(start),
        real(stop),
        real(step)
    );
}

/// The complete `modelDescription.xml` of model `M`.
pub fn model_description<M: Fmi2Model>() -> String {
    render::<M>(&guid::<M>())
}

fn render<M: Fmi2Model>(guid: &str) -> String {
    let info = M::info();
    let vars = M::variables();
    let mut x = String::new();
    let w = &mut x;
    let _ = writeln!(w, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        w,
        r#"<fmiModelDescription fmiVersion="2.0" modelName="{}" guid="{}" description="{}" author="{}" version="{}" generationTool="imu-balance-testbed fmu {}" variableNamingConvention="flat" numberOfEventIndicators="0">"#,
        xml_escape(info.model_name),
        guid,
        xml_escape(info.description),
        xml_escape(info.author),
        xml_escape(info.version),
        env!("CARGO_PKG_VERSION"),
    );
    let _ = writeln!(
        w,
        r#"  <CoSimulation modelIdentifier="{}" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>"#,
        xml_escape(info.model_identifier)
    );

    let units: BTreeSet<&str> = vars
        .iter()
        .filter_map(|v| match &v.kind {
            Kind::Real { unit, .. } => *unit,
            _ => None,
        })
        .collect();
    if !units.is_empty() {
        let _ = writeln!(w, "  <UnitDefinitions>");
        for u in &units {
            let _ = writeln!(w, r#"    <Unit name="{}"/>"#, xml_escape(u));
        }
        let _ = writeln!(w, "  </UnitDefinitions>");
    }

    if !info.enum_types.is_empty() {
        let _ = writeln!(w, "  <TypeDefinitions>");
        for t in info.enum_types {
            let _ = writeln!(
                w,
                r#"    <SimpleType name="{}" description="{}">"#,
                xml_escape(t.name),
                xml_escape(t.description)
            );
            let _ = writeln!(w, "      <Enumeration>");
            for (name, value, description) in t.items {
                let _ = writeln!(
                    w,
                    r#"        <Item name="{}" value="{value}" description="{}"/>"#,
                    xml_escape(name),
                    xml_escape(description)
                );
            }
            let _ = writeln!(w, "      </Enumeration>");
            let _ = writeln!(w, "    </SimpleType>");
        }
        let _ = writeln!(w, "  </TypeDefinitions>");
    }

    log_categories_and_default_experiment(w, info);

    let _ = writeln!(w, "  <ModelVariables>");
    let fresh = M::new();
    for (vr, v) in vars.iter().enumerate() {
        let start = v.start(&fresh);
        let _ = write!(
            w,
            r#"    <ScalarVariable name="{}" valueReference="{vr}" description="{}" causality="{}" variability="{}""#,
            xml_escape(v.name),
            xml_escape(v.description),
            v.causality.as_str(),
            v.variability.as_str()
        );
        if let Some(i) = v.initial {
            let _ = write!(w, r#" initial="{}""#, i.as_str());
        }
        let _ = writeln!(w, ">");
        let element = match &v.kind {
            Kind::Real { .. } => "Real",
            Kind::Integer { .. } => "Integer",
            Kind::Enumeration { .. } => "Enumeration",
            Kind::Boolean { .. } => "Boolean",
        };
        let element = format!("<{element}{}/>", type_attributes(&v.kind, start));
        let _ = writeln!(w, "      {element}");
        let _ = writeln!(w, "    </ScalarVariable>");
    }
    let _ = writeln!(w, "  </ModelVariables>");

    // Outputs depend on the instance's internal, sampled state only: no
    // direct feedthrough from inputs, hence empty dependencies.
    let _ = writeln!(w, "  <ModelStructure>");
    let outputs: Vec<usize> =
        vars.iter().enumerate().filter(|(_, v)| v.causality == Causality::Output).map(|(i, _)| i + 1).collect();
    if !outputs.is_empty() {
        let _ = writeln!(w, "    <Outputs>");
        for i in &outputs {
            let _ = writeln!(w, r#"      <Unknown index="{i}" dependencies=""/>"#);
        }
        let _ = writeln!(w, "    </Outputs>");
    }
    let initial_unknowns: Vec<usize> = vars
        .iter()
        .enumerate()
        .filter(|(_, v)| {
            v.causality == Causality::Output
                && matches!(v.initial, None | Some(Initial::Calculated) | Some(Initial::Approx))
        })
        .map(|(i, _)| i + 1)
        .collect();
    if !initial_unknowns.is_empty() {
        let _ = writeln!(w, "    <InitialUnknowns>");
        for i in &initial_unknowns {
            let _ = writeln!(w, r#"      <Unknown index="{i}"/>"#);
        }
        let _ = writeln!(w, "    </InitialUnknowns>");
    }
    let _ = writeln!(w, "  </ModelStructure>");
    let _ = writeln!(w, "</fmiModelDescription>");
    x
}

/// `documentation/index.html`: the variable table for people; `standard`
/// names the FMI version the FMU is packed for.
pub fn documentation<M: Fmi2Model>(standard: &str) -> String {
    let info = M::info();
    let mut h = String::new();
    let _ = writeln!(
        h,
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>{0}</title></head><body>",
        xml_escape(info.model_name)
    );
    let _ = writeln!(h, "<h1>{}</h1>\n<p>{}</p>", xml_escape(info.model_name), xml_escape(info.description));
    let _ = writeln!(
        h,
        "<p>{standard} Co-Simulation, GUID (FMI 3.0: instantiation token) <code>{}</code>, version {}.</p>",
        guid::<M>(),
        xml_escape(info.version)
    );
    for t in info.enum_types {
        let _ = writeln!(h, "<h2>{}</h2>\n<p>{}</p>\n<ul>", xml_escape(t.name), xml_escape(t.description));
        for (name, value, description) in t.items {
            let _ = writeln!(h, "<li><code>{value}</code> {}: {}</li>", xml_escape(name), xml_escape(description));
        }
        let _ = writeln!(h, "</ul>");
    }
    let _ = writeln!(h, "<h2>Variables</h2>\n<table border=\"1\" cellpadding=\"4\">");
    let _ = writeln!(
        h,
        "<tr><th>vr</th><th>name</th><th>causality</th><th>variability</th><th>type</th><th>unit</th><th>start</th><th>description</th></tr>"
    );
    let fresh = M::new();
    for (vr, v) in M::variables().iter().enumerate() {
        let start = v.start(&fresh);
        let text = start.map(|s| match s {
            Start::Real(x) => real(x),
            Start::Integer(i) => i.to_string(),
            Start::Boolean(b) => b.to_string(),
        });
        let (ty, unit, start) = match &v.kind {
            Kind::Real { unit, .. } => ("Real", unit.unwrap_or(""), text),
            Kind::Integer { .. } => ("Integer", "", text),
            Kind::Enumeration { declared_type, .. } => {
                let item = |t: String| {
                    let name = t.parse().ok().and_then(|i| declared_type.item_name(i)).unwrap_or("?");
                    format!("{t} ({name})")
                };
                (declared_type.name, "", text.map(item))
            }
            Kind::Boolean { .. } => ("Boolean", "", text),
        };
        let _ = writeln!(
            h,
            "<tr><td>{vr}</td><td><code>{}</code></td><td>{}</td><td>{}</td><td>{ty}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            xml_escape(v.name),
            v.causality.as_str(),
            v.variability.as_str(),
            xml_escape(unit),
            start.unwrap_or_default(),
            xml_escape(v.description)
        );
    }
    let _ = writeln!(h, "</table>\n</body></html>");
    h
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::balance::BalanceControllerModel;
    use crate::passthrough::PassThroughModel;

    #[test]
    fn guid_is_stable_and_differs_between_models() {
        assert_eq!(guid::<BalanceControllerModel>(), guid::<BalanceControllerModel>());
        assert_ne!(guid::<BalanceControllerModel>(), guid::<PassThroughModel>());
        let g = guid::<BalanceControllerModel>();
        assert!(g.starts_with('{') && g.ends_with('}') && g.len() == 38, "{g}");
    }

    #[test]
    fn description_lists_every_variable_and_output_once() {
        let xml = model_description::<BalanceControllerModel>();
        let n = BalanceControllerModel::variables().len();
        assert_eq!(xml.matches("<ScalarVariable ").count(), n);
        let outputs = BalanceControllerModel::variables().iter().filter(|v| v.causality == Causality::Output).count();
        let section = &xml[xml.find("<Outputs>").unwrap()..xml.find("</Outputs>").unwrap()];
        assert_eq!(section.matches("<Unknown ").count(), outputs);
        assert!(xml.contains(&guid::<BalanceControllerModel>()));
        assert!(!xml.contains(GUID_PLACEHOLDER));
    }

    #[test]
    fn real_text_round_trips() {
        for v in [0.0, 1.0, 0.01, 2.889723e-5, -1.5e300, 5.375614681e-3] {
            assert_eq!(real(v).parse::<f64>().unwrap(), v);
        }
        assert_eq!(real(100.0), "100");
    }
}
