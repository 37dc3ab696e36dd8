//! `testbed fmu build`: compile an FMU's shared library and pack
//! `modelDescription.xml`, the library and `documentation/` into
//! `target/fmu/<id>.fmu` (FMI 2.0, `binaries/linux64/`) or
//! `target/fmu/fmi3/<id>.fmu` (FMI 3.0, `binaries/x86_64-linux/`). One
//! library serves both standards; the description says which a master uses.

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

use fmu::fmi2::{Fmi2Model, description};

/// The FMI standard an FMU is packed for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FmiVersion {
    #[default]
    V2,
    V3,
}

impl FmiVersion {
    /// The platform folder of `binaries/` for Linux on x86-64.
    fn platform(self) -> &'static str {
        match self {
            FmiVersion::V2 => "linux64",
            FmiVersion::V3 => "x86_64-linux",
        }
    }

    /// The folder under `target/` the FMU is written to.
    fn folder(self) -> &'static str {
        match self {
            FmiVersion::V2 => "fmu",
            FmiVersion::V3 => "fmu/fmi3",
        }
    }
}

/// The FMUs this workspace builds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FmuKind {
    /// The estimator and balance law.
    BalanceController,
    /// Its benchmark peer: same variables, copies inputs to outputs.
    PassThrough,
    /// The Rapier BEAR and its sensors.
    BearPlant,
    /// The Rapier pendulum test bed, its encoder and IMU.
    PendulumRig,
}

impl FmuKind {
    pub fn model_identifier(self) -> &'static str {
        match self {
            FmuKind::BalanceController => "BalanceController",
            FmuKind::PassThrough => "PassThrough",
            FmuKind::BearPlant => "BearPlant",
            FmuKind::PendulumRig => "PendulumRig",
        }
    }

    fn package(self) -> &'static str {
        match self {
            FmuKind::BalanceController => "balance-controller-fmu",
            FmuKind::PassThrough => "pass-through-fmu",
            FmuKind::BearPlant => "bear-plant-fmu",
            FmuKind::PendulumRig => "pendulum-rig-fmu",
        }
    }

    fn xml(self, version: FmiVersion) -> (String, String) {
        let of = |xml: fn() -> String, doc: fn(&str) -> String| -> (String, String) {
            let standard = match version {
                FmiVersion::V2 => "FMI 2.0",
                FmiVersion::V3 => "FMI 3.0",
            };
            (xml(), doc(standard))
        };
        fn description_of<M: Fmi2Model>(version: FmiVersion) -> fn() -> String {
            match version {
                FmiVersion::V2 => description::model_description::<M>,
                FmiVersion::V3 => fmu::fmi3::model_description::<M>,
            }
        }
        macro_rules! of {
            ($m:ty) => {
                of(description_of::<$m>(version), description::documentation::<$m>)
            };
        }
        match self {
            FmuKind::BalanceController => of!(fmu::balance::BalanceControllerModel),
            FmuKind::PassThrough => of!(fmu::passthrough::PassThroughModel),
            FmuKind::BearPlant => of!(fmu::bear_plant::BearPlantModel),
            FmuKind::PendulumRig => of!(fmu::pendulum_rig::PendulumRigModel),
        }
    }
}

/// The workspace this testbed was built from.
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("testbed/ sits in the workspace").to_path_buf()
}

fn target_dir(root: &Path) -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR").map(PathBuf::from).unwrap_or_else(|| root.join("target"))
}

/// Builds the library and writes the `.fmu` for `version`; returns its
/// path.
pub fn build(kind: FmuKind, version: FmiVersion, release: bool) -> Result<PathBuf, String> {
    let root = workspace_root();
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let mut cmd = Command::new(cargo);
    cmd.arg("build").arg("--quiet").arg("--manifest-path").arg(root.join("Cargo.toml")).arg("-p").arg(kind.package());
    if release {
        cmd.arg("--release");
    }
    let status = cmd.status().map_err(|e| format!("cannot run cargo to build {}: {e}", kind.package()))?;
    if !status.success() {
        return Err(format!("cargo build -p {} failed ({status})", kind.package()));
    }
    let target = target_dir(&root);
    let id = kind.model_identifier();
    let library = target.join(if release { "release" } else { "debug" }).join(format!("lib{id}.so"));
    let out = target.join(version.folder()).join(format!("{id}.fmu"));
    pack(kind, version, &library, &out)?;
    Ok(out)
}

/// Packs an already built `library` into `out`, atomically: a half-written
/// archive never replaces a good one.
pub fn pack(kind: FmuKind, version: FmiVersion, library: &Path, out: &Path) -> Result<(), String> {
    let so = std::fs::read(library).map_err(|e| format!("cannot read {}: {e}", library.display()))?;
    let (xml, doc) = kind.xml(version);
    let dir = out.parent().ok_or("the FMU path has no folder")?;
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    // One partial file per packer: two processes may pack the same FMU at
    // once (the Rust and the Python tests do).
    static PACKED: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
    let n = PACKED.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let partial = out.with_extension(format!("fmu.partial.{}.{n}", std::process::id()));
    let write = || -> Result<(), Box<dyn std::error::Error>> {
        let mut zip = zip::ZipWriter::new(File::create(&partial)?);
        let opts = zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
        zip.start_file("modelDescription.xml", opts)?;
        zip.write_all(xml.as_bytes())?;
        let so_path = format!("binaries/{}/{}.so", version.platform(), kind.model_identifier());
        zip.start_file(so_path, opts.unix_permissions(0o755))?;
        zip.write_all(&so)?;
        zip.start_file("documentation/index.html", opts)?;
        zip.write_all(doc.as_bytes())?;
        zip.finish()?;
        Ok(())
    };
    write().map_err(|e| format!("cannot write {}: {e}", partial.display()))?;
    std::fs::rename(&partial, out).map_err(|e| format!("cannot move {} into place: {e}", out.display()))
}
