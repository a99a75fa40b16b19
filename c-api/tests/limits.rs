//! Limits through the C API (DESIGN §4.5.5, §11): the fleet's limits are fields of
//! the C structs, refused ones give `COMANIP_BAD_LIMITS`, each robot's flags come from
//! `comanip_get_robot_flags` (their union is `comanip_get_flags`), and after
//! `comanip_rearm` the first command is limited from rest again.
#![allow(clippy::unwrap_used, clippy::indexing_slicing)]
mod common;
use comanip_capi::*;
use comanip_core::{FleetConfig, Plant, RobotCommand};
use common::{config, measurements};

fn limits_fleet() -> FleetConfig<f64> {
    config("limits")
}

fn init(ctl: &mut [u64], f: &comanip_fleet_t) -> comanip_status {
    unsafe { comanip_init(ctl.as_mut_ptr().cast(), size_of_val(ctl), f) }
}

#[test]
fn limits_are_fields_and_bad_ones_are_refused() {
    let cfg = limits_fleet();
    let f = from_config(&cfg);
    assert_eq!(f.robots[0].max_accel, cfg.robots[0].max_accel);
    assert_eq!(f.robots[1].max_steer_rate, 0.8);
    assert_eq!(f.robots[2].arms[0].q_max, cfg.robots[2].arms[0].q_max);
    let mut ctl = vec![0u64; COMANIP_CONTROLLER_WORDS];
    assert_eq!(init(&mut ctl, &f), comanip_status::COMANIP_OK);
    let bad: [&dyn Fn(&mut comanip_fleet_t); 5] = [
        &|f| f.robots[0].arms[0].q_min[2] = -0.5, // above q_max[2] = -0.8
        &|f| f.robots[0].arms[0].q_max[1] = 0.55, // initial q2 = 0.6 outside
        &|f| f.robots[1].max_accel = -1.0,
        &|f| f.robots[2].arms[0].ddq_max[0] = f64::NAN,
        &|f| f.robots[0].max_speed = 0.0,
    ];
    for (k, change) in bad.iter().enumerate() {
        let mut g = f;
        change(&mut g);
        assert_eq!(
            init(&mut ctl, &g),
            comanip_status::COMANIP_BAD_LIMITS,
            "case {k}"
        );
    }
}

#[test]
fn robot_flags_and_rearm_from_rest() {
    let cfg = limits_fleet();
    let f = from_config(&cfg);
    let mut ctl = vec![0u64; COMANIP_CONTROLLER_WORDS];
    let p = ctl.as_mut_ptr().cast::<comanip_controller_t>();
    assert_eq!(init(&mut ctl, &f), comanip_status::COMANIP_OK);
    let mut flags = [0u32; 3];
    assert_eq!(
        unsafe { comanip_get_robot_flags(p, flags.as_mut_ptr(), 3) },
        comanip_status::COMANIP_NO_DATA
    );
    let mut plant = Plant::new(cfg, 1).unwrap();
    let mut cmd = [comanip_command::from(RobotCommand::<f64>::zero()); 3];
    let dt = cfg.simulation.step;
    let mut seen = 0;
    for k in 0..300 {
        let t = k as f64 * dt;
        if k == 200 {
            assert_eq!(unsafe { comanip_rearm(p) }, comanip_status::COMANIP_OK);
        }
        let m = measurements(&plant, t);
        assert_eq!(
            unsafe { comanip_step(p, t, m.as_ptr(), 3, cmd.as_mut_ptr(), 3) },
            comanip_status::COMANIP_OK
        );
        if k == 0 || k == 200 {
            // from rest: |u| ≤ max_accel · dt
            for (i, c) in cmd.iter().enumerate() {
                assert!(
                    c.u.abs() <= cfg.robots[i].max_accel * dt + 1e-12,
                    "k {k} robot {i}"
                );
            }
        }
        assert_eq!(
            unsafe { comanip_get_robot_flags(p, flags.as_mut_ptr(), 3) },
            comanip_status::COMANIP_OK
        );
        let mut all = 0u32;
        assert_eq!(
            unsafe { comanip_get_flags(p, &mut all) },
            comanip_status::COMANIP_OK
        );
        assert_eq!(
            all & !COMANIP_FLAG_NEAR_SINGULAR,
            flags.iter().fold(0, |a, b| a | b)
        );
        seen |= all;
        let cmds: Vec<RobotCommand<f64>> = cmd.iter().map(|c| RobotCommand::from(*c)).collect();
        plant.step(&cmds, dt).unwrap();
    }
    assert!(seen & COMANIP_FLAG_ACCEL_LIMITED != 0 && seen & COMANIP_FLAG_LIMITED != 0);
    // A short buffer is filled as far as it goes and reported.
    let mut one = [0u32; 1];
    assert_eq!(
        unsafe { comanip_get_robot_flags(p, one.as_mut_ptr(), 1) },
        comanip_status::COMANIP_BUFFER_TOO_SMALL
    );
    assert_eq!(
        unsafe { comanip_get_robot_flags(p, std::ptr::null_mut(), 3) },
        comanip_status::COMANIP_NULL_POINTER
    );
}
