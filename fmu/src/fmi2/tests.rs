//! The export layer through its C functions: every export reports under its own
//! name, and a panic in a body becomes a logged `fmi2Fatal`.

use super::state::{enter, fun};
use super::*;
use crate::Kind;
use std::ffi::{c_char, c_void, CStr, CString};
use std::path::PathBuf;
use std::sync::Mutex;

/// What the master's logger received: (status, category, message).
type Log = Mutex<Vec<(Fmi2Status, String, String)>>;

/// A logger that appends to the [`Log`] its environment points to.
///
/// # Safety
/// `env` is a live `Log`; the strings are NUL-terminated.
unsafe extern "C" fn record(
    env: *mut c_void,
    _name: *const c_char,
    status: Fmi2Status,
    category: *const c_char,
    message: *const c_char,
) {
    // SAFETY: see the function's contract.
    let (log, cat, msg) = unsafe {
        (
            &*(env as *const Log),
            CStr::from_ptr(category).to_string_lossy().into_owned(),
            CStr::from_ptr(message).to_string_lossy().into_owned(),
        )
    };
    log.lock().unwrap().push((status, cat, msg));
}

/// A resources folder with the paper-2 fleet, a logger and the GUID of a model.
struct Master {
    dir: PathBuf,
    uri: CString,
    guid: CString,
    log: Box<Log>,
    callbacks: Box<Fmi2CallbackFunctions>,
}

