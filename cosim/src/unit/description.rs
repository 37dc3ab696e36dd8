//! What the import reads of an FMU, whichever FMI standard it is packed
//! for: the archive unpacked once, the binary's path, its GUID or
//! instantiation token, and each variable's name, value reference,
//! causality and type. The controller seam (`fmu`) binds by these names,
//! so a controller packed for FMI 2.0 and one packed for FMI 3.0 bind alike.
//!
//! FMI 2.0 is read with the `fmi` crate. FMI 3.0 is read here with
//! `roxmltree`: `fmi-schema` 0.8 refuses a `<Float64>` with a `unit` and has
//! no `<Enumeration>` variable, so it cannot read the 3.0 FMUs that tools
//! (and this workspace) write. Only what the import uses is read.

use std::path::{Path, PathBuf};

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::schema::{self as s2, ScalarVariableElement};
use fmi::traits::FmiImport;

pub use super::slave::Standard;
use super::slave::{Binary, InstantiateError};

/// A variable's causality, in either standard's words.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    StructuralParameter,
    Input,
    Output,
    Local,
    Independent,
}

impl Causality {
    pub fn name(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::CalculatedParameter => "calculatedParameter",
            Causality::StructuralParameter => "structuralParameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Local => "local",
            Causality::Independent => "independent",
        }
    }

    fn parse(text: Option<&str>) -> Option<Self> {
        Some(match text.unwrap_or("local") {
            "parameter" => Causality::Parameter,
            "calculatedParameter" => Causality::CalculatedParameter,
            "structuralParameter" => Causality::StructuralParameter,
            "input" => Causality::Input,
            "output" => Causality::Output,
            "local" => Causality::Local,
            "independent" => Causality::Independent,
            _ => return None,
        })
    }
}

/// A variable's type as the import sets and reads it: FMI 2.0's Real and
/// Integer are FMI 3.0's Float64 and Int32; an enumeration is set through
/// `fmi2SetInteger` or `fmi3SetInt64`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum VarType {
    Real,
    Integer,
    Enumeration,
    Boolean,
    String,
    /// An FMI 3.0 type the controller interface does not use (Float32, the
    /// other integers, Binary, Clock): its element name.
    Other(String),
}

impl VarType {
    /// The type's name in `standard`'s words, as its modelDescription
    /// writes it.
    pub fn name(&self, standard: Standard) -> String {
        match (self, standard) {
            (VarType::Real, Standard::Fmi2) => "Real".into(),
            (VarType::Real, Standard::Fmi3) => "Float64".into(),
            (VarType::Integer, Standard::Fmi2) => "Integer".into(),
            (VarType::Integer, Standard::Fmi3) => "Int32".into(),
            (VarType::Enumeration, _) => "Enumeration".into(),
            (VarType::Boolean, _) => "Boolean".into(),
            (VarType::String, _) => "String".into(),
            (VarType::Other(name), _) => name.clone(),
        }
    }
}

/// One variable of the modelDescription.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    pub name: String,
    pub value_reference: u32,
    pub causality: Causality,
    pub ty: VarType,
}

/// What the import needs of a modelDescription.xml.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Description {
    pub standard: Standard,
    /// `None` when the FMU has no co-simulation interface.
    pub co_simulation: Option<String>,
    /// FMI 2.0's GUID, FMI 3.0's instantiation token.
    pub token: String,
    pub generation_tool: Option<String>,
    pub variables: Vec<Variable>,
}

impl Description {
    pub fn variable(&self, name: &str) -> Option<&Variable> {
        self.variables.iter().find(|v| v.name == name)
    }

    /// A type's name as this FMU's standard writes it.
    pub fn type_name(&self, v: &Variable) -> String {
        v.ty.name(self.standard)
    }

    fn from_fmi2(md: &s2::Fmi2ModelDescription) -> Self {
        let causality = |c: &s2::Causality| match c {
            s2::Causality::Parameter => Causality::Parameter,
            s2::Causality::CalculatedParameter => Causality::CalculatedParameter,
            s2::Causality::Input => Causality::Input,
            s2::Causality::Output => Causality::Output,
            s2::Causality::Local => Causality::Local,
            s2::Causality::Independent => Causality::Independent,
        };
        let variables = md
            .model_variables
            .variables
            .iter()
            .map(|v| Variable {
                name: v.name.clone(),
                value_reference: v.value_reference,
                causality: causality(&v.causality),
                ty: match v.elem {
                    ScalarVariableElement::Real(_) => VarType::Real,
                    ScalarVariableElement::Integer(_) => VarType::Integer,
                    ScalarVariableElement::Enumeration => VarType::Enumeration,
                    ScalarVariableElement::Boolean(_) => VarType::Boolean,
                    ScalarVariableElement::String => VarType::String,
                },
            })
            .collect();
        Self {
            standard: Standard::Fmi2,
            co_simulation: md.co_simulation.as_ref().map(|cs| cs.model_identifier.clone()),
            token: md.guid.clone(),
            generation_tool: md.generation_tool.clone(),
            variables,
        }
    }

