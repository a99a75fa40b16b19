//! The decentralized deployment (DESIGN §12): a coordinator and one robot controller
//! per robot, their references passed through the wire format.
//!
//! - At equal rates and without delay the split gives bit-identical commands to the
//!   centralized controller, for every reference fleet.
//! - Between updates a robot controller extrapolates its reference; it refuses stale
//!   and out-of-order references; past its timeout it stops its robot (within its
//!   acceleration limits) and reports it, and resumes when references return.
//! - A multi-rate loop (coordinator at 20 Hz, robots at 100 Hz) with delay and loss
//!   converges.
#![allow(clippy::unwrap_used, clippy::indexing_slicing, clippy::panic)]

use comanip_core::formation::Points;
use comanip_core::robot::fleet_kinematics;
use comanip_core::wire::{decode_reference, encode_reference};
use comanip_core::{
    Controller, Coordinator, FleetConfig, Output, Plant, ReferenceError, RobotController,
    RobotOutput, RobotReference, Status, MAX_EE,
};
use comanip_fleet::{load, reference_fleet_path};
use std::path::Path;

fn config(name: &str) -> FleetConfig<f64> {
    let root = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."));
    load(&reference_fleet_path(root, name)).unwrap().config
}

fn ee_of(cfg: &FleetConfig<f64>, plant: &Plant<f64>) -> Points<f64> {
    let mut kin = [None; MAX_EE];
    fleet_kinematics(cfg, plant.states(), &mut kin);
    let mut h = [[0.0; 3]; MAX_EE];
    for (p, k) in h.iter_mut().zip(kin) {
        if let Some(k) = k {
            *p = k.h;
        }
    }
    h
}

/// The coordinator's references for every robot at `t`, through the wire format.
fn references(
    co: &Coordinator<f64>,
    t: f64,
    seq: u32,
    h: &Points<f64>,
    out: &mut Output<f64>,
) -> Vec<RobotReference<f64>> {
    let mut xdot = [[0.0; 3]; MAX_EE];
    co.step(t, h, None, out, &mut xdot).unwrap();
    (0..co.config().n_robots)
        .map(|i| {
            let r = co.reference(i, t, seq, out, &xdot).unwrap();
            decode_reference(&encode_reference(&r)).unwrap()
        })
        .collect()
}

#[test]
fn split_at_equal_rates_is_bit_identical_to_the_centralized_controller() {
    for name in comanip_fleet::REFERENCE_FLEETS {
        let cfg = config(name);
        let mut central = Controller::new(cfg).unwrap();
        let co = Coordinator::new(cfg).unwrap();
        let mut robots: Vec<_> = (0..cfg.n_robots)
            .map(|i| RobotController::new(&cfg, i).unwrap())
            .collect();
        let mut plant = Plant::new(cfg, 1).unwrap();
        let (mut out, mut co_out) = (Output::zero(), Output::zero());
        let mut rout = RobotOutput::zero();
        let dt = cfg.simulation.step;
        for k in 0..3000 {
            let t = k as f64 * dt;
            central.step(t, plant.states(), None, &mut out).unwrap();
            let refs = references(&co, t, k as u32 + 1, &ee_of(&cfg, &plant), &mut co_out);
            for (i, rc) in robots.iter_mut().enumerate() {
                rc.accept(&refs[i]).unwrap();
                let st = rc.step(t, &plant.states()[i], &mut rout).unwrap();
                assert_eq!(rout.command, out.commands[i], "{name} t = {t} robot {i}");
                assert_eq!(st, out.robot_status[i], "{name} t = {t} robot {i} flags");
            }
            plant.step(&out.commands, dt).unwrap();
        }
    }
}

