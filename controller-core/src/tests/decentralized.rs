//! The decentralized deployment (DESIGN §12) against the centralized controller: robot
//! controllers fed by the coordinator's references reproduce its commands and flags,
//! and a stale reference brings a robot to a stop. A unit-test module of the crate
//! (it uses the coordinator, the robot controllers and the controller together).
use crate::config::FleetConfig;
use crate::control::Controller;
use crate::coordinator::Coordinator;
use crate::error::Error;
use crate::kinds::ControlMode;
use crate::output::Output;
use crate::robot::{arm_kinematics, RobotCommand, RobotState};
use crate::robot_controller::tests::fleet;
use crate::robot_controller::{ReferenceError, RobotController, RobotOutput};
use crate::status::Status;

fn states(cfg: &FleetConfig<f64>) -> [RobotState<f64>; 2] {
    let mut s = [
        RobotState::initial(&cfg.robots[0]),
        RobotState::initial(&cfg.robots[1]),
    ];
    s[0].q[0][1] += 0.1;
    s[1].pose[2] -= 0.2;
    s
}

#[test]
fn robot_controllers_reproduce_the_centralized_step() {
    for mode in [ControlMode::Paper, ControlMode::Robust] {
        let mut cfg = fleet();
        cfg.control.mode = mode;
        cfg.robots[1].max_accel = 2.0; // the robust limits act on the change
        let st = states(&cfg);
        let mut ctl = Controller::new(cfg).unwrap();
        let coord = Coordinator::new(cfg).unwrap();
        let mut rcs = [
            RobotController::new(&cfg, 0).unwrap(),
            RobotController::new(&cfg, 1).unwrap(),
        ];
        for (n, t) in [0.0, 0.01, 0.02].into_iter().enumerate() {
            let mut out = Output::zero();
            let status = ctl.step(t, &st, None, &mut out).unwrap();
            let mut co = Output::zero();
            let mut ee = [[0.0; 3]; crate::config::MAX_EE];
            ee[..3].copy_from_slice(&out.ee[..3]);
            let mut xr = [[0.0; 3]; crate::config::MAX_EE];
            coord.step(t, &ee, None, &mut co, &mut xr).unwrap();
            let mut merged = Status::default();
            for (i, rc) in rcs.iter_mut().enumerate() {
                let r = coord.reference(i, t, n as u32 + 1, &co, &xr).unwrap();
                assert_eq!((r.robot, r.n_arms, r.t), (i, [2, 1][i], t));
                rc.accept(&r).unwrap();
                let mut ro = RobotOutput::zero();
                let s = rc.step(t, &st[i], &mut ro).unwrap();
                assert_eq!(ro.command, out.commands[i], "{mode:?} robot {i} t {t}");
                assert_eq!(s, out.robot_status[i]);
                assert_eq!(ro.reference_age, 0.0);
                let e0 = [0, 2][i];
                assert_eq!(ro.h_d[..rc.config().n_arms], out.ee_d[e0..e0 + [2, 1][i]]);
                merged.merge(s);
            }
            assert_eq!(merged, status);
        }
        assert!(coord
            .reference(
                2,
                0.0,
                1,
                &Output::zero(),
                &[[0.0; 3]; crate::config::MAX_EE]
            )
            .is_none());
    }
}