    /// Reads an FMI 3.0 modelDescription.xml.
    pub fn from_fmi3_xml(xml: &str) -> Result<Self, LoadError> {
        let bad = |why: String| LoadError::Description(why);
        let doc = roxmltree::Document::parse(xml).map_err(|e| bad(e.to_string()))?;
        let root = doc.root_element();
        if root.tag_name().name() != "fmiModelDescription" {
            return Err(bad(format!("the root element is <{}>, not <fmiModelDescription>", root.tag_name().name())));
        }
        let token = root.attribute("instantiationToken").ok_or_else(|| bad("no instantiationToken".into()))?;
        let child = |name: &str| root.children().find(|n| n.is_element() && n.tag_name().name() == name);
        let co_simulation =
            child("CoSimulation").map(|cs| cs.attribute("modelIdentifier").unwrap_or_default().to_string());
        let mut variables = Vec::new();
        for v in child("ModelVariables").into_iter().flat_map(|m| m.children().filter(|n| n.is_element())) {
            let element = v.tag_name().name();
            let name = v.attribute("name").ok_or_else(|| bad(format!("a <{element}> without a name")))?;
            let value_reference = v
                .attribute("valueReference")
                .and_then(|r| r.parse().ok())
                .ok_or_else(|| bad(format!("`{name}` has no valueReference")))?;
            let causality = Causality::parse(v.attribute("causality"))
                .ok_or_else(|| bad(format!("`{name}` has an unknown causality")))?;
            // An array variable is not a scalar of the interface: its type
            // reads as what it is, so a binding refuses it by name.
            let array = v.children().any(|d| d.is_element() && d.tag_name().name() == "Dimension");
            let ty = match element {
                _ if array => VarType::Other(format!("{element} array")),
                "Float64" => VarType::Real,
                "Int32" => VarType::Integer,
                "Enumeration" => VarType::Enumeration,
                "Boolean" => VarType::Boolean,
                "String" => VarType::String,
                other => VarType::Other(other.to_string()),
            };
            // An <Alias> is another name for the same variable (FMI 3.0
            // §2.4.7.5): a controller may declare an interface signal so.
            let aliases: Vec<String> = v
                .children()
                .filter(|a| a.is_element() && a.tag_name().name() == "Alias")
                .filter_map(|a| a.attribute("name").map(str::to_string))
                .collect();
            variables.push(Variable { name: name.to_string(), value_reference, causality, ty: ty.clone() });
            for alias in aliases {
                variables.push(Variable { name: alias, value_reference, causality, ty: ty.clone() });
            }
        }
        Ok(Self {
            standard: Standard::Fmi3,
            co_simulation,
            token: token.to_string(),
            generation_tool: root.attribute("generationTool").map(str::to_string),
            variables,
        })
    }
}

/// Why an FMU file does not load.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    #[error(transparent)]
    Fmi(#[from] fmi::Error),
    #[error("{0}")]
    Archive(String),
    #[error("its modelDescription.xml: {0}")]
    Description(String),
    #[error("it is packed for FMI {0}; the testbed imports FMI 2.0 and FMI 3.0")]
    Version(String),
}

/// Where an unpacked archive lives; the folder goes with it.
enum Folder {
    /// The `fmi` crate's import, which owns its folder.
    Fmi2(Box<Fmi2Import>),
    Fmi3(tempfile::TempDir),
}

/// An FMU archive, unpacked once and read.
pub struct Unpacked {
    folder: Folder,
    pub description: Description,
}

impl Unpacked {
    /// Unpacks `path` and reads its description, of either standard.
    pub fn load(path: &Path) -> Result<Self, LoadError> {
        let version = fmi::import::peek_descr_path(path)?.fmi_version;
        match version.split('.').next() {
            Some("2") => {
                let import: Fmi2Import = fmi::import::from_path(path)?;
                let description = Description::from_fmi2(import.model_description());
                Ok(Self { folder: Folder::Fmi2(Box::new(import)), description })
            }
            Some("3") => {
                let archive = |e: &dyn std::fmt::Display| LoadError::Archive(e.to_string());
                let file = std::fs::File::open(path).map_err(|e| archive(&e))?;
                let mut zip = zip::ZipArchive::new(file).map_err(|e| archive(&e))?;
                let dir = tempfile::Builder::new().prefix("testbed-fmu3").tempdir().map_err(|e| archive(&e))?;
                zip.extract(dir.path()).map_err(|e| archive(&e))?;
                let xml = std::fs::read_to_string(dir.path().join("modelDescription.xml")).map_err(|e| archive(&e))?;
                let description = Description::from_fmi3_xml(&xml)?;
                Ok(Self { folder: Folder::Fmi3(dir), description })
            }
            _ => Err(LoadError::Version(version)),
        }
    }