#[test]
fn extrapolates_between_updates_and_refuses_old_references() {
    let cfg = config("paper-2");
    let mut rc = RobotController::new(&cfg, 0).unwrap();
    let mut r = RobotReference::empty(0, 1);
    r.t = 1.0;
    r.seq = 5;
    r.h_d[0] = [1.0, 2.0, 0.5];
    r.hdot_ref[0] = [0.1, -0.2, 0.0];
    rc.accept(&r).unwrap();
    let state = comanip_core::RobotState::initial(&cfg.robots[0]);
    let mut out = RobotOutput::zero();
    rc.step(1.05, &state, &mut out).unwrap();
    // one reference: h_d + ḣ_ref (t − t_ref), computed independently
    let want = [1.0 + 0.1 * 0.05, 2.0 - 0.2 * 0.05, 0.5];
    assert!(out.h_d[0]
        .iter()
        .zip(want)
        .all(|(x, w)| (x - w).abs() < 1e-15));
    assert!((out.reference_age - 0.05).abs() < 1e-12);
    // older sequence number, same number, older time: refused, the current one kept
    for (seq, t) in [(4, 1.1), (5, 1.1), (6, 0.9)] {
        assert_eq!(
            rc.accept(&RobotReference { seq, t, ..r }),
            Err(ReferenceError::Stale)
        );
    }
    assert_eq!(rc.reference().unwrap().seq, 5);
    assert_eq!(
        rc.accept(&RobotReference {
            robot: 1,
            seq: 9,
            ..r
        }),
        Err(ReferenceError::WrongRobot)
    );
    let mut nan = r;
    nan.seq = 9;
    nan.hdot_ref[0][1] = f64::NAN;
    assert_eq!(rc.accept(&nan), Err(ReferenceError::NonFinite));
    // a second one 0.2 s later: the rate of ḣ_ref is (ḣ₂ − ḣ₁)/0.2 = (1, 0, 0.5) m/s²
    let mut r2 = RobotReference {
        seq: 6,
        t: 1.2,
        ..r
    };
    r2.h_d[0] = [1.02, 1.96, 0.5];
    r2.hdot_ref[0] = [0.3, -0.2, 0.1];
    rc.accept(&r2).unwrap();
    rc.step(1.3, &state, &mut out).unwrap();
    let want = [
        1.02 + 0.03 + 0.5 * 0.01,
        1.96 - 0.02,
        0.5 + 0.01 + 0.25 * 0.01,
    ];
    assert!(
        out.h_d[0]
            .iter()
            .zip(want)
            .all(|(x, w)| (x - w).abs() < 1e-14),
        "{:?}",
        out.h_d[0]
    );
}

/// The limits fleet, decentralized: the coordinator goes silent from t = 10 s to 12 s.
/// Every robot stops within its timeout (commands decelerate within the acceleration
/// limits and are zero once stopped), reports REFERENCE_STALE, and after the silence
/// the formation converges again.
#[test]
fn coordinator_silence_stops_the_robots_and_they_recover() {
    let cfg = config("limits");
    let timeout = cfg.control.reference_timeout;
    let co = Coordinator::new(cfg).unwrap();
    let mut robots: Vec<_> = (0..cfg.n_robots)
        .map(|i| RobotController::new(&cfg, i).unwrap())
        .collect();
    let mut plant = Plant::new(cfg, 1).unwrap();
    let mut co_out = Output::zero();
    let mut rout = RobotOutput::zero();
    let dt = cfg.simulation.step;
    let mut seq = 0;
    let mut cmds = vec![comanip_core::RobotCommand::<f64>::zero(); cfg.n_robots];
    for k in 0..6000 {
        let t = k as f64 * dt;
        let silent = (10.0..12.0).contains(&t);
        if k % 5 == 0 && !silent {
            seq += 1;
            let refs = references(&co, t, seq, &ee_of(&cfg, &plant), &mut co_out);
            for (rc, r) in robots.iter_mut().zip(&refs) {
                rc.accept(r).unwrap();
            }
        }
        for (i, rc) in robots.iter_mut().enumerate() {
            let st = rc.step(t, &plant.states()[i], &mut rout).unwrap();
            let stale = st.has(Status::REFERENCE_STALE);
            if silent && t > 10.0 + timeout + 1e-9 {
                assert!(stale, "robot {i} at t = {t}: not stopping");
            }
            if !silent && t > 12.0 + 0.05 {
                assert!(!stale, "robot {i} at t = {t}: not resumed");
            }
            if silent {
                let (c, p) = (rout.command, cmds[i]);
                let r = &cfg.robots[i];
                let tol = 1e-12;
                assert!(
                    (c.u - p.u).abs() <= r.max_accel * dt + tol,
                    "robot {i} t = {t}: u jumps"
                );
                assert!(
                    (c.u_lat - p.u_lat).abs() <= r.max_accel * dt + tol,
                    "robot {i} t = {t}: u_lat jumps"
                );
                for (a, arm) in r.arms().iter().enumerate() {
                    for j in 0..4 {
                        let d = (c.dq[a][j] - p.dq[a][j]).abs();
                        assert!(
                            d <= arm.ddq_max[j] * dt + tol,
                            "robot {i} t = {t}: joint {j} jumps"
                        );
                    }
                }
            }
            if t > 10.0 + timeout + 2.5 && t < 12.0 {
                let c = rout.command;
                assert!(
                    c.u == 0.0 && c.u_lat == 0.0 && c.dq.iter().flatten().all(|x| *x == 0.0),
                    "robot {i} still moving at t = {t}"
                );
            }
            cmds[i] = rout.command;
        }
        plant.step(&cmds, dt).unwrap();
    }
    let err = (0..3 * cfg.n_ee())
        .filter(|&c| comanip_core::schema::zeta_is_length(c))
        .map(|c| co_out.error[c].abs())
        .fold(0.0, f64::max);
    assert!(err < 1e-3, "recovered: final error {err}");
}

