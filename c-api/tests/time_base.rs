//! The time base: a closed loop through the C API started at a long uptime t0
//! (with the trajectory started at t0) gives the commands of the same loop at
//! t0 = 0. With a period that is exact in binary (1/128 s) the time differences
//! are exact in `double`, so the float flavour's commands are bit-identical; at
//! 100 Hz they agree to float rounding of the period.

#![allow(clippy::unwrap_used, clippy::indexing_slicing)]
mod common;
use comanip_capi::*;
use comanip_core::{FleetConfig, Plant, RobotCommand};
use common::{config as fleet, measurements};

/// The float flavour's commands of a `steps`-period closed loop (Euler plant)
/// started at uptime `t0` with period `h`, the trajectory started at `t0`.
fn float_loop(cfg: &FleetConfig<f64>, t0: f64, h: f64, steps: usize) -> Vec<RobotCommand<f32>> {
    let mut cfg_f: FleetConfig<f32> = cfg.cast();
    cfg_f.simulation.step = h as f32;
    let desc = from_config(&cfg_f);
    let mut storage = vec![0u64; COMANIP_CONTROLLER_F_WORDS];
    let ctl = storage.as_mut_ptr().cast::<comanip_controller_f_t>();
    // SAFETY (test): storage is COMANIP_CONTROLLER_F_WORDS aligned u64 words; the
    // other pointers come from live vectors of the declared lengths.
    unsafe {
        let size = size_of::<comanip_controller_f_t>();
        assert_eq!(comanip_init_f(ctl, size, &desc), comanip_status::COMANIP_OK);
        assert_eq!(
            comanip_set_trajectory_start_f(ctl, t0),
            comanip_status::COMANIP_OK
        );
    }
    let mut plant = Plant::new(cfg_f, 1).unwrap();
    let n = cfg.n_robots;
    let mut all = Vec::new();
    for k in 0..steps {
        let t = t0 + k as f64 * h;
        let meas = measurements(&plant, t);
        let mut cmd = vec![comanip_command::from(RobotCommand::<f32>::zero()); n];
        // SAFETY (test): as above.
        let s = unsafe { comanip_step_f(ctl, t, meas.as_ptr(), n, cmd.as_mut_ptr(), n) };
        assert_eq!(s, comanip_status::COMANIP_OK, "t0 {t0} step {k}");
        let cmds: Vec<RobotCommand<f32>> = cmd.iter().map(|&c| c.into()).collect();
        plant.step(&cmds, h as f32).unwrap();
        all.extend(cmds);
    }
    all
}

/// Largest difference of two command sequences over every field.
fn max_diff(a: &[RobotCommand<f32>], b: &[RobotCommand<f32>]) -> f32 {
    let fields = |c: &RobotCommand<f32>| {
        let mut v = vec![c.u, c.u_lat, c.omega, c.delta];
        v.extend(c.dq.iter().flatten());
        v
    };
    a.iter()
        .zip(b)
        .flat_map(|(x, y)| fields(x).into_iter().zip(fields(y)))
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f32::max)
}

#[test]
fn float_flavour_at_1e7_s_uptime_gives_the_commands_of_uptime_0() {
    for name in ["paper-3", "limits"] {
        let cfg = fleet(name);
        // 20 s at 128 Hz: every time difference is exact, the commands are bit-identical.
        let h = 1.0 / 128.0;
        let a = float_loop(&cfg, 0.0, h, 2560);
        let b = float_loop(&cfg, 1e7, h, 2560);
        assert_eq!(a, b, "{name}: 128 Hz");
        // 20 s at 100 Hz: t0 + k h is rounded in double (1.9e-9 s at 1e7 s), the
        // period then differs from 0.01 s by a few float ulps at most.
        let h = 0.01;
        let a = float_loop(&cfg, 0.0, h, 2000);
        let b = float_loop(&cfg, 1e7, h, 2000);
        let scale = a.iter().map(|c| c.u.abs()).fold(0.0, f32::max);
        let d = max_diff(&a, &b);
        println!("{name}: 100 Hz, max |command difference| {d:e} (max |u| {scale})");
        assert!(
            d <= 1e-6 * scale.max(1.0),
            "{name}: 100 Hz differs by {d:e}"
        );
    }
}

#[test]
fn the_trajectory_holds_its_start_point_until_its_start_time() {
    let cfg = fleet("paper-3");
    let cfg_f: FleetConfig<f32> = cfg.cast();
    let desc = from_config(&cfg_f);
    let mut storage = vec![0u64; COMANIP_CONTROLLER_F_WORDS];
    let ctl = storage.as_mut_ptr().cast::<comanip_controller_f_t>();
    let plant = Plant::new(cfg_f, 1).unwrap();
    let n = cfg.n_robots;
    let m = |t: f64| measurements(&plant, t);
    let nz = 3 * cfg.n_ee();
    let zeta_d_at = |t: f64| -> Vec<f32> {
        let mut cmd = vec![comanip_command::from(RobotCommand::<f32>::zero()); n];
        let mut z = vec![0f32; nz];
        // SAFETY (test): live storage and vectors of the declared lengths.
        unsafe {
            let meas = m(t);
            let s = comanip_step_f(ctl, t, meas.as_ptr(), n, cmd.as_mut_ptr(), n);
            assert_eq!(s, comanip_status::COMANIP_OK);
            assert_eq!(
                comanip_get_zeta_d_f(ctl, z.as_mut_ptr(), nz),
                comanip_status::COMANIP_OK
            );
        }
        z
    };
    // SAFETY (test): as above.
    unsafe {
        let size = size_of::<comanip_controller_f_t>();
        assert_eq!(comanip_init_f(ctl, size, &desc), comanip_status::COMANIP_OK);
        let z0 = zeta_d_at(0.0);
        assert_eq!(
            comanip_set_trajectory_start_f(ctl, 100.0),
            comanip_status::COMANIP_OK
        );
        assert_eq!(zeta_d_at(50.0), z0, "before the start: the start point");
        assert_eq!(zeta_d_at(100.0), z0, "at the start");
        assert_ne!(zeta_d_at(105.0), z0, "moving after the start");
        assert_eq!(
            comanip_set_trajectory_start_f(ctl, f64::NAN),
            comanip_status::COMANIP_BAD_ARGUMENT
        );
        assert_eq!(
            comanip_set_trajectory_start_f(std::ptr::null_mut(), 0.0),
            comanip_status::COMANIP_NULL_POINTER
        );
    }
}
