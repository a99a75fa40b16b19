//! The robot-MCU entry points (DESIGN §12.7), called from Rust: fed with the Rust
//! coordinator's reference messages at equal rates, one robot controller per robot
//! gives the centralized controller's commands bit for bit (both flavours); every
//! malformed or refused message gets its own status while the step runs on; the
//! timeout stops the robot and a fresh reference resumes it; errors latch.
#![allow(clippy::unwrap_used, clippy::indexing_slicing)]
mod common;
use comanip_capi::*;
use comanip_core::formation::Points;
use comanip_core::robot::fleet_kinematics;
use comanip_core::wire::{crc32, decode_report, encode_reference};
use comanip_core::{
    Controller, Coordinator, FleetConfig, Output, Plant, Real, RobotCommand, RobotReference, MAX_EE,
};
use common::config;
use std::mem::size_of;

use comanip_status as S;

/// Storage for either flavour (the larger), 8-byte aligned.
#[repr(C)]
struct Storage([u64; COMANIP_ROBOT_CONTROLLER_WORDS]);

fn storage() -> Box<Storage> {
    Box::new(Storage([0; COMANIP_ROBOT_CONTROLLER_WORDS]))
}

/// The generic face of the two flavours.
trait Flavour: Real {
    unsafe fn setup(s: *mut comanip_robot_setup<Self>, f: *const comanip_fleet<Self>, i: u32) -> S;
    unsafe fn init(c: *mut Storage, size: usize, s: *const comanip_robot_setup<Self>) -> S;
    unsafe fn step(
        c: *mut Storage,
        t: Self,
        m: *const comanip_measurement<Self>,
        msg: *const u8,
        len: usize,
        cmd: *mut comanip_command<Self>,
    ) -> S;
    unsafe fn report(c: *const Storage, buf: *mut u8, len: usize) -> S;
    unsafe fn flags(c: *const Storage, f: *mut u32) -> S;
    const SIZE: usize;
}

impl Flavour for f64 {
    unsafe fn setup(s: *mut comanip_robot_setup_t, f: *const comanip_fleet_t, i: u32) -> S {
        unsafe { comanip_robot_setup_from_fleet(s, f, i) }
    }
    unsafe fn init(c: *mut Storage, size: usize, s: *const comanip_robot_setup_t) -> S {
        unsafe { comanip_robot_init(c.cast(), size, s) }
    }
    unsafe fn step(
        c: *mut Storage,
        t: f64,
        m: *const comanip_measurement_t,
        msg: *const u8,
        len: usize,
        cmd: *mut comanip_command_t,
    ) -> S {
        unsafe { comanip_robot_step(c.cast(), t, m, msg, len, cmd) }
    }
    unsafe fn report(c: *const Storage, buf: *mut u8, len: usize) -> S {
        unsafe { comanip_robot_report(c.cast(), buf, len) }
    }
    unsafe fn flags(c: *const Storage, f: *mut u32) -> S {
        unsafe { comanip_robot_get_flags(c.cast(), f) }
    }
    const SIZE: usize = size_of::<comanip_robot_controller_t>();
}

impl Flavour for f32 {
    unsafe fn setup(s: *mut comanip_robot_setup_f_t, f: *const comanip_fleet_f_t, i: u32) -> S {
        unsafe { comanip_robot_setup_from_fleet_f(s, f, i) }
    }
    unsafe fn init(c: *mut Storage, size: usize, s: *const comanip_robot_setup_f_t) -> S {
        unsafe { comanip_robot_init_f(c.cast(), size, s) }
    }
    unsafe fn step(
        c: *mut Storage,
        t: f32,
        m: *const comanip_measurement_f_t,
        msg: *const u8,
        len: usize,
        cmd: *mut comanip_command_f_t,
    ) -> S {
        unsafe { comanip_robot_step_f(c.cast(), f64::from(t), m, msg, len, cmd) }
    }
    unsafe fn report(c: *const Storage, buf: *mut u8, len: usize) -> S {
        unsafe { comanip_robot_report_f(c.cast(), buf, len) }
    }
    unsafe fn flags(c: *const Storage, f: *mut u32) -> S {
        unsafe { comanip_robot_get_flags_f(c.cast(), f) }
    }
    const SIZE: usize = size_of::<comanip_robot_controller_f_t>();
}

