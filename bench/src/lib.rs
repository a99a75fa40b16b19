//! Benchmark harnesses of comanip: the fleets the benchmarks run (the
//! four reference fleets and generated fleets of M = 2, 4, 8, 16 end-effectors),
//! and one controller step driven three ways — the core directly, the C API
//! (`comanip_step`, the rlib's `extern "C"` function, exactly what the `.so`
//! exports), and the controller FMU (`fmi2SetReal` + `fmi2DoStep` + `fmi2GetReal`
//! of the rlib's exported FMI functions, on an instance that loaded its fleet from
//! a `resources/fleet.toml` like a packaged FMU).
//!
//! The benches are in `benches/layers.rs` (`cargo bench -p comanip-bench`); the
//! no-allocation proof is `tests/no_alloc.rs`.

#![deny(missing_docs)]
#![allow(clippy::missing_safety_doc)]

use comanip_capi as capi;
use comanip_core::{Controller, FleetConfig, Output, Plant, Real, RobotCommand, RobotState};
use comanip_fleet::Fleet;
use comanip_fmu::fmi2;
use std::ffi::{c_char, c_void, CString};
use std::path::{Path, PathBuf};

/// Root of the workspace.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."))
}

/// A fleet of `examples/fleets` (one of [`comanip_fleet::REFERENCE_FLEETS`]) and its text.
pub fn reference_fleet(name: &str) -> (Fleet, String) {
    let path = comanip_fleet::reference_fleet_path(
        std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/..")),
        name,
    );
    let text = std::fs::read_to_string(&path).expect("fleet file");
    (comanip_fleet::parse(&text).expect("valid fleet"), text)
}

pub use comanip_fleet::generated::{generated_fleet, generated_fleet_toml};

/// The fleet's initial states (the plant's start).
pub fn initial_states<T: Real>(cfg: &FleetConfig<f64>) -> Vec<RobotState<T>> {
    let c: FleetConfig<T> = cfg.cast();
    c.robots().iter().map(RobotState::initial).collect()
}

/// States a short way into the closed loop (`steps` periods of 10 ms from the
/// start), so the benchmarks see a typical, not a special, configuration.
pub fn warm_states(cfg: &FleetConfig<f64>, steps: usize) -> Vec<RobotState<f64>> {
    let mut ctl = Controller::new(*cfg).expect("controller");
    let mut plant = Plant::new(*cfg, 1).expect("plant");
    let mut out = Output::zero();
    for k in 0..steps {
        ctl.step(k as f64 * 0.01, plant.states(), None, &mut out)
            .expect("step");
        let n = cfg.n_robots;
        plant.step(&out.commands[..n], 0.01).expect("plant step");
    }
    plant.states().to_vec()
}

/// Casts states to another scalar.
pub fn cast_states<T: Real>(s: &[RobotState<f64>]) -> Vec<RobotState<T>> {
    s.iter()
        .map(|s| RobotState {
            pose: s.pose.map(T::of),
            q: s.q.map(|q| q.map(T::of)),
        })
        .collect()
}

/// One controller step through the C API (caller storage, `comanip_step`).
pub struct CapiStep<T> {
    storage: Vec<u64>,
    meas: Vec<capi::comanip_measurement<T>>,
    cmd: Vec<capi::comanip_command<T>>,
}

/// Scalars the C API has a flavour for.
pub trait CapiReal: Real {
    /// `comanip_init` / `comanip_init_f`.
    unsafe fn init(ctl: *mut u64, f: &capi::comanip_fleet<Self>) -> capi::comanip_status;
    /// `comanip_step` / `comanip_step_f`.
    unsafe fn step(
        ctl: *mut u64,
        t: f64,
        m: *const capi::comanip_measurement<Self>,
        nm: usize,
        c: *mut capi::comanip_command<Self>,
        nc: usize,
    ) -> capi::comanip_status;
}

