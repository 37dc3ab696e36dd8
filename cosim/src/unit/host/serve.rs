//! The host's end: `testbed-fmu-host --memory-fd N --watch-fd M`, started
//! by [`super::HostedSlave`], never by hand.

use std::ffi::CString;
use std::io::Read;
use std::os::fd::{FromRawFd, OwnedFd, RawFd};
use std::process::ExitCode;

use super::channel::Region;
use super::wire::{self, Call, Reader, WireError, Writer, answer, status_code};
use crate::unit::slave::{self, Binary, CallError, Instance, SavedState};

/// Serves one FMU instance for the master that started this process, until
/// it frees the instance or goes away.
pub fn serve(args: impl Iterator<Item = String>) -> ExitCode {
    let args: Vec<String> = args.collect();
    let fd = |flag: &str| -> Option<RawFd> {
        let i = args.iter().position(|a| a == flag)?;
        args.get(i + 1)?.parse().ok()
    };
    let (Some(memory), Some(watch)) = (fd("--memory-fd"), fd("--watch-fd")) else {
        eprintln!(
            "testbed-fmu-host runs a controller FMU for the testbed, which starts it; it is not run by hand (usage: testbed-fmu-host --memory-fd N --watch-fd M)"
        );
        return ExitCode::from(2);
    };
    // SAFETY: the master handed these two descriptors over, open, for this
    // process alone.
    let (memory, watch) = unsafe { (OwnedFd::from_raw_fd(memory), OwnedFd::from_raw_fd(watch)) };
    // The watchdog: the master never writes to this pipe, so a read returns
    // only when the master's end closes, which is when it goes.
    let spawned = std::thread::Builder::new().name("watchdog".into()).spawn(move || {
        let mut f = std::fs::File::from(watch);
        let mut byte = [0u8; 1];
        while let Ok(n) = f.read(&mut byte) {
            if n == 0 {
                break;
            }
        }
        // SAFETY: ends the process now, whatever the FMU is doing, without
        // running its exit handlers (a guest's could hang).
        unsafe { libc::_exit(0) }
    });
    if let Err(e) = spawned {
        eprintln!("testbed-fmu-host: cannot watch the testbed: {e}");
        return ExitCode::from(3);
    }
    let mut region = match Region::open(memory) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("testbed-fmu-host: cannot map the shared page: {e}");
            return ExitCode::from(3);
        }
    };
    let mut host = Host::default();
    let mut last = 0;
    loop {
        let n = region.next_request(last);
        last = n;
        let request = region.message().to_vec();
        let (len, done) = {
            let mut w = Writer::new(region.payload());
            let done = host.answer(&request, &mut w);
            (w.len, done)
        };
        region.publish_response(n, len);
        if done {
            return ExitCode::SUCCESS;
        }
    }
}

#[derive(Default)]
struct Host {
    slave: Option<Box<dyn Instance>>,
}

impl Host {
    /// Runs one call and writes its answer; whether it was the last.
    fn answer(&mut self, request: &[u8], w: &mut Writer) -> bool {
        let mut r = Reader::new(request);
        let outcome =
            r.u32().and_then(|code| Call::from_code(code).ok_or(WireError::NoSuchCall(code))).and_then(|call| {
                let mut results = Vec::new();
                let ran = self.run(call, &mut r, &mut results)?;
                Ok((call, ran, results))
            });
        let written = match outcome {
            Ok((call, Ok(()), results)) => {
                w.u32(answer::OK).and_then(|()| write_results(w, &results)).map(|()| call == Call::FreeInstance)
            }
            Ok((_, Err(Failed::Call(e)), _)) => w
                .u32(answer::CALL_FAILED)
                .and_then(|()| w.u32(status_code(e.status)))
                .and_then(|()| w.bytes(e.call.as_bytes()))
                .and_then(|()| w.bytes(e.logged.as_deref().unwrap_or("").as_bytes()))
                .map(|()| false),
            Ok((_, Err(Failed::Instantiate(why)), _)) => {
                w.u32(answer::NOT_INSTANTIATED).and_then(|()| w.bytes(why.as_bytes())).map(|()| false)
            }
            Err(e) => w.u32(answer::UNREADABLE).and_then(|()| w.bytes(e.to_string().as_bytes())).map(|()| false),
        };
        if let Err(e) = &written {
            // A result too large for the page (a huge serialized state):
            // said instead of sent.
            w.len = 0;
            let _ = w.u32(answer::CALL_FAILED).and_then(|()| w.u32(status_code(crate::unit::slave::Status::Error)));
            let _ = w.bytes(b"an FMI function").and_then(|()| w.bytes(format!("its result: {e}").as_bytes()));
        }
        written.unwrap_or(false)
    }