    fn dir(&self) -> &Path {
        match &self.folder {
            Folder::Fmi2(import) => import.archive_path(),
            Folder::Fmi3(dir) => dir.path(),
        }
    }

    /// The co-simulation binary, its token and resource location.
    pub fn binary(&self) -> Result<Binary, InstantiateError> {
        let id = self.description.co_simulation.as_deref().ok_or(InstantiateError::NotCoSimulation)?;
        let d = &self.description;
        match &self.folder {
            Folder::Fmi2(import) => {
                let relative = import.shared_lib_path(id).map_err(|e| InstantiateError::Binary(e.to_string()))?;
                Ok(Binary {
                    standard: Standard::Fmi2,
                    library: self.dir().join(relative),
                    guid: d.token.clone(),
                    resources: import.canonical_resource_path_string(),
                })
            }
            // FMI 3.0 §2.5: binaries/<arch>-<os>/, and a resourcePath that
            // is an absolute path with a trailing separator, not a URI.
            Folder::Fmi3(_) => {
                let library: PathBuf = self
                    .dir()
                    .join("binaries")
                    .join(fmi3_platform()?)
                    .join(format!("{id}{}", std::env::consts::DLL_SUFFIX));
                let resources = format!("{}/", self.dir().join("resources").display());
                Ok(Binary { standard: Standard::Fmi3, library, guid: d.token.clone(), resources })
            }
        }
    }
}

/// FMI 3.0's platform tuple for this machine (§2.5.1.1: `x86_64-linux`,
/// `aarch64-darwin`, …).
fn fmi3_platform() -> Result<String, InstantiateError> {
    use std::env::consts::{ARCH, OS};
    let os = match OS {
        "linux" => "linux",
        "macos" => "darwin",
        "windows" => "windows",
        other => return Err(InstantiateError::Binary(format!("FMI 3.0 names no binaries folder for {other}"))),
    };
    Ok(format!("{ARCH}-{os}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_fmi3_description_reads_with_units_enumerations_and_arrays() {
        let xml = r#"<?xml version="1.0"?>
<fmiModelDescription fmiVersion="3.0" modelName="M" instantiationToken="{t}" generationTool="PythonFMU3 0.3.4">
  <CoSimulation modelIdentifier="M"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="u" valueReference="1" causality="input" unit="m" start="0"/>
    <Enumeration name="mode" valueReference="2" causality="parameter" variability="fixed" declaredType="Mode" start="1"/>
    <Float64 name="v" valueReference="3" causality="output"><Dimension start="3"/></Float64>
    <Int8 name="small" valueReference="4"/>
    <Float64 name="x_cm_meas_m" valueReference="5" causality="input" start="0"><Alias name="x_cm_measured_m"/></Float64>
  </ModelVariables>
  <ModelStructure/>
</fmiModelDescription>"#;
        let d = Description::from_fmi3_xml(xml).unwrap();
        assert_eq!(d.standard, Standard::Fmi3);
        assert_eq!(d.co_simulation.as_deref(), Some("M"));
        assert_eq!(d.token, "{t}");
        assert_eq!(d.generation_tool.as_deref(), Some("PythonFMU3 0.3.4"));
        let u = d.variable("u").unwrap();
        assert_eq!((u.value_reference, u.causality, &u.ty), (1, Causality::Input, &VarType::Real));
        assert_eq!(d.type_name(u), "Float64");
        assert_eq!(d.variable("mode").unwrap().ty, VarType::Enumeration);
        assert_eq!(d.variable("v").unwrap().ty, VarType::Other("Float64 array".into()));
        assert_eq!(d.variable("small").unwrap().causality, Causality::Local);
        assert_eq!(d.variable("time").unwrap().causality, Causality::Independent);
        let alias = d.variable("x_cm_measured_m").unwrap();
        assert_eq!((alias.value_reference, alias.causality, &alias.ty), (5, Causality::Input, &VarType::Real));
    }

    #[test]
    fn a_broken_fmi3_description_says_what_is_wrong() {
        let e = Description::from_fmi3_xml("<fmiModelDescription fmiVersion=\"3.0\"/>").unwrap_err();
        assert_eq!(e.to_string(), "its modelDescription.xml: no instantiationToken");
        let e = Description::from_fmi3_xml(
            r#"<fmiModelDescription instantiationToken="t"><ModelVariables><Float64 name="x"/></ModelVariables></fmiModelDescription>"#,
        )
        .unwrap_err();
        assert_eq!(e.to_string(), "its modelDescription.xml: `x` has no valueReference");
        assert!(Description::from_fmi3_xml("<not xml").is_err());
    }
}