impl CapiReal for f64 {
    unsafe fn init(ctl: *mut u64, f: &capi::comanip_fleet<f64>) -> capi::comanip_status {
        unsafe { capi::comanip_init(ctl.cast(), size_of::<capi::comanip_controller_t>(), f) }
    }
    unsafe fn step(
        ctl: *mut u64,
        t: f64,
        m: *const capi::comanip_measurement<f64>,
        nm: usize,
        c: *mut capi::comanip_command<f64>,
        nc: usize,
    ) -> capi::comanip_status {
        unsafe { capi::comanip_step(ctl.cast(), t, m, nm, c, nc) }
    }
}

impl CapiReal for f32 {
    unsafe fn init(ctl: *mut u64, f: &capi::comanip_fleet<f32>) -> capi::comanip_status {
        unsafe { capi::comanip_init_f(ctl.cast(), size_of::<capi::comanip_controller_f_t>(), f) }
    }
    unsafe fn step(
        ctl: *mut u64,
        t: f64,
        m: *const capi::comanip_measurement<f32>,
        nm: usize,
        c: *mut capi::comanip_command<f32>,
        nc: usize,
    ) -> capi::comanip_status {
        unsafe { capi::comanip_step_f(ctl.cast(), t, m, nm, c, nc) }
    }
}

impl<T: CapiReal> CapiStep<T> {
    /// A C API controller for the fleet, measuring `states` (each step stamps them
    /// at its time, as a firmware stamps fresh measurements).
    pub fn new(cfg: &FleetConfig<f64>, states: &[RobotState<T>]) -> Self {
        let cfg_t: FleetConfig<T> = cfg.cast();
        let desc = capi::from_config(&cfg_t);
        let mut storage = vec![0u64; capi::COMANIP_CONTROLLER_WORDS];
        // SAFETY: storage has COMANIP_CONTROLLER_WORDS words (enough for both flavours).
        let st = unsafe { T::init(storage.as_mut_ptr(), &desc) };
        assert_eq!(st, capi::comanip_status::COMANIP_OK);
        let meas = states
            .iter()
            .map(|s| capi::comanip_measurement {
                timestamp: 0.0,
                pose: s.pose,
                q: s.q,
            })
            .collect();
        CapiStep {
            storage,
            meas,
            cmd: vec![RobotCommand::zero().into(); states.len()],
        }
    }

    /// One `comanip_step` at time `t` (≥ the previous one), the measurements stamped at `t`.
    #[inline]
    pub fn step(&mut self, t: T) -> capi::comanip_status {
        for m in &mut self.meas {
            m.timestamp = t.to_f64();
        }
        // SAFETY: live storage initialised by comanip_init; lengths are the vectors'.
        unsafe {
            T::step(
                self.storage.as_mut_ptr(),
                t.to_f64(),
                self.meas.as_ptr(),
                self.meas.len(),
                self.cmd.as_mut_ptr(),
                self.cmd.len(),
            )
        }
    }

    /// The last commands.
    pub fn commands(&self) -> Vec<RobotCommand<T>> {
        self.cmd.iter().map(|&c| c.into()).collect()
    }
}

unsafe extern "C" fn quiet_logger(
    _env: *mut c_void,
    _name: *const c_char,
    _status: u32,
    _cat: *const c_char,
    _msg: *const c_char,
) {
}

/// One controller step through the controller FMU's FMI 2.0 functions.
pub struct FmuStep {
    comp: fmi2::Fmi2Component,
    _dir: PathBuf,
    _cb: Box<fmi2::Fmi2CallbackFunctions>,
    /// Value references of the state inputs.
    pub in_vr: Vec<u32>,
    /// Values for them (the measured states).
    pub in_val: Vec<f64>,
    /// Value references of the command outputs (`robot[i].u`, `omega`, `u_lat`, `delta`, `dq`).
    pub cmd_vr: Vec<u32>,
    /// Value references of every Real output (commands, `ee.*`, `formation.*`).
    pub all_vr: Vec<u32>,
    /// Output buffer (length of `all_vr`).
    pub out: Vec<f64>,
    /// Current communication point.
    pub t: f64,
}

