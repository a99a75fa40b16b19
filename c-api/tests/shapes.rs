//! A library built with some robot shapes only (DESIGN §11.7), here the unicycle or
//! car-like one-arm solve: `cargo test -p comanip-capi --no-default-features
//! --features std,shape-3x6 --test shapes`, which `cargo xtask test capi` runs. It
//! refuses a fleet or a robot of another shape with `COMANIP_SHAPE_NOT_BUILT`, and for
//! a fleet of its shape it steps as the Rust controller with every shape, bit for bit.
//! Built with other features, this file has no test.
#![cfg(all(feature = "shape-3x6", not(feature = "shape-3x7")))]
#![allow(clippy::unwrap_used, clippy::indexing_slicing)]
mod common;
use comanip_capi::*;
use comanip_core::{Controller, Output, Plant, Platform, RobotCommand};
use common::{config, measurements};
use std::ffi::CStr;
use std::mem::MaybeUninit;

use comanip_status as S;

fn init(ctl: &mut [u64], f: &comanip_fleet_t) -> S {
    unsafe { comanip_init(ctl.as_mut_ptr().cast(), size_of_val(ctl), f) }
}

#[test]
fn a_fleet_with_a_robot_of_another_shape_is_refused() {
    let cfg = config("paper-4");
    assert_eq!(cfg.robots[2].platform, Platform::Omnidirectional);
    let mut ctl = vec![0u64; COMANIP_CONTROLLER_WORDS];
    assert_eq!(
        init(&mut ctl, &from_config(&cfg)),
        S::COMANIP_SHAPE_NOT_BUILT
    );
    let text = unsafe { CStr::from_ptr(comanip_status_str(S::COMANIP_SHAPE_NOT_BUILT as i32)) };
    assert_eq!(
        text.to_str().unwrap(),
        "a robot's shape (platform, arm count) is not one this library was built with"
    );
    // the robot API: the omnidirectional robot refused, the unicycle taken
    let fleet = from_config(&cfg);
    let mut c = vec![0u64; COMANIP_ROBOT_CONTROLLER_WORDS];
    let p = c.as_mut_ptr().cast::<comanip_robot_controller_t>();
    let size = size_of::<comanip_robot_controller_t>();
    for (robot, want) in [(2, S::COMANIP_SHAPE_NOT_BUILT), (0, S::COMANIP_OK)] {
        let mut setup = MaybeUninit::<comanip_robot_setup_t>::uninit();
        let s = unsafe { comanip_robot_setup_from_fleet(setup.as_mut_ptr(), &fleet, robot) };
        assert_eq!(s, S::COMANIP_OK);
        assert_eq!(
            unsafe { comanip_robot_init(p, size, setup.as_ptr()) },
            want,
            "robot {robot}"
        );
    }
}

/// paper-4 with its omnidirectional robots made unicycle and car-like: the C API's
/// commands over a closed loop equal those of `Controller` (every shape), bit for bit.
#[test]
fn a_fleet_of_its_shape_steps_as_the_full_controller() {
    let mut cfg = config("paper-4");
    cfg.robots[2].platform = Platform::Unicycle;
    cfg.robots[3].platform = Platform::CarLike;
    (cfg.robots[3].wheelbase, cfg.robots[3].max_steer) = (0.5, 0.6);
    let n = cfg.n_robots;
    let mut ctl = vec![0u64; COMANIP_CONTROLLER_WORDS];
    let p = ctl.as_mut_ptr().cast::<comanip_controller_t>();
    assert_eq!(init(&mut ctl, &from_config(&cfg)), S::COMANIP_OK);
    let mut rust = Controller::new(cfg).unwrap();
    let mut out = Output::zero();
    let mut plant = Plant::new(cfg, 1).unwrap();
    let mut cmd = vec![comanip_command::from(RobotCommand::<f64>::zero()); n];
    let dt = cfg.simulation.step;
    for k in 0..300 {
        let t = k as f64 * dt;
        let m = measurements(&plant, t);
        let s = unsafe { comanip_step(p, t, m.as_ptr(), n, cmd.as_mut_ptr(), n) };
        assert_eq!(s, S::COMANIP_OK, "step {k}");
        rust.step(t, plant.states(), None, &mut out).unwrap();
        let cmds: Vec<RobotCommand<f64>> = cmd.iter().map(|c| RobotCommand::from(*c)).collect();
        assert_eq!(cmds[..], out.commands[..n], "step {k}");
        plant.step(&cmds, dt).unwrap();
    }
    assert_ne!(out.commands[3], RobotCommand::zero());
}
