//! The FMI 3.0 `modelDescription.xml`, generated from the same variable
//! table as the FMI 2.0 one: the same names, value references, units,
//! ranges and start values, in FMI 3.0's elements (`<Float64>`, `<Int32>`,
//! `<Enumeration>`, `<Boolean>`). The instantiation token is the model's
//! FMI 2.0 GUID: both are derived from the one table, so they change
//! together, and a state saved through one API restores through the other.
//!
//! FMI 3.0 wants exactly one independent variable (§2.4.7.4); it is `time`,
//! at the value reference after the table's last row.

use std::collections::BTreeSet;
use std::fmt::Write;

use crate::fmi2::description::{log_categories_and_default_experiment, type_attributes, xml_escape};
use crate::fmi2::{Causality, Fmi2Model, Initial, Kind, guid};

pub use crate::fmi2::model::time_value_reference;

/// The complete FMI 3.0 `modelDescription.xml` of model `M`.
pub fn model_description<M: Fmi2Model>() -> String {
    let info = M::info();
    let vars = M::variables();
    let mut x = String::new();
    let w = &mut x;
    let _ = writeln!(w, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        w,
        r#"<fmiModelDescription fmiVersion="3.0" modelName="{}" instantiationToken="{}" description="{}" author="{}" version="{}" generationTool="imu-balance-testbed fmu {}" variableNamingConvention="flat">"#,
        xml_escape(info.model_name),
        guid::<M>(),
        xml_escape(info.description),
        xml_escape(info.author),
        xml_escape(info.version),
        env!("CARGO_PKG_VERSION"),
    );
    // The capabilities the C API serves (exports.rs): FMU states, variable
    // steps; no event mode, early return, intermediate update or
    // derivatives.
    let _ = writeln!(
        w,
        r#"  <CoSimulation modelIdentifier="{}" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" providesPerElementDependencies="false" maxOutputDerivativeOrder="0" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" canReturnEarlyAfterIntermediateUpdate="false" canHandleVariableCommunicationStepSize="true" hasEventMode="false" providesEvaluateDiscreteStates="false"/>"#,
        xml_escape(info.model_identifier)
    );

    let units: BTreeSet<&str> = vars
        .iter()
        .filter_map(|v| match &v.kind {
            Kind::Real { unit, .. } => *unit,
            _ => None,
        })
        .chain(["s"])
        .collect();
    let _ = writeln!(w, "  <UnitDefinitions>");
    for u in &units {
        let _ = writeln!(w, r#"    <Unit name="{}"/>"#, xml_escape(u));
    }
    let _ = writeln!(w, "  </UnitDefinitions>");

    if !info.enum_types.is_empty() {
        let _ = writeln!(w, "  <TypeDefinitions>");
        for t in info.enum_types {
            let _ = writeln!(
                w,
                r#"    <EnumerationType name="{}" description="{}">"#,
                xml_escape(t.name),
                xml_escape(t.description)
            );
            for (name, value, description) in t.items {
                let _ = writeln!(
                    w,
                    r#"      <Item name="{}" value="{value}" description="{}"/>"#,
                    xml_escape(name),
                    xml_escape(description)
                );
            }
            let _ = writeln!(w, "    </EnumerationType>");
        }
        let _ = writeln!(w, "  </TypeDefinitions>");
    }

    log_categories_and_default_experiment(w, info);

    let _ = writeln!(w, "  <ModelVariables>");
    let fresh = M::new();
    for (vr, v) in vars.iter().enumerate() {
        let start = v.start(&fresh);
        let mut attributes = format!(
            r#"name="{}" valueReference="{vr}" description="{}" causality="{}" variability="{}""#,
            xml_escape(v.name),
            xml_escape(v.description),
            v.causality.as_str(),
            v.variability.as_str()
        );
        if let Some(i) = v.initial {
            attributes += &format!(r#" initial="{}""#, i.as_str());
        }
        let element = match &v.kind {
            Kind::Real { .. } => "Float64",
            Kind::Integer { .. } => "Int32",
            Kind::Enumeration { .. } => "Enumeration",
            Kind::Boolean { .. } => "Boolean",
        };
        let element = format!("<{element} {attributes}{}/>", type_attributes(&v.kind, start));
        let _ = writeln!(w, "    {element}");
    }
    let _ = writeln!(
        w,
        r#"    <Float64 name="time" valueReference="{}" description="Simulation time" causality="independent" variability="continuous" unit="s"/>"#,
        time_value_reference::<M>()
    );
    let _ = writeln!(w, "  </ModelVariables>");

    // As in FMI 2.0: at a communication point the outputs depend on the
    // sampled internal state only, hence empty dependencies. Outputs
    // first, then the initial unknowns (the schema's sequence).
    let _ = writeln!(w, "  <ModelStructure>");
    for (vr, v) in vars.iter().enumerate() {
        if v.causality == Causality::Output {
            let _ = writeln!(w, r#"    <Output valueReference="{vr}" dependencies=""/>"#);
        }
    }
    for (vr, v) in vars.iter().enumerate() {
        let calculated = matches!(v.initial, None | Some(Initial::Calculated) | Some(Initial::Approx));
        if v.causality == Causality::Output && calculated {
            // No `dependencies`: in initialization mode the outputs follow
            // the parameters (as FMI 2.0's description says too).
            let _ = writeln!(w, r#"    <InitialUnknown valueReference="{vr}"/>"#);
        }
    }
    let _ = writeln!(w, "  </ModelStructure>");
    let _ = writeln!(w, "</fmiModelDescription>");
    x
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::balance::BalanceControllerModel as B;

    #[test]
    fn the_30_description_has_the_20_variables_and_time() {
        let xml = model_description::<B>();
        let v2 = crate::fmi2::model_description::<B>();
        let n = B::variables().len();
        let elements = ["<Float64 ", "<Int32 ", "<Enumeration ", "<Boolean "];
        let count: usize = elements.iter().map(|e| xml.matches(e).count()).sum();
        assert_eq!(count, n + 1, "every row, and time");
        assert_eq!(v2.matches("<ScalarVariable ").count(), n);
        assert!(xml.contains(&format!(r#"instantiationToken="{}""#, guid::<B>())));
        assert!(xml.contains(&format!(r#"<Float64 name="time" valueReference="{n}""#)));
        let outputs = B::variables().iter().filter(|v| v.causality == Causality::Output).count();
        assert_eq!(xml.matches("<Output ").count(), outputs);
        assert!(xml.find("<Output ").unwrap() < xml.find("<InitialUnknown ").unwrap(), "the schema's order");
        // An enumeration parameter keeps its type and its start.
        assert!(xml.contains(r#"declaredType="EstimatorKind""#), "{xml}");
    }
}