    fn slave(&mut self, call: Call) -> Result<&mut Box<dyn Instance>, Failed> {
        self.slave.as_mut().ok_or_else(|| {
            Failed::Call(CallError::new(
                call.name(),
                crate::unit::slave::Status::Error,
                Some("no instance: fmi2Instantiate comes first".into()),
            ))
        })
    }

    fn run(&mut self, call: Call, r: &mut Reader, out: &mut Vec<Output>) -> Result<Result<(), Failed>, WireError> {
        macro_rules! slave {
            () => {
                match self.slave(call) {
                    Ok(s) => s,
                    Err(e) => return Ok(Err(e)),
                }
            };
        }
        let done = |x: Result<(), CallError>| Ok(x.map_err(Failed::Call));
        match call {
            Call::Instantiate => {
                let code = r.u32()?;
                let standard = wire::standard_of(code).ok_or(WireError::NoSuchStandard(code))?;
                let library = std::path::PathBuf::from(r.str()?);
                let guid = r.str()?.to_string();
                let resources = r.str()?.to_string();
                let name = r.str()?.to_string();
                let logging_on = r.u32()? != 0;
                let binary = Binary { standard, library, guid, resources };
                Ok(match slave::instantiate(&binary, &name, logging_on, true) {
                    Ok(s) => {
                        self.slave = Some(s);
                        Ok(())
                    }
                    Err(e) => Err(Failed::Instantiate(e.to_string())),
                })
            }
            Call::SetupExperiment => {
                let t = r.f64()?;
                done(slave!().setup_experiment(t))
            }
            Call::EnterInitializationMode => done(slave!().enter_initialization_mode()),
            Call::ExitInitializationMode => done(slave!().exit_initialization_mode()),
            Call::SetReal => {
                let vrs = r.u32s()?;
                let values = r.f64s()?;
                same_length(&vrs, values.len())?;
                done(slave!().set_real(&vrs, &values))
            }
            Call::SetInteger => {
                let vrs = r.u32s()?;
                let values = r.i32s()?;
                same_length(&vrs, values.len())?;
                done(slave!().set_integer(&vrs, &values))
            }
            Call::SetEnumeration => {
                let vrs = r.u32s()?;
                let values = r.i32s()?;
                same_length(&vrs, values.len())?;
                done(slave!().set_enumeration(&vrs, &values))
            }
            Call::SetBoolean => {
                let vrs = r.u32s()?;
                let values: Vec<bool> = r.u32s()?.into_iter().map(|b| b != 0).collect();
                same_length(&vrs, values.len())?;
                done(slave!().set_boolean(&vrs, &values))
            }
            Call::SetString => {
                let vrs = r.u32s()?;
                let values = (0..vrs.len())
                    .map(|_| r.bytes().and_then(|b| CString::new(b).map_err(|_| WireError::NotUtf8)))
                    .collect::<Result<Vec<_>, _>>()?;
                done(slave!().set_string(&vrs, &values))
            }
            Call::GetReal => {
                let vrs = r.u32s()?;
                let mut values = vec![0.0; vrs.len()];
                let got = slave!().get_real(&vrs, &mut values);
                out.push(Output::Reals(values));
                done(got)
            }
            Call::DoStep => {
                let (t, h) = (r.f64()?, r.f64()?);
                done(slave!().do_step(t, h))
            }
            Call::GetState => Ok(slave!().get_state().map(|s| out.push(Output::Id(s.0 as u32))).map_err(Failed::Call)),
            Call::SetState => {
                let id = r.u32()? as usize;
                done(slave!().set_state(SavedState(id)))
            }
            Call::SerializeState => {
                let id = r.u32()? as usize;
                Ok(slave!().serialize_state(SavedState(id)).map(|b| out.push(Output::Bytes(b))).map_err(Failed::Call))
            }
            Call::DeserializeState => {
                let bytes = r.bytes()?;
                Ok(slave!().deserialize_state(bytes).map(|s| out.push(Output::Id(s.0 as u32))).map_err(Failed::Call))
            }
            Call::FreeInstance => {
                // fmi2FreeInstance is the slave's drop.
                self.slave = None;
                Ok(Ok(()))
            }
        }
    }
}

fn same_length(vrs: &[u32], n: usize) -> Result<(), WireError> {
    if vrs.len() == n { Ok(()) } else { Err(WireError::Truncated) }
}

/// Why a call did not succeed in the host.
enum Failed {
    Call(CallError),
    Instantiate(String),
}

/// One result of a call, written after the OK.
enum Output {
    Reals(Vec<f64>),
    Id(u32),
    Bytes(Vec<u8>),
}

fn write_results(w: &mut Writer, results: &[Output]) -> Result<(), WireError> {
    results.iter().try_for_each(|r| match r {
        Output::Reals(v) => w.f64s(v),
        Output::Id(id) => w.u32(*id),
        Output::Bytes(b) => w.bytes(b),
    })
}