fn robot_controller<T: Flavour>(cfg: &FleetConfig<T>, i: usize) -> Box<Storage> {
    let fleet = from_config(cfg);
    let mut setup = std::mem::MaybeUninit::<comanip_robot_setup<T>>::uninit();
    assert_eq!(
        unsafe { T::setup(setup.as_mut_ptr(), &fleet, i as u32) },
        S::COMANIP_OK
    );
    let mut c = storage();
    assert_eq!(
        unsafe { T::init(&mut *c, T::SIZE, setup.as_ptr()) },
        S::COMANIP_OK
    );
    c
}

fn measurement<T: Real>(t: T, s: &comanip_core::RobotState<T>) -> comanip_measurement<T> {
    comanip_measurement {
        timestamp: t.to_f64(),
        pose: s.pose,
        q: s.q,
    }
}

fn ee_of<T: Real>(cfg: &FleetConfig<T>, plant: &Plant<T>) -> Points<T> {
    let mut kin = [None; MAX_EE];
    fleet_kinematics(cfg, plant.states(), &mut kin);
    let mut h = [[T::ZERO; 3]; MAX_EE];
    for (p, k) in h.iter_mut().zip(kin) {
        if let Some(k) = k {
            *p = k.h;
        }
    }
    h
}

/// The split through the C API against the centralized controller, `steps` steps.
fn split_equals_centralized<T: Flavour>(name: &str, cfg: FleetConfig<T>, steps: usize) {
    let mut central = Controller::new(cfg).unwrap();
    let co = Coordinator::new(cfg).unwrap();
    let mut robots: Vec<_> = (0..cfg.n_robots)
        .map(|i| robot_controller(&cfg, i))
        .collect();
    let mut plant = Plant::new(cfg, 1).unwrap();
    let (mut out, mut co_out) = (Output::zero(), Output::zero());
    let dt = cfg.simulation.step;
    let first_ee: Vec<usize> = (0..cfg.n_robots)
        .map(|i| cfg.robots()[..i].iter().map(|r| r.n_arms).sum())
        .collect();
    for k in 0..steps {
        let t = T::of(k as f64 * dt.to_f64());
        central.step(t, plant.states(), None, &mut out).unwrap();
        let h = ee_of(&cfg, &plant);
        let mut xdot = [[T::ZERO; 3]; MAX_EE];
        co.step(t, &h, None, &mut co_out, &mut xdot).unwrap();
        for (i, c) in robots.iter_mut().enumerate() {
            let r = co.reference(i, t, k as u32 + 1, &co_out, &xdot).unwrap();
            let msg = encode_reference(&r);
            let m = measurement(t, &plant.states()[i]);
            let mut cmd = comanip_command::from(RobotCommand::<T>::zero());
            let s = unsafe { T::step(&mut **c, t, &m, msg.as_ptr(), msg.len(), &mut cmd) };
            assert_eq!(s, S::COMANIP_OK, "{name} t = {t:?} robot {i}");
            assert_eq!(
                RobotCommand::from(cmd),
                out.commands[i],
                "{name} t = {t:?} robot {i}"
            );
            let mut flags = 0;
            assert_eq!(unsafe { T::flags(&**c, &mut flags) }, S::COMANIP_OK);
            assert_eq!(flags, u32::from(out.robot_status[i].0), "{name} flags");
            // The report: this robot's measured end-effectors at the measurement time.
            let mut buf = [0u8; COMANIP_REPORT_LEN];
            assert_eq!(
                unsafe { T::report(&**c, buf.as_mut_ptr(), buf.len()) },
                S::COMANIP_OK
            );
            let rep = decode_report::<T>(&buf).unwrap();
            let n_arms = cfg.robots()[i].n_arms;
            assert_eq!((rep.robot, rep.n_arms, rep.seq), (i, n_arms, k as u32 + 1));
            assert_eq!(rep.t, t);
            for a in 0..n_arms {
                assert_eq!(rep.h[a], h[first_ee[i] + a], "{name} report robot {i}");
            }
        }
        plant.step(&out.commands, dt).unwrap();
    }
}

