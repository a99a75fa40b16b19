//! Limits (DESIGN §4.5.5) in the native closed loop: at every step, on the plant's
//! state and on the commands, no joint range, velocity, acceleration or steering-rate
//! limit is exceeded (tolerance: rounding), for every reference fleet and for a fleet
//! whose limits make the task infeasible; where the task is feasible the formation
//! still converges, where it is not the error stays bounded and recovers.
#![allow(
    clippy::unwrap_used,
    clippy::indexing_slicing,
    clippy::panic,
    clippy::needless_range_loop
)]

use comanip_core::{
    Controller, FleetConfig, Output, Plant, Platform, RobotCommand, Status, JOINTS,
};
use comanip_fleet::{load, reference_fleet_path, Fleet};
use std::path::Path;

fn fleet(name: &str) -> Fleet {
    load(&reference_fleet_path(
        Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/..")),
        name,
    ))
    .unwrap()
}

/// `x` within `[lo, hi]` up to rounding.
fn within(x: f64, lo: f64, hi: f64) -> bool {
    let tol = 1e-9 * (1.0 + x.abs());
    x >= lo - tol && x <= hi + tol
}

/// A limit that is set (finite) or else the fleet-wide one: independent of the core's code.
fn or(robot: f64, fleet: f64) -> f64 {
    if robot.is_finite() {
        robot
    } else {
        fleet
    }
}

/// Checks one step: the commands `c` (after `prev`, `dt` s earlier) of robot `i` and
/// its state's joints. Returns the first violation.
fn check(
    cfg: &FleetConfig<f64>,
    i: usize,
    q: &[[f64; 4]; 2],
    c: &RobotCommand<f64>,
    prev: &RobotCommand<f64>,
    dt: f64,
) -> Result<(), String> {
    let r = &cfg.robots[i];
    let k = &cfg.control;
    let speed = or(r.max_speed, k.max_speed);
    let yaw = or(r.max_yaw_rate, k.max_yaw_rate);
    let fail = |what: &str, x: f64| Err(format!("robot {}: {what} = {x}", i + 1));
    for (name, x, p, lim, acc) in [
        ("u", c.u, prev.u, speed, r.max_accel),
        ("u_lat", c.u_lat, prev.u_lat, speed, r.max_accel),
    ] {
        if !within(x, -lim, lim) || !within(x - p, -acc * dt, acc * dt) {
            return fail(name, x);
        }
    }
    if r.platform == Platform::CarLike {
        let rate = r.max_steer_rate * dt;
        if !within(c.delta, -r.max_steer, r.max_steer) || !within(c.delta - prev.delta, -rate, rate)
        {
            return fail("delta", c.delta);
        }
    } else if !within(c.omega, -yaw, yaw)
        || !within(
            c.omega - prev.omega,
            -r.max_yaw_accel * dt,
            r.max_yaw_accel * dt,
        )
    {
        return fail("omega", c.omega);
    }
    for (a, arm) in r.arms().iter().enumerate() {
        for j in 0..JOINTS {
            let (x, p) = (c.dq[a][j], prev.dq[a][j]);
            let lim = or(arm.dq_max[j], k.max_joint_rate);
            let acc = arm.ddq_max[j] * dt;
            if !within(x, -lim, lim) || !within(x - p, -acc, acc) {
                return fail(
                    &format!("arm {} dq[{}] (prev {p}, q {})", a + 1, j + 1, q[a][j]),
                    x,
                );
            }
            if !within(q[a][j], arm.q_min[j], arm.q_max[j]) {
                return fail(
                    &format!(
                        "arm {} q[{}] (range {}..{})",
                        a + 1,
                        j + 1,
                        arm.q_min[j],
                        arm.q_max[j]
                    ),
                    q[a][j],
                );
            }
        }
    }
    Ok(())
}

/// What a checked run saw: worst formation error (lengths, m) after `settle` s, the
/// final one, the flags seen.
struct Run {
    worst_after: f64,
    last: f64,
    flags: u8,
}