#[test]
fn a_stale_reference_brings_the_robot_to_a_stop() {
    for mode in [ControlMode::Paper, ControlMode::Robust] {
        let mut cfg = fleet();
        cfg.control.mode = mode;
        cfg.control.reference_timeout = 0.1;
        cfg.robots[0].max_accel = 1.0;
        let st = states(&cfg);
        let mut rc = RobotController::new(&cfg, 0).unwrap();
        let mut out = RobotOutput::zero();
        // no reference yet: stop, age ∞, h_d = the measured end-effectors
        let s = rc.step(0.0, &st[0], &mut out).unwrap();
        assert!(s.has(Status::REFERENCE_STALE));
        assert_eq!(out.reference_age, f64::INFINITY);
        assert_eq!(out.h_d, out.ee);
        assert_eq!(out.command, RobotCommand::zero());
        let coord = Coordinator::new(cfg).unwrap();
        let mut co = Output::zero();
        let mut xr = [[0.0; 3]; crate::config::MAX_EE];
        coord
            .step(0.0, &out_ee(&cfg, &st), None, &mut co, &mut xr)
            .unwrap();
        rc.accept(&coord.reference(0, 0.0, 1, &co, &xr).unwrap())
            .unwrap();
        let s = rc.step(0.1, &st[0], &mut out).unwrap();
        assert!(
            !s.has(Status::REFERENCE_STALE),
            "age = timeout is still fresh"
        );
        let moving = out.command;
        assert!(moving.u != 0.0);
        let s = rc.step(0.15, &st[0], &mut out).unwrap();
        assert!(s.has(Status::REFERENCE_STALE));
        assert!((out.reference_age - 0.15).abs() < 1e-15);
        if mode == ControlMode::Paper {
            assert_eq!(out.command, RobotCommand::zero());
        } else {
            // braking at 1 m/s² over the 0.05 s period (from the limited 0.1 m/s)
            assert!((moving.u.abs() - 0.1).abs() < 1e-12, "{}", moving.u);
            assert!((out.command.u - 0.5 * moving.u).abs() < 1e-12);
            assert!(s.has(Status::ACCEL_LIMITED));
        }
        assert_eq!(rc.memory().prev, out.command);
        // an error zeroes the command, and the zero is remembered
        let mut bad = st[0];
        bad.pose[0] = f64::NAN;
        assert_eq!(rc.step(0.3, &bad, &mut out), Err(Error::NonFinite));
        assert_eq!(out.command, RobotCommand::zero());
        assert_eq!(rc.memory().prev, RobotCommand::zero());
        assert_eq!(rc.memory().last_t, Some(0.3));
        rc.reset();
        assert!(rc.reference().is_none() && rc.memory().last_t.is_none());
    }
}

fn out_ee(cfg: &FleetConfig<f64>, st: &[RobotState<f64>; 2]) -> [[f64; 3]; crate::config::MAX_EE] {
    let mut h = [[0.0; 3]; crate::config::MAX_EE];
    let mut e = 0;
    for (r, s) in cfg.robots().iter().zip(st) {
        for (a, q) in r.arms().iter().zip(s.q.iter()) {
            h[e] = arm_kinematics(r.height, a, &s.pose, q).h;
            e += 1;
        }
    }
    h
}

#[test]
fn ages_and_periods_are_differences_of_the_step_times() {
    // the same stop as above, late in a run: every age and period is a difference
    let t0 = 100.0;
    let mut cfg = fleet();
    cfg.control.mode = ControlMode::Robust;
    cfg.control.reference_timeout = 0.1;
    cfg.robots[0].max_accel = 0.2;
    let period = cfg.simulation.step;
    let st = states(&cfg);
    let mut rc = RobotController::new(&cfg, 0).unwrap();
    let mut out = RobotOutput::zero();
    rc.step(t0, &st[0], &mut out).unwrap();
    let coord = Coordinator::new(cfg).unwrap();
    let (mut co, mut xr) = (Output::zero(), [[0.0; 3]; crate::config::MAX_EE]);
    coord
        .step(t0, &out_ee(&cfg, &st), None, &mut co, &mut xr)
        .unwrap();
    rc.accept(&coord.reference(0, t0, 1, &co, &xr).unwrap())
        .unwrap();
    let s = rc.step(t0 + 0.05, &st[0], &mut out).unwrap();
    assert!(!s.has(Status::REFERENCE_STALE));
    assert!((out.reference_age - 0.05).abs() < 1e-12);
    let first = out.command.u;
    assert!((first.abs() - 0.2 * 0.05).abs() < 1e-12, "{first}");
    // a repeated step time: the change is limited over the configured period
    rc.step(t0 + 0.05, &st[0], &mut out).unwrap();
    let second = out.command.u;
    assert!(second * first > 0.0);
    assert!(
        (second.abs() - 0.2 * (0.05 + period)).abs() < 1e-12,
        "{second}"
    );
    let s = rc.step(t0 + 0.25, &st[0], &mut out).unwrap();
    assert!(s.has(Status::REFERENCE_STALE));
    assert!((out.reference_age - 0.25).abs() < 1e-12);
}