#[test]
fn split_through_the_c_api_is_bit_identical_to_the_centralized_controller() {
    for name in ::comanip_fleet::REFERENCE_FLEETS {
        let cfg = config(name);
        split_equals_centralized::<f64>(name, cfg, 800);
        split_equals_centralized::<f32>(name, cfg.cast(), 800);
    }
}

fn reseal(b: &mut [u8; COMANIP_REFERENCE_LEN]) {
    let crc = crc32(&b[..COMANIP_REFERENCE_LEN - 4]);
    b[COMANIP_REFERENCE_LEN - 4..].copy_from_slice(&crc.to_le_bytes());
}

/// One robot of paper-2 with a reference that holds its end-effector still.
struct Rig {
    c: Box<Storage>,
    m: comanip_measurement_t,
    r: RobotReference<f64>,
}

impl Rig {
    fn new() -> Rig {
        let cfg = config("paper-2");
        let c = robot_controller(&cfg, 1);
        let plant = Plant::new(cfg, 1).unwrap();
        let h = ee_of(&cfg, &plant);
        let mut r = RobotReference::empty(1, 1);
        r.seq = 10;
        r.h_d[0] = h[1];
        r.h_d[0][0] += 0.1;
        r.hdot_ref[0] = [0.05, 0.0, 0.0];
        let m = measurement(0.0, &plant.states()[1]);
        Rig { c, m, r }
    }
    fn step(&mut self, t: f64, msg: Option<&[u8]>) -> (S, comanip_command_t) {
        let mut cmd = comanip_command::from(RobotCommand::<f64>::zero());
        cmd.u = f64::NAN;
        self.m.timestamp = t;
        let (p, n) = msg.map_or((std::ptr::null(), 0), |b| (b.as_ptr(), b.len()));
        let s = unsafe {
            comanip_robot_step(
                (&mut *self.c as *mut Storage).cast(),
                t,
                &self.m,
                p,
                n,
                &mut cmd,
            )
        };
        (s, cmd)
    }
    fn flags(&self) -> u32 {
        let mut f = 0;
        unsafe { comanip_robot_get_flags((&*self.c as *const Storage).cast(), &mut f) };
        f
    }
}