/// The value references of the fleet's state inputs (`robot[i].x`, `y`, `psi`,
/// `robot[i].arm[j].q[k]`) in the FMU's `table`, and the values of `states` for them.
fn state_inputs(
    table: &[comanip_fmu::model::Var],
    fleet: &Fleet,
    states: &[RobotState<f64>],
) -> (Vec<u32>, Vec<f64>) {
    let vr_of = |n: &str| {
        table
            .iter()
            .position(|v| v.name == n)
            .unwrap_or_else(|| panic!("no variable {n}")) as u32
    };
    let mut in_vr = Vec::new();
    let mut in_val = Vec::new();
    for (i, (r, s)) in fleet.config.robots().iter().zip(states).enumerate() {
        for (c, n) in ["x", "y", "psi"].iter().enumerate() {
            in_vr.push(vr_of(&format!("robot[{}].{n}", i + 1)));
            in_val.push(s.pose[c]);
        }
        for j in 0..r.n_arms {
            for k in 0..4 {
                in_vr.push(vr_of(&format!(
                    "robot[{}].arm[{}].q[{}]",
                    i + 1,
                    j + 1,
                    k + 1
                )));
                in_val.push(s.q[j][k]);
            }
        }
    }
    (in_vr, in_val)
}

/// The value references of the FMU's command outputs and of all its Real outputs
/// (the Integer `status` output is not `fmi2GetReal`'s).
fn outputs(table: &[comanip_fmu::model::Var]) -> (Vec<u32>, Vec<u32>) {
    let is_cmd = |n: &str| {
        n.starts_with("robot[")
            && [".u", ".omega", ".u_lat", ".delta"]
                .iter()
                .any(|s| n.ends_with(s))
            || n.contains(".dq[")
    };
    let outputs: Vec<(u32, &str)> = table
        .iter()
        .enumerate()
        .filter(|(_, v)| {
            v.causality == comanip_fmu::model::Causality::Output
                && v.ty == comanip_fmu::model::Ty::Real
        })
        .map(|(i, v)| (i as u32, v.name.as_str()))
        .collect();
    let cmd_vr: Vec<u32> = outputs
        .iter()
        .filter(|(_, n)| is_cmd(n))
        .map(|(i, _)| *i)
        .collect();
    let all_vr: Vec<u32> = outputs.iter().map(|(i, _)| *i).collect();
    (cmd_vr, all_vr)
}

/// `fmi2Instantiate` (Co-Simulation, quiet logger) of the FMU with `guid` and the
/// resources at `uri`, through initialisation mode; returns the component and the
/// callbacks it keeps a pointer to.
fn instantiate(guid: &str, uri: &str) -> (fmi2::Fmi2Component, Box<fmi2::Fmi2CallbackFunctions>) {
    // SAFETY (all FMI calls below): FMI 2.0 calling conventions; the logger is
    // called with the variadic signature, whose extra arguments a non-variadic
    // x86-64/aarch64 SysV callee ignores.
    let logger: fmi2::Fmi2CallbackLogger = unsafe {
        std::mem::transmute::<
            unsafe extern "C" fn(*mut c_void, *const c_char, u32, *const c_char, *const c_char),
            fmi2::Fmi2CallbackLogger,
        >(quiet_logger)
    };
    let cb = Box::new(fmi2::Fmi2CallbackFunctions {
        logger,
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: std::ptr::null_mut(),
    });
    let iname = CString::new("bench").expect("name");
    let cguid = CString::new(guid).expect("guid");
    let curi = CString::new(uri).expect("uri");
    let comp = unsafe {
        fmi2::fmi2Instantiate(
            iname.as_ptr(),
            1, // fmi2CoSimulation
            cguid.as_ptr(),
            curi.as_ptr(),
            &*cb,
            0,
            0,
        )
    };
    assert!(!comp.is_null(), "fmi2Instantiate failed");
    unsafe {
        assert_eq!(
            fmi2::fmi2SetupExperiment(comp, 0, 0.0, 0.0, 0, 0.0),
            fmi2::OK
        );
        assert_eq!(fmi2::fmi2EnterInitializationMode(comp), fmi2::OK);
        assert_eq!(fmi2::fmi2ExitInitializationMode(comp), fmi2::OK);
    }
    (comp, cb)
}