/// paper-4 with the coordinator at 20 Hz, the robots at 100 Hz, every reference delayed
/// by `delay` steps and a share `loss` of them lost (seeded). Returns the largest
/// length error of the last 60 s and how many robot steps after the first second were
/// stale.
fn lossy_loop(delay: usize, loss: u64) -> (f64, usize) {
    let cfg = config("paper-4");
    let co = Coordinator::new(cfg).unwrap();
    let mut robots: Vec<_> = (0..cfg.n_robots)
        .map(|i| RobotController::new(&cfg, i).unwrap())
        .collect();
    let mut plant = Plant::new(cfg, 1).unwrap();
    let mut co_out = Output::zero();
    let mut rout = RobotOutput::zero();
    let dt = cfg.simulation.step;
    let mut in_flight: Vec<(usize, RobotReference<f64>)> = Vec::new();
    let mut rng = 0x2545_f491_4f6c_dd1d_u64;
    let mut cmds = vec![comanip_core::RobotCommand::<f64>::zero(); cfg.n_robots];
    let steps = (cfg.simulation.duration / dt) as usize;
    let (mut worst, mut stale) = (0.0_f64, 0);
    for k in 0..steps {
        let t = k as f64 * dt;
        if k % 5 == 0 {
            for r in references(&co, t, k as u32 / 5 + 1, &ee_of(&cfg, &plant), &mut co_out) {
                rng ^= rng << 13;
                rng ^= rng >> 7;
                rng ^= rng << 17;
                if rng % 100 >= loss {
                    in_flight.push((k + delay, r));
                }
            }
            if t >= cfg.simulation.duration - 60.0 {
                let e = (0..3 * cfg.n_ee())
                    .filter(|&c| comanip_core::schema::zeta_is_length(c))
                    .map(|c| co_out.error[c].abs())
                    .fold(0.0, f64::max);
                worst = worst.max(e);
            }
        }
        for (_, r) in in_flight.iter().filter(|(due, _)| *due == k) {
            robots[r.robot].accept(r).unwrap();
        }
        in_flight.retain(|(due, _)| *due > k);
        for (i, rc) in robots.iter_mut().enumerate() {
            let st = rc.step(t, &plant.states()[i], &mut rout).unwrap();
            stale += usize::from(t > 1.0 && st.has(Status::REFERENCE_STALE));
            cmds[i] = rout.command;
        }
        plant.step(&cmds, dt).unwrap();
    }
    (worst, stale)
}

/// Without loss the split converges at 20 Hz with delays up to 100 ms (millimetre
/// precision in the steady state: the references are extrapolated to second order),
/// and never goes stale; with 10 % loss (a robot stops briefly when four references in
/// a row are lost: with the delay they are then older than the timeout) it stays
/// within millimetres.
#[test]
fn multi_rate_with_delay_and_loss_converges() {
    for (delay, loss, bound) in [(0, 0, 1e-5), (5, 0, 1e-4), (10, 0, 1e-4), (5, 10, 5e-3)] {
        let (worst, stale) = lossy_loop(delay, loss);
        eprintln!(
            "delay {} ms, loss {loss} %: worst error {worst:.2e} m, stale steps {stale}",
            delay * 10
        );
        assert!(worst < bound, "delay {delay} loss {loss}: {worst}");
        if loss == 0 {
            assert_eq!(stale, 0, "delay {delay}");
        }
    }
}

/// With 30 % loss some robots miss five references in a row (over the 0.25 s timeout)
/// and stop for a moment; the formation recovers each time (bounded error).
#[test]
fn heavy_loss_stops_robots_briefly_and_the_formation_recovers() {
    let (worst, stale) = lossy_loop(5, 30);
    eprintln!("delay 50 ms, loss 30 %: worst error {worst:.2e} m, stale steps {stale}");
    assert!(stale > 0 && worst < 0.05, "{worst} {stale}");
}

/// A robot controller for a robot the fleet does not have is refused, also when the
/// fixed-size array has a (default) slot for it; its own robot's rows are checked.
#[test]
fn a_robot_controller_checks_its_robot() {
    let mut cfg = config("paper-3");
    let n = cfg.n_robots;
    assert_eq!(
        RobotController::new(&cfg, n).unwrap_err(),
        comanip_core::ConfigError::NoSuchRobot { robot: n }
    );
    let car = (0..n)
        .find(|&i| cfg.robots[i].platform == comanip_core::Platform::CarLike)
        .unwrap();
    cfg.robots[car].wheelbase = 0.0;
    let e = RobotController::new(&cfg, car).unwrap_err();
    assert_eq!(e.key().to_string(), format!("robot[{}].wheelbase", car + 1));
    let other = (car + 1) % n;
    assert!(
        RobotController::new(&cfg, other).is_ok(),
        "another robot's error is not this robot's"
    );
}