/// The native loop for `secs` s, checking every step; `retune(t, cfg)` may change the
/// tunable parameters along the way.
fn run(f: &Fleet, secs: f64, settle: f64, retune: impl Fn(f64) -> Option<FleetConfig<f64>>) -> Run {
    let cfg = f.config;
    let mut ctl = Controller::new(cfg).unwrap();
    let mut plant = Plant::new(cfg, 1).unwrap();
    let dt = f.step();
    let mut out = Output::zero();
    let mut prev = [RobotCommand::zero(); comanip_core::MAX_ROBOTS];
    let mut r = Run {
        worst_after: 0.0,
        last: 0.0,
        flags: 0,
    };
    let n = (secs / dt).round() as usize;
    for k in 0..=n {
        let t = k as f64 * dt;
        if let Some(c) = retune(t) {
            ctl.retune(&c).unwrap();
        }
        ctl.step(t, plant.states(), None, &mut out).unwrap();
        let cfg_now = *ctl.config();
        for (i, s) in plant.states().iter().enumerate() {
            if let Err(e) = check(&cfg_now, i, &s.q, &out.commands[i], &prev[i], dt) {
                panic!("{} at t = {t:.2}: {e}", f.name);
            }
            assert!(out.commands[i].is_finite());
        }
        let m = 3 * cfg.n_ee();
        let err = (0..m)
            .filter(|&c| comanip_core::schema::zeta_is_length(c))
            .map(|c| out.error[c].abs())
            .fold(0.0, f64::max);
        assert!(err.is_finite());
        if t >= settle {
            r.worst_after = r.worst_after.max(err);
        }
        r.last = err;
        r.flags |= out.status.0;
        prev = out.commands;
        plant.step(&out.commands, dt).unwrap();
    }
    r
}

#[test]
fn no_limit_is_exceeded_in_the_reference_fleets() {
    for name in comanip_fleet::REFERENCE_FLEETS {
        let f = fleet(name);
        let r = run(&f, 60.0, 30.0, |_| None);
        println!(
            "{name}: worst length error after 30 s {:.2e} m, flags {:#x}",
            r.worst_after, r.flags
        );
        assert!(r.worst_after < 2e-3, "{name}: {}", r.worst_after);
    }
}

#[test]
fn the_limits_fleet_binds_its_limits_and_converges() {
    let f = fleet("limits");
    let r = run(&f, 90.0, 30.0, |_| None);
    println!(
        "limits: worst after 30 s {:.2e} m, final {:.2e}, flags {:#x}",
        r.worst_after, r.last, r.flags
    );
    for flag in [
        Status::LIMITED,
        Status::ACCEL_LIMITED,
        Status::JOINT_LIMITED,
    ] {
        assert!(
            r.flags & flag != 0,
            "flag {flag} never set: the limits do not bind"
        );
    }
    assert!(r.worst_after < 1e-4 && r.last < 1e-6);
}

/// The limits fleet with limits too tight for the path (its end-effectors need about
/// 0.21 m/s): the error grows but stays bounded and within every limit, and once the
/// limits are relaxed again (t = 40 s) the formation converges.
#[test]
fn infeasible_limits_degrade_gracefully_and_recover() {
    let f = fleet("limits");
    let mut tight = f.config;
    for r in tight.robots.iter_mut() {
        r.max_speed = 0.12;
        r.max_accel = 0.1;
    }
    let mut tf = f.clone();
    tf.config = tight;
    let relaxed = f.config;
    let r = run(&tf, 40.0, 20.0, |_| None);
    println!("tight: worst after 20 s {:.3} m", r.worst_after);
    assert!(
        r.worst_after > 0.05,
        "the tight limits should make the task infeasible"
    );
    assert!(r.worst_after < 2.0, "bounded");
    let r = run(&tf, 120.0, 100.0, |t| (t == 40.0).then_some(relaxed));
    println!("recovered: worst after 100 s {:.2e} m", r.worst_after);
    assert!(
        r.worst_after < 1e-3,
        "converges once feasible: {}",
        r.worst_after
    );
}