impl FmuStep {
    /// Instantiates the controller model of the fleet `text` from a resources
    /// directory written under `target/bench-fmu/<name>`, and initialises it.
    pub fn new(name: &str, text: &str, states: &[RobotState<f64>]) -> Self {
        let fleet = comanip_fleet::parse(text).expect("fleet");
        let (model, guid) =
            comanip_fmu::build(comanip_fmu::Kind::Controller, &fleet, text).expect("model");
        let dir = root().join("target/bench-fmu").join(name);
        std::fs::create_dir_all(dir.join("resources")).expect("dir");
        std::fs::write(dir.join("resources/fleet.toml"), text).expect("write fleet");
        let uri = format!("file://{}", dir.join("resources").display());
        let table = model.table();
        let (in_vr, in_val) = state_inputs(table, &fleet, states);
        let (cmd_vr, all_vr) = outputs(table);
        let (comp, cb) = instantiate(&guid, &uri);
        let n_out = all_vr.len();
        FmuStep {
            comp,
            _dir: dir,
            _cb: cb,
            in_vr,
            in_val,
            cmd_vr,
            all_vr,
            out: vec![0.0; n_out],
            t: 0.0,
        }
    }

    /// One communication period as an FMI master runs it: set the state inputs,
    /// read the command outputs (the controller step runs here: direct
    /// feedthrough, computed lazily), then `fmi2DoStep` to the next point.
    /// With `all`, read every output (ζ, ζ_d, ζ̃, V, end-effectors) instead.
    #[inline]
    pub fn period(&mut self, h: f64, all: bool) -> u32 {
        let vr = if all { &self.all_vr } else { &self.cmd_vr };
        unsafe {
            let s1 = fmi2::fmi2SetReal(
                self.comp,
                self.in_vr.as_ptr(),
                self.in_vr.len(),
                self.in_val.as_ptr(),
            );
            let s2 = fmi2::fmi2GetReal(self.comp, vr.as_ptr(), vr.len(), self.out.as_mut_ptr());
            let s3 = fmi2::fmi2DoStep(self.comp, self.t, h, 1);
            self.t += h;
            s1 | s2 | s3
        }
    }
}

impl FmuStep {
    /// `fmi2SetReal` of the state inputs alone.
    #[inline]
    pub fn set_inputs(&mut self) -> u32 {
        unsafe {
            fmi2::fmi2SetReal(
                self.comp,
                self.in_vr.as_ptr(),
                self.in_vr.len(),
                self.in_val.as_ptr(),
            )
        }
    }
    /// `fmi2GetReal` of the command outputs alone (after a first call at the same
    /// point, the controller step is cached: this is the pure access cost).
    #[inline]
    pub fn get_commands(&mut self) -> u32 {
        unsafe {
            fmi2::fmi2GetReal(
                self.comp,
                self.cmd_vr.as_ptr(),
                self.cmd_vr.len(),
                self.out.as_mut_ptr(),
            )
        }
    }
    /// `fmi2DoStep` alone.
    #[inline]
    pub fn do_step(&mut self, h: f64) -> u32 {
        let s = unsafe { fmi2::fmi2DoStep(self.comp, self.t, h, 1) };
        self.t += h;
        s
    }
}

impl Drop for FmuStep {
    fn drop(&mut self) {
        unsafe {
            fmi2::fmi2Terminate(self.comp);
            fmi2::fmi2FreeInstance(self.comp);
        }
    }
}

/// The bare native closed loop (controller + RK4 plant, no recording) over `n`
/// periods of `dt`; returns the final time.
pub fn native_loop<T: Real>(ctl: &mut Controller<T>, plant: &mut Plant<T>, n: usize, dt: T) -> T {
    let mut out = Output::zero();
    let nr = ctl.config().n_robots;
    let mut t = T::ZERO;
    for _ in 0..n {
        if ctl.step(t, plant.states(), None, &mut out).is_err() {
            break;
        }
        let cmds = out.commands;
        if plant.step(&cmds[..nr], dt).is_err() {
            break;
        }
        t += dt;
    }
    t
}
