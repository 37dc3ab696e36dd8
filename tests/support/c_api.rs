//! Driving an FMU's shared library straight through its C API, as a master
//! written in C would: the typed loader `fmi-sys` generates from the FMI
//! headers, and a real printf-style logger.

use std::ffi::{CStr, CString, c_char, c_int, c_void};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

pub use fmi_sys::fmi2::*;

/// One message the FMU logged.
#[derive(Debug, Clone)]
pub struct LogLine {
    pub env: usize,
    pub instance: String,
    pub status: c_int,
    pub category: String,
    pub message: String,
}

static LINES: Mutex<Vec<LogLine>> = Mutex::new(Vec::new());

unsafe extern "C" {
    fn test_logger(
        env: *mut c_void,
        instance: *const c_char,
        status: fmi2Status,
        category: *const c_char,
        message: *const c_char,
        ...
    );
}

#[unsafe(no_mangle)]
extern "C" fn test_log_record(
    env: *mut c_void,
    instance: *const c_char,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
) {
    let text = |p: *const c_char| {
        if p.is_null() { "(NULL)".to_string() } else { unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned() }
    };
    LINES.lock().unwrap().push(LogLine {
        env: env as usize,
        instance: text(instance),
        status,
        category: text(category),
        message: text(message),
    });
}

/// Every line logged with environment `env`, removed from the record.
pub fn take_log(env: usize) -> Vec<LogLine> {
    let mut all = LINES.lock().unwrap();
    let (mine, rest): (Vec<_>, Vec<_>) = all.drain(..).partition(|l| l.env == env);
    *all = rest;
    mine
}

/// The unpacked library of a built FMU, with its GUID and variables.
pub struct Library {
    pub binding: Fmi2Binding,
    pub guid: CString,
    pub dir: PathBuf,
    pub xml: String,
}

impl Library {
    /// Unpacks `fmu` into a fresh folder and loads its library.
    pub fn open(fmu: &Path, tag: &str) -> Library {
        let dir = crate::scratch_dir(&format!("c-api-{tag}"));
        let file = std::fs::File::open(fmu).unwrap();
        zip::ZipArchive::new(file).unwrap().extract(&dir).unwrap();
        let xml = std::fs::read_to_string(dir.join("modelDescription.xml")).unwrap();
        let guid = xml.split("guid=\"").nth(1).unwrap().split('"').next().unwrap().to_string();
        let id = fmu.file_stem().unwrap().to_str().unwrap();
        let so = dir.join("binaries/linux64").join(format!("{id}.so"));
        let binding = unsafe { Fmi2Binding::new(&so) }.expect("load the FMU library");
        Library { binding, guid: CString::new(guid).unwrap(), dir, xml }
    }

    /// The value reference of variable `name`, read from the XML.
    pub fn vr(&self, name: &str) -> fmi2ValueReference {
        let at = self.xml.find(&format!("name=\"{name}\"")).unwrap_or_else(|| panic!("no variable {name}"));
        self.xml[at..].split("valueReference=\"").nth(1).unwrap().split('"').next().unwrap().parse().unwrap()
    }

    pub fn resource_uri(&self, trailing_slash: bool) -> CString {
        let mut uri = format!("file://{}/resources", self.dir.display());
        if trailing_slash {
            uri.push('/');
        }
        CString::new(uri).unwrap()
    }
}

/// Callbacks with the test logger and an environment unique to the caller.
pub struct Callbacks {
    pub functions: Box<fmi2CallbackFunctions>,
    pub env: usize,
    _env_box: Box<u64>,
}

impl Callbacks {
    pub fn new() -> Self {
        let env_box = Box::new(0u64);
        let env = &*env_box as *const u64 as usize;
        let functions = Box::new(fmi2CallbackFunctions {
            logger: Some(test_logger),
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: env as *mut c_void,
        });
        Callbacks { functions, env, _env_box: env_box }
    }

    /// Callbacks whose every field is NULL, logger included.
    pub fn null() -> Self {
        let mut c = Self::new();
        c.functions.logger = None;
        c
    }
}

impl Default for Callbacks {
    fn default() -> Self {
        Self::new()
    }
}

/// Instantiates a co-simulation instance named `name`.
pub fn instantiate(lib: &Library, name: &str, guid: &CStr, cb: &Callbacks, resources: &CStr) -> fmi2Component {
    let name = CString::new(name).unwrap();
    unsafe {
        lib.binding.fmi2Instantiate(
            name.as_ptr(),
            fmi2Type_fmi2CoSimulation,
            guid.as_ptr(),
            resources.as_ptr(),
            &*cb.functions,
            0,
            1,
        )
    }
}

/// The same, through FMI 3.0's C API.
pub mod fmi3 {
    use std::ffi::{CStr, CString, c_char, c_void};
    use std::path::{Path, PathBuf};

    pub use fmi_sys::fmi3::*;

    use super::{LINES, LogLine};

    /// FMI 3.0's logger: plain text, the environment names the instance.
    unsafe extern "C" fn record(env: *mut c_void, status: fmi3Status, category: *const c_char, message: *const c_char) {
        let text = |p: *const c_char| {
            if p.is_null() { "(NULL)".to_string() } else { unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned() }
        };
        LINES.lock().unwrap().push(LogLine {
            env: env as usize,
            instance: String::new(),
            status: status as i32,
            category: text(category),
            message: text(message),
        });
    }

    /// The unpacked library of an FMI 3.0 FMU, with its token.
    pub struct Library {
        pub binding: Fmi3Binding,
        pub token: CString,
        pub dir: PathBuf,
        pub xml: String,
    }

    impl Library {
        pub fn open(fmu: &Path, tag: &str) -> Library {
            let dir = crate::scratch_dir(&format!("c-api3-{tag}"));
            let file = std::fs::File::open(fmu).unwrap();
            zip::ZipArchive::new(file).unwrap().extract(&dir).unwrap();
            let xml = std::fs::read_to_string(dir.join("modelDescription.xml")).unwrap();
            let token = xml.split("instantiationToken=\"").nth(1).unwrap().split('"').next().unwrap().to_string();
            let id = fmu.file_stem().unwrap().to_str().unwrap();
            let so = dir.join("binaries/x86_64-linux").join(format!("{id}.so"));
            let binding = unsafe { Fmi3Binding::new(&so) }.expect("load the FMU library");
            Library { binding, token: CString::new(token).unwrap(), dir, xml }
        }

        pub fn vr(&self, name: &str) -> fmi3ValueReference {
            let at = self.xml.find(&format!("name=\"{name}\"")).unwrap_or_else(|| panic!("no variable {name}"));
            self.xml[at..].split("valueReference=\"").nth(1).unwrap().split('"').next().unwrap().parse().unwrap()
        }

        /// `resourcePath`: a native path with a trailing separator.
        pub fn resource_path(&self) -> CString {
            CString::new(format!("{}/resources/", self.dir.display())).unwrap()
        }

        /// A co-simulation instance logging under `env` (see
        /// [`super::take_log`]).
        pub fn instantiate(&self, name: &str, env: usize) -> fmi3Instance {
            let name = CString::new(name).unwrap();
            let resources = self.resource_path();
            unsafe {
                self.binding.fmi3InstantiateCoSimulation(
                    name.as_ptr(),
                    self.token.as_ptr(),
                    resources.as_ptr(),
                    false,
                    true,
                    false,
                    false,
                    std::ptr::null(),
                    0,
                    env as *mut c_void,
                    Some(record),
                    None,
                )
            }
        }
    }
}
