//! What one call and its answer look like in the shared payload: a call
//! code, then its arguments as they are (little-endian numbers, arrays
//! behind their length, strings as bytes behind theirs).
//!
//! Written by hand rather than through a serde format because the arrays
//! are the hot path: a step's inputs go into the page as one run of `f64`s
//! the host reads straight back, with no per-value encoder between, and the
//! whole format is the few functions below.

use super::super::slave::{Standard, Status};

/// One FMI call the master asks the host to make.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Call {
    Instantiate = 1,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    SetReal,
    SetInteger,
    SetBoolean,
    SetString,
    GetReal,
    DoStep,
    GetState,
    SetState,
    SerializeState,
    DeserializeState,
    FreeInstance,
    SetEnumeration,
}

impl Call {
    const ALL: [Call; 16] = [
        Call::Instantiate,
        Call::SetupExperiment,
        Call::EnterInitializationMode,
        Call::ExitInitializationMode,
        Call::SetReal,
        Call::SetInteger,
        Call::SetBoolean,
        Call::SetString,
        Call::GetReal,
        Call::DoStep,
        Call::GetState,
        Call::SetState,
        Call::SerializeState,
        Call::DeserializeState,
        Call::FreeInstance,
        Call::SetEnumeration,
    ];

    pub fn from_code(code: u32) -> Option<Self> {
        Self::ALL.into_iter().find(|c| *c as u32 == code)
    }

    /// The FMI 2.0 function it makes.
    pub fn name(self) -> &'static str {
        self.name_in(Standard::Fmi2)
    }

    /// The function it makes in `standard`, as errors name it.
    pub fn name_in(self, standard: Standard) -> &'static str {
        let (fmi2, fmi3) = match self {
            Call::Instantiate => ("fmi2Instantiate", "fmi3InstantiateCoSimulation"),
            // FMI 3.0's start time goes to fmi3EnterInitializationMode.
            Call::SetupExperiment => ("fmi2SetupExperiment", "fmi3EnterInitializationMode"),
            Call::EnterInitializationMode => ("fmi2EnterInitializationMode", "fmi3EnterInitializationMode"),
            Call::ExitInitializationMode => ("fmi2ExitInitializationMode", "fmi3ExitInitializationMode"),
            Call::SetReal => ("fmi2SetReal", "fmi3SetFloat64"),
            Call::SetInteger => ("fmi2SetInteger", "fmi3SetInt32"),
            Call::SetEnumeration => ("fmi2SetInteger", "fmi3SetInt64"),
            Call::SetBoolean => ("fmi2SetBoolean", "fmi3SetBoolean"),
            Call::SetString => ("fmi2SetString", "fmi3SetString"),
            Call::GetReal => ("fmi2GetReal", "fmi3GetFloat64"),
            Call::DoStep => ("fmi2DoStep", "fmi3DoStep"),
            Call::GetState => ("fmi2GetFMUstate", "fmi3GetFMUState"),
            Call::SetState => ("fmi2SetFMUstate", "fmi3SetFMUState"),
            Call::SerializeState => ("fmi2SerializeFMUstate", "fmi3SerializeFMUState"),
            Call::DeserializeState => ("fmi2DeSerializeFMUstate", "fmi3DeserializeFMUState"),
            Call::FreeInstance => ("fmi2FreeInstance", "fmi3FreeInstance"),
        };
        match standard {
            Standard::Fmi2 => fmi2,
            Standard::Fmi3 => fmi3,
        }
    }
}

/// Every FMI function name a failed call can carry back (a state's
/// serialization fails in either of two functions).
pub fn static_call_name(name: &str) -> &'static str {
    Call::ALL
        .into_iter()
        .flat_map(|c| [c.name_in(Standard::Fmi2), c.name_in(Standard::Fmi3)])
        .chain(["fmi2SerializedFMUstateSize", "fmi3SerializedFMUStateSize"])
        .find(|n| *n == name)
        .unwrap_or("an FMI function")
}

/// The standard's code in the instantiate call.
pub fn standard_code(s: Standard) -> u32 {
    match s {
        Standard::Fmi2 => 2,
        Standard::Fmi3 => 3,
    }
}

pub fn standard_of(code: u32) -> Option<Standard> {
    match code {
        2 => Some(Standard::Fmi2),
        3 => Some(Standard::Fmi3),
        _ => None,
    }
}

/// How the host answered.
pub mod answer {
    /// The call returned fmi2OK or fmi2Warning; its results follow.
    pub const OK: u32 = 0;
    /// The call failed: status, function, what the FMU logged.
    pub const CALL_FAILED: u32 = 1;
    /// fmi2Instantiate failed: the message.
    pub const NOT_INSTANTIATED: u32 = 2;
    /// The host could not read the call: the message.
    pub const UNREADABLE: u32 = 3;
}

pub fn status_code(s: Status) -> u32 {
    match s {
        Status::Ok => 0,
        Status::Warning => 1,
        Status::Discard => 2,
        Status::Error => 3,
        Status::Fatal => 4,
        Status::Pending => 5,
    }
}

/// A status as the host wrote it: the FMI numbers ([`status_code`]).
pub fn status_of(code: u32) -> Status {
    Status::of(code)
}

/// A message that does not fit or does not read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WireError {
    #[error("{need} bytes do not fit the {have}-byte shared page")]
    TooLarge { need: usize, have: usize },
    #[error("the message ends early")]
    Truncated,
    #[error("a string is not UTF-8")]
    NotUtf8,
    #[error("no call has code {0}")]
    NoSuchCall(u32),
    #[error("no FMI standard has code {0}")]
    NoSuchStandard(u32),
}

