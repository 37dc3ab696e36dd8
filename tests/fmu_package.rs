//! What `testbed fmu build` packs: the files FMI 2.0 (and, with `--fmi 3`,
//! FMI 3.0) asks for, a library that needs only the C runtime and exports
//! exactly the 34 FMI 2.0 co-simulation functions and the 75 of FMI 3.0,
//! and a model description that matches the variable table.

use std::collections::BTreeSet;
use std::process::Command;

use closed_loop_tests::{built_fmu, scratch_dir};
use fmu::balance::BalanceControllerModel;
use fmu::fmi2::{Fmi2Model, description, symbols};
use testbed::packaging::{FmiVersion, FmuKind, build};

/// The names each library exports: both standards' functions, nothing else.
fn both_standards() -> BTreeSet<String> {
    symbols::functions().chain(fmu::fmi3::symbols::functions()).map(String::from).collect()
}

fn exported(so: &std::path::Path) -> BTreeSet<String> {
    let out = Command::new("nm").args(["-D", "--defined-only"]).arg(so).output().expect("nm");
    String::from_utf8_lossy(&out.stdout).lines().filter_map(|l| l.split_whitespace().nth(2)).map(String::from).collect()
}

/// The built FMU unpacked into a folder of the caller's own (the tests run
/// in parallel).
fn unpacked(tag: &str) -> std::path::PathBuf {
    let dir = scratch_dir(&format!("package-{tag}"));
    zip::ZipArchive::new(std::fs::File::open(built_fmu()).unwrap()).unwrap().extract(&dir).unwrap();
    dir
}

#[test]
fn the_archive_holds_description_library_and_documentation() {
    let archive = zip::ZipArchive::new(std::fs::File::open(built_fmu()).unwrap()).unwrap();
    let names: BTreeSet<&str> = archive.file_names().collect();
    let expected: BTreeSet<&str> =
        ["modelDescription.xml", "binaries/linux64/BalanceController.so", "documentation/index.html"].into();
    assert_eq!(names, expected);
}

#[test]
fn the_library_needs_only_the_c_runtime() {
    let so = unpacked("ldd").join("binaries/linux64/BalanceController.so");
    let out = Command::new("ldd").arg(&so).output().expect("ldd");
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    let allowed = ["linux-vdso.so", "libc.so", "libm.so", "libgcc_s.so", "ld-linux"];
    for line in text.lines().map(str::trim).filter(|l| !l.is_empty()) {
        assert!(
            allowed.iter().any(|a| line.starts_with(a) || line.contains(&format!("/{a}"))),
            "unexpected dependency: {line}"
        );
    }
    assert!(text.contains("libc.so"), "{text}");
}

#[test]
fn the_library_exports_exactly_the_fmi_functions() {
    let so = unpacked("nm").join("binaries/linux64/BalanceController.so");
    let expected = both_standards();
    assert_eq!(expected.len(), 34 + 75);
    assert_eq!(exported(&so), expected);
}

#[test]
fn the_plant_libraries_export_exactly_the_fmi_functions_too() {
    // They link the testbed's engine, but not its FMI import, whose logger
    // callbacks would be exported beside the FMI functions.
    for kind in [FmuKind::BearPlant, FmuKind::PendulumRig] {
        let fmu = build(kind, FmiVersion::V2, true).unwrap_or_else(|e| panic!("{e}"));
        let dir = scratch_dir(&format!("package-nm-{}", kind.model_identifier()));
        zip::ZipArchive::new(std::fs::File::open(&fmu).unwrap()).unwrap().extract(&dir).unwrap();
        let so = dir.join(format!("binaries/linux64/{}.so", kind.model_identifier()));
        assert_eq!(exported(&so), both_standards(), "{}", kind.model_identifier());
    }
}

#[test]
fn the_fmi3_archive_holds_its_description_and_the_same_library() {
    let fmu = build(FmuKind::BalanceController, FmiVersion::V3, true).unwrap_or_else(|e| panic!("{e}"));
    assert!(fmu.ends_with("fmu/fmi3/BalanceController.fmu"), "{}", fmu.display());
    let mut archive = zip::ZipArchive::new(std::fs::File::open(&fmu).unwrap()).unwrap();
    let names: BTreeSet<String> = archive.file_names().map(String::from).collect();
    let expected: BTreeSet<String> =
        ["modelDescription.xml", "binaries/x86_64-linux/BalanceController.so", "documentation/index.html"]
            .map(String::from)
            .into();
    assert_eq!(names, expected);
    let mut xml = String::new();
    std::io::Read::read_to_string(&mut archive.by_name("modelDescription.xml").unwrap(), &mut xml).unwrap();
    assert_eq!(xml, fmu::fmi3::model_description::<BalanceControllerModel>());
    assert!(xml.starts_with("<?xml") && xml.contains(r#"fmiVersion="3.0""#));
    // One binary serves both standards: the 2.0 archive's library is this one.
    let mut so3 = Vec::new();
    std::io::Read::read_to_end(&mut archive.by_name("binaries/x86_64-linux/BalanceController.so").unwrap(), &mut so3)
        .unwrap();
    let so2 = std::fs::read(unpacked("same-so").join("binaries/linux64/BalanceController.so")).unwrap();
    assert!(so2 == so3, "the two archives carry different libraries");
}

#[test]
fn the_description_is_the_table_and_the_guid_follows_it() {
    let xml = std::fs::read_to_string(unpacked("xml").join("modelDescription.xml")).unwrap();
    assert_eq!(xml, description::model_description::<BalanceControllerModel>());
    assert!(xml.contains(&format!("guid=\"{}\"", description::guid::<BalanceControllerModel>())));
    for v in BalanceControllerModel::variables() {
        assert!(xml.contains(&format!("name=\"{}\"", v.name)), "{} missing", v.name);
    }
    // The FMU's own capability flags.
    for flag in [
        "canGetAndSetFMUstate=\"true\"",
        "canSerializeFMUstate=\"true\"",
        "canHandleVariableCommunicationStepSize=\"true\"",
    ] {
        assert!(xml.contains(flag), "{flag}");
    }
}