#[test]
fn reference_errors_have_distinct_messages() {
    use std::string::ToString;
    let all = [
        ReferenceError::WrongRobot,
        ReferenceError::Stale,
        ReferenceError::NonFinite,
    ]
    .map(|e| e.to_string());
    assert!(all.iter().all(|m| m.len() > 10), "{all:?}");
    assert!(all[0] != all[1] && all[1] != all[2] && all[0] != all[2]);
    assert!(all[1].contains("not newer"));
}

/// A robot controller with its robot's shape only steps as one with every shape, and
/// so does one with the three-input solve only (for a car-like robot); it refuses a
/// robot no solve of its serves, at construction and at a retune that would change
/// the robot's platform to one it has no solve for (unchanged then).
#[test]
fn a_robot_controller_with_its_shape_only_is_the_same_controller() {
    use crate::kinds::Platform;
    use crate::kinematic::shapes::{THREE_INPUTS_ONE_ARM, TWO_INPUTS_ONE_ARM, TWO_INPUTS_TWO_ARMS};
    type OneArm = RobotController<f64, TWO_INPUTS_ONE_ARM>;
    // the three-input solve serves the car-like robot too
    type Wider = RobotController<f64, THREE_INPUTS_ONE_ARM>;
    let mut cfg = fleet();
    cfg.control.mode = ControlMode::Robust;
    assert_eq!(cfg.robots[1].platform, Platform::CarLike);
    let st = states(&cfg);
    let coord = Coordinator::new(cfg).unwrap();
    let (mut all, mut one, mut wider) = (
        RobotController::new(&cfg, 1).unwrap(),
        OneArm::with_shapes(&cfg, 1).unwrap(),
        Wider::with_shapes(&cfg, 1).unwrap(),
    );
    for (n, t) in [0.0, 0.01, 0.02].into_iter().enumerate() {
        let mut co = Output::zero();
        let mut xr = [[0.0; 3]; crate::config::MAX_EE];
        coord
            .step(t, &out_ee(&cfg, &st), None, &mut co, &mut xr)
            .unwrap();
        let r = coord.reference(1, t, n as u32 + 1, &co, &xr).unwrap();
        all.accept(&r).unwrap();
        one.accept(&r).unwrap();
        wider.accept(&r).unwrap();
        let (mut oa, mut oo, mut ow) = (
            RobotOutput::zero(),
            RobotOutput::zero(),
            RobotOutput::zero(),
        );
        let sa = all.step(t, &st[1], &mut oa).unwrap();
        assert_eq!(Ok(sa), one.step(t, &st[1], &mut oo));
        assert_eq!(Ok(sa), wider.step(t, &st[1], &mut ow));
        assert_eq!(oa, oo);
        assert_eq!(oa, ow);
        assert_ne!(oa.command, RobotCommand::zero());
    }
    // robot 0 has two arms on a unicycle
    let refused = crate::config::ConfigError::ShapeNotBuilt {
        robot: 0,
        platform: Platform::Unicycle,
        arms: 2,
    };
    assert_eq!(OneArm::with_shapes(&cfg, 0).unwrap_err(), refused);
    assert!(RobotController::<f64, TWO_INPUTS_TWO_ARMS>::with_shapes(&cfg, 0).is_ok());
    let before = one;
    let mut omni = cfg;
    omni.robots[1].platform = Platform::Omnidirectional;
    assert!(matches!(
        one.retune(&omni),
        Err(crate::config::ConfigError::ShapeNotBuilt { robot: 1, .. })
    ));
    assert_eq!(one, before);
    assert!(all.retune(&omni).is_ok());
}