#[test]
fn refused_messages_get_their_status_and_the_step_runs_on() {
    let mut rig = Rig::new();
    let good = encode_reference(&rig.r);
    // Before any reference: at rest, flagged.
    let (s, cmd) = rig.step(0.0, None);
    assert_eq!((s, cmd.u), (S::COMANIP_OK, 0.0));
    assert_eq!(rig.flags() & COMANIP_FLAG_REFERENCE_STALE, 64);
    let (s, cmd) = rig.step(0.01, Some(&good));
    assert_eq!(s, S::COMANIP_OK);
    assert!(cmd.u != 0.0 && cmd.u.is_finite());
    assert_eq!(rig.flags() & COMANIP_FLAG_REFERENCE_STALE, 0);
    // A twin controller that only ever sees the good message: the refused ones
    // must leave the commands exactly as without them.
    let mut twin = Rig::new();
    twin.step(0.0, None);
    twin.step(0.01, Some(&good));

    let newer = |f: &dyn Fn(&mut RobotReference<f64>)| {
        let mut r = rig.r;
        r.seq += 1;
        r.t = 0.005;
        f(&mut r);
        encode_reference(&r)
    };
    let mut cases: Vec<(Vec<u8>, S)> = vec![
        (good[..100].to_vec(), S::COMANIP_BAD_MESSAGE_LENGTH),
        ([&good[..], &[0u8]].concat(), S::COMANIP_BAD_MESSAGE_LENGTH),
        (newer(&|r| r.robot = 0).to_vec(), S::COMANIP_WRONG_ROBOT),
        (newer(&|r| r.n_arms = 2).to_vec(), S::COMANIP_WRONG_ROBOT),
        (newer(&|r| r.seq = 9).to_vec(), S::COMANIP_STALE_REFERENCE),
        (newer(&|r| r.seq = 10).to_vec(), S::COMANIP_STALE_REFERENCE),
        (newer(&|r| r.t = -1.0).to_vec(), S::COMANIP_STALE_REFERENCE),
    ];
    let edit = |at: usize, v: u8| {
        let mut b = newer(&|_| ());
        b[at] = v;
        b
    };
    let mut flipped = newer(&|_| ());
    flipped[30] ^= 4;
    cases.push((flipped.to_vec(), S::COMANIP_BAD_CHECKSUM));
    for (at, v, want) in [
        (0usize, b'X', S::COMANIP_BAD_MAGIC),
        (2, 2, S::COMANIP_BAD_VERSION),
        (3, 1, S::COMANIP_BAD_MESSAGE_KIND),
        (6, 1, S::COMANIP_BAD_MESSAGE_LAYOUT),
    ] {
        let mut b = edit(at, v);
        reseal(&mut b);
        cases.push((b.to_vec(), want));
    }
    let mut nan = newer(&|_| ());
    nan[20..28].copy_from_slice(&f64::NAN.to_le_bytes());
    reseal(&mut nan);
    cases.push((nan.to_vec(), S::COMANIP_MESSAGE_NON_FINITE));
    for (k, (msg, want)) in cases.iter().enumerate() {
        let t = 0.02 + 0.01 * k as f64;
        let (s, cmd) = rig.step(t, Some(msg));
        assert_eq!(s, *want, "case {k}");
        let (_, twin_cmd) = twin.step(t, None);
        assert_eq!(cmd, twin_cmd, "case {k}: the step ran on the old reference");
        let halt = unsafe { comanip_robot_halt_reason((&*rig.c as *const Storage).cast()) };
        assert_eq!(halt, S::COMANIP_OK, "case {k}: not latched");
    }
    // The same message again is ignored (a firmware may re-pass its buffer).
    let (s, _) = rig.step(0.5, Some(&good));
    assert_eq!(s, S::COMANIP_OK);
}

#[test]
fn timeout_stops_the_robot_and_a_fresh_reference_resumes() {
    let mut rig = Rig::new();
    let (s, _) = rig.step(0.0, Some(&encode_reference(&rig.r)));
    assert_eq!(s, S::COMANIP_OK);
    // Silence: the reference is 0.25 s old at t = 0.25 (still used), stale after.
    let mut t = 0.0;
    let mut last = 0.0;
    for k in 1..60 {
        t = f64::from(k) * 0.01;
        let (s, cmd) = rig.step(t, None);
        assert_eq!(s, S::COMANIP_OK);
        let stale = rig.flags() & COMANIP_FLAG_REFERENCE_STALE != 0;
        // reference_timeout 0.25 s, reference time 0
        assert_eq!(stale, t - rig.r.t > 0.25, "t = {t}");
        if stale {
            // paper-2 has no acceleration limits: stopped at once.
            assert_eq!(cmd, comanip_command::from(RobotCommand::<f64>::zero()));
        } else {
            last = cmd.u;
        }
    }
    assert!(last != 0.0);
    let mut r = rig.r;
    r.seq += 1;
    r.t = t;
    let (s, cmd) = rig.step(t + 0.01, Some(&encode_reference(&r)));
    assert_eq!(s, S::COMANIP_OK);
    assert_eq!(rig.flags() & COMANIP_FLAG_REFERENCE_STALE, 0);
    assert!(cmd.u != 0.0);
}

