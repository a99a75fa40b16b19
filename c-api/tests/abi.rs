//! The C entry points, called from Rust: the C description round-trips every
//! example fleet, and the C API's closed loop equals the core's bit for bit in
//! both flavours (the wrapper adds checks, and computes the trajectory time and
//! the period in `double` before handing them to the core as `T`).

#![allow(clippy::unwrap_used, clippy::indexing_slicing)]
mod common;
use comanip_capi::*;
use comanip_core::{Controller, FleetConfig, Output, Plant, Real, RobotCommand};
use common::measurements;
use std::mem::MaybeUninit;
use std::path::Path;

fn fleets() -> Vec<(String, FleetConfig<f64>)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/fleets");
    let mut v: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .map(|p| {
            let f = ::comanip_fleet::load(&p).unwrap();
            (f.name.clone(), f.config)
        })
        .collect();
    v.sort_by(|a, b| a.0.cmp(&b.0));
    assert!(v.iter().any(|(n, _)| n == "paper-3"));
    v
}

#[test]
fn defaults_match_the_core() {
    let mut f = MaybeUninit::<comanip_fleet_t>::uninit();
    assert_eq!(
        unsafe { comanip_fleet_defaults(f.as_mut_ptr()) },
        comanip_status::COMANIP_OK
    );
    let f = unsafe { f.assume_init() };
    assert_eq!(f, from_config(&FleetConfig::<f64>::empty()));
    assert_eq!(f.control.max_measurement_age, 0.1);
}

/// Every field of a command lands in the field of the same name and back.
#[test]
fn command_conversions_keep_every_field() {
    let core = RobotCommand {
        u: 1.0,
        u_lat: 2.0,
        omega: 3.0,
        delta: 4.0,
        dq: [[5.0, 6.0, 7.0, 8.0], [9.0, 10.0, 11.0, 12.0]],
    };
    let c = comanip_command::from(core);
    assert_eq!(
        (c.u, c.u_lat, c.omega, c.delta),
        (core.u, core.u_lat, core.omega, core.delta)
    );
    assert_eq!(c.dq, core.dq);
    assert_eq!(RobotCommand::from(c), core);
    assert_eq!(
        comanip_command::from(RobotCommand::<f32>::zero()),
        comanip_command {
            u: 0.0,
            u_lat: 0.0,
            omega: 0.0,
            delta: 0.0,
            dq: [[0.0; COMANIP_JOINTS]; COMANIP_MAX_ARMS],
        }
    );
}

type Init<T> = dyn Fn(*mut u64, &comanip_fleet<T>) -> comanip_status;
type Step<T> = dyn Fn(
    *mut u64,
    f64,
    *const comanip_measurement<T>,
    usize,
    *mut comanip_command<T>,
    usize,
) -> comanip_status;

/// Runs `steps` periods of a fleet through the C API and through the core directly.
fn same_loop<T: Real + std::fmt::Debug>(
    cfg: &FleetConfig<f64>,
    steps: usize,
    init: &Init<T>,
    step: &Step<T>,
) {
    let mut cfg_t: FleetConfig<T> = cfg.cast();
    cfg_t.control.max_measurement_age = T::of(f64::INFINITY);
    let desc = from_config(&cfg_t);
    assert_eq!(to_config(&desc), Ok(cfg_t));
    let mut storage = vec![0u64; COMANIP_CONTROLLER_WORDS];
    let ctl = storage.as_mut_ptr();
    assert_eq!(init(ctl, &desc), comanip_status::COMANIP_OK);
    let mut core = Controller::new(cfg_t).unwrap();
    let mut plant = Plant::new(cfg_t, 1).unwrap();
    let mut out = Output::zero();
    let n = cfg.n_robots;
    let dt = T::of(0.01);
    for k in 0..steps {
        let t = k as f64 * 0.01;
        let period = match k {
            0 => cfg_t.simulation.step,
            _ => T::of(t - (k - 1) as f64 * 0.01),
        };
        let meas = measurements(&plant, t);
        let mut cmd = vec![comanip_command::from(RobotCommand::zero()); n];
        let s = step(ctl, t, meas.as_ptr(), n, cmd.as_mut_ptr(), n);
        assert_eq!(s, comanip_status::COMANIP_OK, "step {k}");
        core.step_with_period(T::of(t), period, plant.states(), None, &mut out)
            .unwrap();
        let cmds: Vec<RobotCommand<T>> = cmd.iter().map(|&c| c.into()).collect();
        assert_eq!(&cmds[..], &out.commands[..n], "step {k}");
        plant.step(&cmds, dt).unwrap();
    }
}

#[test]
fn every_example_fleet_round_trips_and_steps_identically() {
    for (name, cfg) in fleets() {
        println!("{name}");
        // SAFETY (test): the storage is COMANIP_CONTROLLER_WORDS u64 words, which is
        // at least as large as either controller type; the other pointers come
        // from live vectors of the declared lengths.
        same_loop::<f64>(
            &cfg,
            300,
            &|c, f| unsafe { comanip_init(c.cast(), size_of::<comanip_controller_t>(), f) },
            &|c, t, m, nm, o, no| unsafe { comanip_step(c.cast(), t, m, nm, o, no) },
        );
        same_loop::<f32>(
            &cfg,
            300,
            &|c, f| unsafe { comanip_init_f(c.cast(), size_of::<comanip_controller_f_t>(), f) },
            &|c, t, m, nm, o, no| unsafe { comanip_step_f(c.cast(), t, m, nm, o, no) },
        );
    }
}
