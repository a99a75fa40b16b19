//! Regression tests of what fuzzing found (inputs in fuzz/corpus/*/seed-regress-*).
#![allow(clippy::unwrap_used, clippy::indexing_slicing, clippy::panic)] // test code
mod common;
use comanip_core::*;
use common::*;

/// Finite but absurd measurements overflowed ζ̃ and V = ½|ζ̃|² to ∞ while the
/// step still returned `Ok` (the robust limits kept the commands finite): found by
/// `controller_step` (f64, a pose at 1e300 m) and `capi_step` (`comanip_get_lyapunov`
/// returned OK with ∞). The step now refuses them with `NonFinite` and zero commands.
#[test]
fn overflowing_measurements_are_refused() {
    fn check<T: Real>(big: f64) {
        let cfg: FleetConfig<T> = two_robot_fleet().cast();
        for mode in [ControlMode::Robust, ControlMode::Paper] {
            let mut c = cfg;
            c.control.mode = mode;
            let mut ctl = Controller::new(c).unwrap();
            let mut st: Vec<RobotState<T>> = c.robots().iter().map(RobotState::initial).collect();
            st[0].pose[1] = T::of(big);
            let mut out = Output::zero();
            out.commands[1].u = T::ONE;
            let r = ctl.step(T::ZERO, &st, None, &mut out);
            assert_eq!(r, Err(Error::NonFinite), "{mode:?} at {big}");
            assert!(out.commands.iter().all(|c| *c == RobotCommand::zero()));
        }
    }
    check::<f64>(1e300);
    check::<f64>(-1e200);
    check::<f32>(1e30);
    check::<f32>(-3e19);
}

/// A car-like robot with a subnormal wheelbase (5e-324 m) let the realised yaw rate
/// `u tan δ / L` round to 2 rad/s past the robust yaw-rate limit: found by
/// `controller_step` after the steering-rate limit came in. A wheelbase below 1 mm
/// is now refused by validation, naming the key.
#[test]
fn absurd_wheelbases_are_refused() {
    let mut cfg = two_robot_fleet();
    cfg.robots[1] = robot(Platform::CarLike, 1);
    assert!(Controller::new(cfg).is_ok());
    for l in [5e-324, 1e-9, 9.9e-4, 0.0, -0.5] {
        cfg.robots[1].wheelbase = l;
        let e = Controller::new(cfg).unwrap_err();
        assert_eq!(e.key().to_string(), "robot[2].wheelbase", "{l}");
        assert!(
            e.problem().to_string().contains("0.001"),
            "{l}: {}",
            e.problem()
        );
    }
    cfg.robots[1].wheelbase = 1e-3;
    assert!(Controller::new(cfg).is_ok());
}