#[test]
fn errors_latch_until_rearm() {
    let mut rig = Rig::new();
    let good = encode_reference(&rig.r);
    assert_eq!(rig.step(1.0, Some(&good)).0, S::COMANIP_OK);
    assert_eq!(rig.step(0.5, None).0, S::COMANIP_TIME_BACKWARDS);
    let (s, cmd) = rig.step(2.0, None);
    assert_eq!(s, S::COMANIP_HALTED);
    assert_eq!(cmd, comanip_command::from(RobotCommand::<f64>::zero()));
    let c = (&mut *rig.c as *mut Storage).cast::<comanip_robot_controller_t>();
    assert_eq!(
        unsafe { comanip_robot_halt_reason(c) },
        S::COMANIP_TIME_BACKWARDS
    );
    let mut buf = [0u8; COMANIP_REPORT_LEN];
    assert_eq!(
        unsafe { comanip_robot_report(c, buf.as_mut_ptr(), buf.len()) },
        S::COMANIP_NO_DATA
    );
    assert_eq!(unsafe { comanip_robot_rearm(c) }, S::COMANIP_OK);
    // After the rearm: no reference, so at rest; a restarted clock is accepted.
    let (s, cmd) = rig.step(0.0, None);
    assert_eq!((s, cmd.u), (S::COMANIP_OK, 0.0));
    assert_eq!(rig.flags() & COMANIP_FLAG_REFERENCE_STALE, 64);
    // Watchdog, NaN, NULL pointer with a length.
    rig.m.pose[0] = f64::NAN;
    assert_eq!(rig.step(0.1, None).0, S::COMANIP_NON_FINITE);
    unsafe { comanip_robot_rearm(c) };
    rig.m.pose[0] = 0.0;
    let mut cmd = comanip_command::from(RobotCommand::<f64>::zero());
    let mut m = rig.m;
    m.timestamp = 0.0;
    assert_eq!(
        unsafe { comanip_robot_step(c, 0.2, &m, std::ptr::null(), 0, &mut cmd) },
        S::COMANIP_STALE_MEASUREMENT
    );
    unsafe { comanip_robot_rearm(c) };
    m.timestamp = 0.3;
    assert_eq!(
        unsafe { comanip_robot_step(c, 0.2, &m, std::ptr::null(), 0, &mut cmd) },
        S::COMANIP_TIMESTAMP_AHEAD
    );
    unsafe { comanip_robot_rearm(c) };
    assert_eq!(
        unsafe { comanip_robot_step(c, 0.3, &m, std::ptr::null(), 5, &mut cmd) },
        S::COMANIP_NULL_POINTER
    );
}