/// Writes a message into the payload.
pub struct Writer<'a> {
    buf: &'a mut [u8],
    pub len: usize,
}

impl<'a> Writer<'a> {
    pub fn new(buf: &'a mut [u8]) -> Self {
        Self { buf, len: 0 }
    }

    fn put(&mut self, bytes: &[u8]) -> Result<(), WireError> {
        let end = self.len + bytes.len();
        if end > self.buf.len() {
            return Err(WireError::TooLarge { need: end, have: self.buf.len() });
        }
        self.buf[self.len..end].copy_from_slice(bytes);
        self.len = end;
        Ok(())
    }

    pub fn u32(&mut self, x: u32) -> Result<(), WireError> {
        self.put(&x.to_le_bytes())
    }

    pub fn f64(&mut self, x: f64) -> Result<(), WireError> {
        self.put(&x.to_le_bytes())
    }

    pub fn bytes(&mut self, b: &[u8]) -> Result<(), WireError> {
        self.u32(b.len() as u32)?;
        self.put(b)
    }

    pub fn u32s(&mut self, xs: &[u32]) -> Result<(), WireError> {
        self.u32(xs.len() as u32)?;
        xs.iter().try_for_each(|x| self.u32(*x))
    }

    pub fn i32s(&mut self, xs: &[i32]) -> Result<(), WireError> {
        self.u32(xs.len() as u32)?;
        xs.iter().try_for_each(|x| self.put(&x.to_le_bytes()))
    }

    pub fn f64s(&mut self, xs: &[f64]) -> Result<(), WireError> {
        self.u32(xs.len() as u32)?;
        xs.iter().try_for_each(|x| self.f64(*x))
    }
}

/// Reads a message out of the payload.
pub struct Reader<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    pub fn new(buf: &'a [u8]) -> Self {
        Self { buf, pos: 0 }
    }

    fn take(&mut self, n: usize) -> Result<&'a [u8], WireError> {
        let end = self.pos.checked_add(n).filter(|e| *e <= self.buf.len()).ok_or(WireError::Truncated)?;
        let b = &self.buf[self.pos..end];
        self.pos = end;
        Ok(b)
    }

    pub fn u32(&mut self) -> Result<u32, WireError> {
        Ok(u32::from_le_bytes(self.take(4)?.try_into().expect("four bytes")))
    }

    pub fn i32(&mut self) -> Result<i32, WireError> {
        Ok(i32::from_le_bytes(self.take(4)?.try_into().expect("four bytes")))
    }

    pub fn f64(&mut self) -> Result<f64, WireError> {
        Ok(f64::from_le_bytes(self.take(8)?.try_into().expect("eight bytes")))
    }

    pub fn bytes(&mut self) -> Result<&'a [u8], WireError> {
        let n = self.u32()? as usize;
        self.take(n)
    }

    pub fn str(&mut self) -> Result<&'a str, WireError> {
        std::str::from_utf8(self.bytes()?).map_err(|_| WireError::NotUtf8)
    }

    /// A length, checked against what is left so that a corrupt one
    /// allocates nothing.
    fn count(&mut self, each: usize) -> Result<usize, WireError> {
        let n = self.u32()? as usize;
        if n.saturating_mul(each) > self.buf.len() - self.pos {
            return Err(WireError::Truncated);
        }
        Ok(n)
    }

    pub fn u32s(&mut self) -> Result<Vec<u32>, WireError> {
        let n = self.count(4)?;
        (0..n).map(|_| self.u32()).collect()
    }

    pub fn i32s(&mut self) -> Result<Vec<i32>, WireError> {
        let n = self.count(4)?;
        (0..n).map(|_| self.i32()).collect()
    }

    /// Reads an array of `f64` into `out`, which must be of its length.
    pub fn f64s_into(&mut self, out: &mut [f64]) -> Result<(), WireError> {
        if self.count(8)? != out.len() {
            return Err(WireError::Truncated);
        }
        out.iter_mut().try_for_each(|x| {
            *x = self.f64()?;
            Ok(())
        })
    }

    pub fn f64s(&mut self) -> Result<Vec<f64>, WireError> {
        let n = self.count(8)?;
        (0..n).map(|_| self.f64()).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn what_is_written_reads_back_and_a_short_or_corrupt_message_is_refused() {
        let mut buf = [0u8; 128];
        let mut w = Writer::new(&mut buf);
        w.u32(Call::SetReal as u32).unwrap();
        w.u32s(&[3, 7]).unwrap();
        w.f64s(&[1.5, -0.0]).unwrap();
        w.bytes(b"pd").unwrap();
        let len = w.len;
        let mut r = Reader::new(&buf[..len]);
        assert_eq!(Call::from_code(r.u32().unwrap()), Some(Call::SetReal));
        assert_eq!(r.u32s().unwrap(), vec![3, 7]);
        let mut v = [0.0; 2];
        r.f64s_into(&mut v).unwrap();
        assert_eq!(v[0], 1.5);
        assert!(v[1].is_sign_negative(), "bits, not just values");
        assert_eq!(r.str().unwrap(), "pd");
        assert_eq!(r.u32(), Err(WireError::Truncated));
        // A length that claims more than is there allocates nothing.
        let mut r = Reader::new(&[0xff, 0xff, 0xff, 0x7f]);
        assert_eq!(r.f64s(), Err(WireError::Truncated));
        let mut small = [0u8; 6];
        assert!(matches!(Writer::new(&mut small).f64s(&[1.0]), Err(WireError::TooLarge { need: 12, have: 6 })));
        assert_eq!(static_call_name("fmi2DoStep"), "fmi2DoStep");
        assert_eq!(Call::from_code(99), None);
    }
}