impl Master {
    fn new(kind: Kind, tag: &str) -> Master {
        let text = include_str!("../../../examples/fleets/paper-2.toml");
        let fleet = comanip_fleet::parse(text).unwrap();
        let (_, guid) = crate::build(kind, &fleet, text).unwrap();
        let dir = std::env::temp_dir().join(format!("comanip-fmi2-{tag}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("fleet.toml"), text).unwrap();
        let log: Box<Log> = Box::default();
        // SAFETY: the master calls the logger with the variadic signature, whose
        // extra arguments (there are none: every `%` is doubled) a non-variadic
        // x86-64/aarch64 SysV callee ignores.
        let logger = unsafe {
            std::mem::transmute::<
                unsafe extern "C" fn(*mut c_void, *const c_char, u32, *const c_char, *const c_char),
                Fmi2CallbackLogger,
            >(record)
        };
        let callbacks = Box::new(Fmi2CallbackFunctions {
            logger,
            allocate_memory: None,
            free_memory: None,
            step_finished: None,
            component_environment: &*log as *const Log as *mut c_void,
        });
        Master {
            uri: CString::new(dir.to_string_lossy().as_bytes()).unwrap(),
            guid: CString::new(guid).unwrap(),
            dir,
            log,
            callbacks,
        }
    }

    /// A new instance with every log category on.
    fn instance(&self) -> Fmi2Component {
        // SAFETY: valid strings and callbacks that outlive the instance.
        let c = unsafe {
            fmi2Instantiate(
                c"test".as_ptr(),
                1,
                self.guid.as_ptr(),
                self.uri.as_ptr(),
                &*self.callbacks,
                0,
                1,
            )
        };
        assert!(!c.is_null(), "{:?}", self.take());
        c
    }

    fn take(&self) -> Vec<(Fmi2Status, String, String)> {
        std::mem::take(&mut *self.log.lock().unwrap())
    }
}

impl Drop for Master {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

type Call = fn(Fmi2Component) -> Fmi2Status;

/// Every export that takes an instance, called on a live instance with harmless
/// arguments (NULL arrays of length 0, NULL outputs), under the name the
/// standard gives it.
const CALLS: [(&str, Call); 31] = {
    use std::ptr::{null, null_mut};
    [
        ("fmi2SetDebugLogging", |c| unsafe {
            fmi2SetDebugLogging(c, 1, 0, null())
        }),
        ("fmi2SetupExperiment", |c| unsafe {
            fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0)
        }),
        ("fmi2EnterInitializationMode", |c| unsafe {
            fmi2EnterInitializationMode(c)
        }),
        ("fmi2ExitInitializationMode", |c| unsafe {
            fmi2ExitInitializationMode(c)
        }),
        ("fmi2Terminate", |c| unsafe { fmi2Terminate(c) }),
        ("fmi2Reset", |c| unsafe { fmi2Reset(c) }),
        ("fmi2GetReal", |c| unsafe {
            fmi2GetReal(c, null(), 0, null_mut())
        }),
        ("fmi2GetInteger", |c| unsafe {
            fmi2GetInteger(c, null(), 0, null_mut())
        }),
        ("fmi2GetBoolean", |c| unsafe {
            fmi2GetBoolean(c, null(), 0, null_mut())
        }),
        ("fmi2GetString", |c| unsafe {
            fmi2GetString(c, null(), 0, null_mut())
        }),
        ("fmi2SetReal", |c| unsafe {
            fmi2SetReal(c, null(), 0, null())
        }),
        ("fmi2SetInteger", |c| unsafe {
            fmi2SetInteger(c, null(), 0, null())
        }),
        ("fmi2SetBoolean", |c| unsafe {
            fmi2SetBoolean(c, null(), 0, null())
        }),
        ("fmi2SetString", |c| unsafe {
            fmi2SetString(c, null(), 0, null())
        }),
        ("fmi2GetFMUstate", |c| unsafe {
            fmi2GetFMUstate(c, null_mut())
        }),
        ("fmi2SetFMUstate", |c| unsafe {
            fmi2SetFMUstate(c, null_mut())
        }),
        ("fmi2FreeFMUstate", |c| unsafe {
            fmi2FreeFMUstate(c, null_mut())
        }),
        ("fmi2SerializedFMUstateSize", |c| unsafe {
            fmi2SerializedFMUstateSize(c, null_mut(), null_mut())
        }),
        ("fmi2SerializeFMUstate", |c| unsafe {
            fmi2SerializeFMUstate(c, null_mut(), null_mut(), 0)
        }),
        ("fmi2DeSerializeFMUstate", |c| unsafe {
            fmi2DeSerializeFMUstate(c, null(), 0, null_mut())
        }),
        ("fmi2GetDirectionalDerivative", |c| unsafe {
            fmi2GetDirectionalDerivative(c, null(), 0, null(), 0, null(), null_mut())
        }),
        ("fmi2SetRealInputDerivatives", |c| unsafe {
            fmi2SetRealInputDerivatives(c, null(), 0, null(), null())
        }),
        ("fmi2GetRealOutputDerivatives", |c| unsafe {
            fmi2GetRealOutputDerivatives(c, null(), 0, null(), null_mut())
        }),
        ("fmi2DoStep", |c| unsafe { fmi2DoStep(c, 0.0, 0.01, 1) }),
        ("fmi2CancelStep", |c| unsafe { fmi2CancelStep(c) }),
        ("fmi2GetStatus", |c| unsafe {
            fmi2GetStatus(c, 0, null_mut())
        }),
        ("fmi2GetRealStatus", |c| unsafe {
            fmi2GetRealStatus(c, 2, null_mut())
        }),
        ("fmi2GetIntegerStatus", |c| unsafe {
            fmi2GetIntegerStatus(c, 0, null_mut())
        }),
        ("fmi2GetBooleanStatus", |c| unsafe {
            fmi2GetBooleanStatus(c, 3, null_mut())
        }),
        ("fmi2GetStringStatus", |c| unsafe {
            fmi2GetStringStatus(c, 1, null_mut())
        }),
        ("fmi2FreeInstance", |c| {
            unsafe { fmi2FreeInstance(c) };
            OK
        }),
    ]
};

/// The first message after a call names the function: `logCalls` when the
/// call is allowed in the state, else "NAME: Illegal call sequence ...". In
/// StepComplete and in Instantiated, so that both kinds of message occur.
#[test]
fn every_export_reports_under_its_own_name() {
    let m = Master::new(Kind::Plant, "names");
    let mut kinds = std::collections::BTreeSet::new();
    for step_complete in [false, true] {
        for (name, call) in CALLS {
            let c = m.instance();
            if step_complete {
                // SAFETY: a live instance.
                unsafe {
                    fmi2EnterInitializationMode(c);
                    fmi2ExitInitializationMode(c);
                }
            }
            m.take();
            call(c);
            let log = m.take();
            let (status, cat, msg) = log.first().unwrap_or_else(|| panic!("{name}: no message"));
            if *status == OK {
                assert_eq!((cat.as_str(), msg.as_str()), ("logCalls", name));
            } else {
                assert_eq!(*status, ERROR);
                let want = format!("{name}: Illegal call sequence");
                assert!(msg.starts_with(&want), "{name}: {msg}");
            }
            for (_, _, msg) in log.iter().filter(|l| l.0 >= ERROR) {
                assert!(msg.starts_with(&format!("{name}: ")), "{msg}");
            }
            kinds.insert(*status);
            if name != "fmi2FreeInstance" {
                // SAFETY: not freed yet.
                unsafe { fmi2FreeInstance(c) };
            }
        }
    }
    assert_eq!(kinds.len(), 2, "both allowed and illegal calls occurred");
}

/// `fmi2Instantiate` reports under its name (it has no instance to log calls
/// for; a wrong GUID is refused with a message).
#[test]
fn instantiate_reports_under_its_name() {
    let m = Master::new(Kind::Controller, "instantiate");
    // SAFETY: valid strings and callbacks.
    let c = unsafe {
        fmi2Instantiate(
            c"test".as_ptr(),
            1,
            c"{bad}".as_ptr(),
            m.uri.as_ptr(),
            &*m.callbacks,
            0,
            0,
        )
    };
    assert!(c.is_null());
    let log = m.take();
    assert_eq!(log.len(), 1);
    assert!(log[0].2.starts_with("fmi2Instantiate: wrong GUID {bad}"));
    assert_eq!((log[0].0, log[0].1.as_str()), (ERROR, "logStatusError"));
}

/// A panic inside a body does not unwind into the master: `fmi2Fatal`, logged
/// with the function's name and the panic message; the instance can be freed.
#[test]
fn panic_becomes_logged_fatal() {
    let m = Master::new(Kind::Plant, "panic");
    let c = m.instance();
    m.take();
    let st = enter(c, fun::fmi2Reset, |_| panic!("deliberate test panic"));
    assert_eq!(st, FATAL);
    let log = m.take();
    let last = log.last().unwrap();
    assert_eq!(last.0, FATAL);
    assert_eq!(last.2, "fmi2Reset: internal error: deliberate test panic");
    // SAFETY: a live instance, freed once.
    unsafe { fmi2FreeInstance(c) };
}

/// FMU-state arguments are looked up among the instance's own states before
/// use: the state itself passed to `fmi2FreeFMUstate` in place of the address of
/// the master's variable (what the Reference-FMUs' fmusim v0.0.39 does when it
/// saves or restores a state file; it crashed the FMU), a stale copy of a freed
/// state, a foreign pointer and an uninitialised variable are refused with a
/// logged reason, and the instance's states stay usable.
#[test]
fn fmu_state_arguments_are_checked_before_use() {
    use std::ptr::null_mut;
    let m = Master::new(Kind::Plant, "states");
    let c = m.instance();
    let mut foreign = [0u64; 8];
    let foreign = foreign.as_mut_ptr() as Fmi2FMUstate;
    // SAFETY: a live instance; every pointer passed is either one of its states,
    // a writable local variable, or a pointer the FMU must not dereference.
    unsafe {
        fmi2EnterInitializationMode(c);
        fmi2ExitInitializationMode(c);
        let mut s: Fmi2FMUstate = null_mut();
        assert_eq!(fmi2GetFMUstate(c, &mut s), OK);
        assert!(!s.is_null());
        m.take();

        // The state in place of its variable (fmusim's FMISaveFMUStateToFile).
        assert_eq!(fmi2FreeFMUstate(c, s as *mut Fmi2FMUstate), ERROR);
        let log = m.take();
        assert!(
            log.iter()
                .any(|l| l.0 == ERROR && l.2.contains("instead of the address")),
            "{log:?}"
        );
        assert_eq!(fmi2SetFMUstate(c, s), OK, "the state was kept");

        // A foreign pointer, as the state or held by the variable.
        let mut n = 0usize;
        assert_eq!(fmi2SetFMUstate(c, foreign), ERROR);
        assert_eq!(fmi2SerializedFMUstateSize(c, foreign, &mut n), ERROR);
        assert_eq!(n, 0);
        let mut buf = [0u8; 4096];
        assert_eq!(
            fmi2SerializeFMUstate(c, foreign, buf.as_mut_ptr() as *mut Fmi2Byte, buf.len()),
            ERROR
        );
        let mut garbage = foreign;
        assert_eq!(
            fmi2GetFMUstate(c, &mut garbage),
            ERROR,
            "uninitialised variable"
        );
        assert_eq!(garbage, foreign, "nothing written");
        assert_eq!(fmi2FreeFMUstate(c, &mut garbage), ERROR);
        assert_eq!(garbage, foreign);
        let log = m.take();
        assert_eq!(log.iter().filter(|l| l.0 == ERROR).count(), 5, "{log:?}");

        // The normal path still round-trips, and a freed state is gone.
        assert_eq!(fmi2SerializedFMUstateSize(c, s, &mut n), OK);
        assert!(n > 0 && n <= buf.len());
        assert_eq!(
            fmi2SerializeFMUstate(c, s, buf.as_mut_ptr() as *mut Fmi2Byte, n),
            OK
        );
        let mut d: Fmi2FMUstate = null_mut();
        assert_eq!(
            fmi2DeSerializeFMUstate(c, buf.as_ptr() as *const Fmi2Byte, n, &mut d),
            OK
        );
        assert!(!d.is_null() && d != s);
        assert_eq!(fmi2SetFMUstate(c, d), OK);
        let stale = s;
        assert_eq!(fmi2FreeFMUstate(c, &mut s), OK);
        assert!(s.is_null());
        let mut copy = stale;
        assert_eq!(fmi2SetFMUstate(c, stale), ERROR, "freed");
        assert_eq!(fmi2FreeFMUstate(c, &mut copy), ERROR, "freed twice");
        assert_eq!(fmi2FreeFMUstate(c, &mut d), OK);
        // `d`'s successor is left to fmi2FreeInstance (valgrind-clean by ownership).
        let mut left: Fmi2FMUstate = null_mut();
        assert_eq!(fmi2GetFMUstate(c, &mut left), OK);
        fmi2FreeInstance(c);
    }
}

/// Reals set through `fmi2SetReal` read back through `fmi2GetReal`, on the model's fast
/// path (the controller's states) and on the checked path (a parameter among them, and
/// the plant, whose model has no fast path); a refused call stores nothing and is
/// logged.
#[test]
fn reals_round_trip_through_the_exports() {
    let text = include_str!("../../../examples/fleets/paper-2.toml");
    let fleet = comanip_fleet::parse(text).unwrap();
    for (kind, names, refused) in [
        (
            Kind::Controller,
            ["robot[1].x", "robot[2].psi", "gains.k1"],
            0,
        ),
        (
            Kind::Plant,
            ["robot[1].u", "robot[2].omega", "robot[1].arm[1].dq[2]"],
            1,
        ),
    ] {
        let (model, _) = crate::build(kind, &fleet, text).unwrap();
        let vr = |n: &str| model.table().iter().position(|v| v.name == n).unwrap() as u32;
        let vrs: Vec<u32> = names.iter().map(|n| vr(n)).collect();
        let m = Master::new(kind, "reals");
        let c = m.instance();
        // SAFETY: a live instance; every array holds as many values as passed.
        unsafe {
            assert_eq!(fmi2EnterInitializationMode(c), OK);
            assert_eq!(fmi2ExitInitializationMode(c), OK);
            for (n, vals) in [(2, [0.25, -0.5, 0.0]), (3, [0.75, 0.125, 0.625])] {
                assert_eq!(
                    fmi2SetReal(c, vrs.as_ptr(), n, vals.as_ptr()),
                    OK,
                    "{kind:?}"
                );
                let mut got = [f64::NAN; 3];
                assert_eq!(fmi2GetReal(c, vrs.as_ptr(), n, got.as_mut_ptr()), OK);
                assert_eq!(got[..n], vals[..n], "{kind:?}");
            }
            m.take();
            let bad = [1.5, f64::NAN];
            let pair = [vrs[refused], vrs[2]];
            assert_eq!(fmi2SetReal(c, pair.as_ptr(), 2, bad.as_ptr()), ERROR);
            let log = m.take();
            assert!(
                log.iter()
                    .any(|l| l.0 == ERROR && l.2.contains("non-finite")),
                "{log:?}"
            );
            let mut got = [f64::NAN; 3];
            assert_eq!(fmi2GetReal(c, vrs.as_ptr(), 3, got.as_mut_ptr()), OK);
            assert_eq!(got, [0.75, 0.125, 0.625], "{kind:?}: nothing stored");
            fmi2FreeInstance(c);
        }
    }
}