#[test]
fn init_checks_storage_index_and_the_robot_only() {
    let mut cfg = config("paper-2");
    let fleet = from_config(&cfg);
    let mut setup = std::mem::MaybeUninit::<comanip_robot_setup_t>::uninit();
    assert_eq!(
        unsafe { comanip_robot_setup_from_fleet(setup.as_mut_ptr(), &fleet, 2) },
        S::COMANIP_NO_SUCH_ROBOT
    );
    unsafe { comanip_robot_setup_from_fleet(setup.as_mut_ptr(), &fleet, 1) };
    let mut setup = unsafe { setup.assume_init() };
    let mut c = storage();
    let p = (&mut *c as *mut Storage).cast::<comanip_robot_controller_t>();
    let size = size_of::<comanip_robot_controller_t>();
    // Misaligned and short storage: refused, untouched.
    assert_eq!(
        unsafe { comanip_robot_init(p, size - 1, &setup) },
        S::COMANIP_BAD_STORAGE
    );
    let raw = (&mut *c as *mut Storage).cast::<u8>();
    assert_eq!(
        unsafe { comanip_robot_init(raw.add(4).cast(), size - 8, &setup) },
        S::COMANIP_BAD_STORAGE
    );
    assert_eq!(
        unsafe { comanip_robot_init(p, 16, &setup) },
        S::COMANIP_BAD_STORAGE
    );
    assert!(c.0.iter().all(|&w| w == 0));
    setup.robot_index = COMANIP_MAX_ROBOTS as u32;
    assert_eq!(
        unsafe { comanip_robot_init(p, size, &setup) },
        S::COMANIP_NO_SUCH_ROBOT
    );
    assert_eq!(
        unsafe { comanip_robot_rearm(p) },
        S::COMANIP_NOT_INITIALIZED
    );
    setup.robot_index = 1;
    setup.robot.n_arms = 3;
    assert_eq!(
        unsafe { comanip_robot_init(p, size, &setup) },
        S::COMANIP_BAD_ARM_COUNT
    );
    setup.robot.n_arms = 1;
    setup.control.reference_timeout = -1.0;
    assert_eq!(
        unsafe { comanip_robot_init(p, size, &setup) },
        S::COMANIP_BAD_ROBUST
    );
    // Another robot's bad value and the formation gains are not this robot's concern.
    cfg.robots[0].height = -1.0;
    cfg.gains.k1[0] = -1.0;
    let fleet = from_config(&cfg);
    let mut s2 = std::mem::MaybeUninit::<comanip_robot_setup_t>::uninit();
    unsafe { comanip_robot_setup_from_fleet(s2.as_mut_ptr(), &fleet, 1) };
    assert_eq!(
        unsafe { comanip_robot_init(p, size, s2.as_ptr()) },
        S::COMANIP_OK
    );
    unsafe { comanip_robot_setup_from_fleet(s2.as_mut_ptr(), &fleet, 0) };
    assert_eq!(
        unsafe { comanip_robot_init(p, size, s2.as_ptr()) },
        S::COMANIP_BAD_HEIGHT
    );
    // The defaults are the fleet defaults' sections.
    let mut d = std::mem::MaybeUninit::<comanip_robot_setup_t>::uninit();
    assert_eq!(
        unsafe { comanip_robot_setup_defaults(d.as_mut_ptr()) },
        S::COMANIP_OK
    );
    let d = unsafe { d.assume_init() };
    let f0 = from_config(&FleetConfig::<f64>::empty());
    assert_eq!(
        (d.control, d.gains, d.simulation),
        (f0.control, f0.gains, f0.simulation)
    );
}

#[test]
fn a_measurement_older_than_the_previous_one_is_refused() {
    let mut rig = Rig::new();
    let c = (&mut *rig.c as *mut Storage).cast::<comanip_robot_controller_t>();
    let mut cmd = comanip_command::from(RobotCommand::<f64>::zero());
    let mut step = |m: &comanip_measurement_t, t: f64| unsafe {
        comanip_robot_step(c, t, m, std::ptr::null(), 0, &mut cmd)
    };
    let mut m = rig.m;
    m.timestamp = 1.0;
    assert_eq!(step(&m, 1.0), S::COMANIP_OK);
    // the same measurement again (no new sample yet) is fine
    assert_eq!(step(&m, 1.01), S::COMANIP_OK);
    m.timestamp = 1.0 - 1e-9;
    assert_eq!(step(&m, 1.02), S::COMANIP_OLDER_MEASUREMENT);
    assert_eq!(
        unsafe { comanip_robot_halt_reason(c) },
        S::COMANIP_OLDER_MEASUREMENT
    );
    assert_eq!(step(&m, 1.03), S::COMANIP_HALTED);
    // after a rearm there is no previous measurement to compare with
    assert_eq!(unsafe { comanip_robot_rearm(c) }, S::COMANIP_OK);
    assert_eq!(step(&m, 1.03), S::COMANIP_OK);
    rig.m = m;
}
