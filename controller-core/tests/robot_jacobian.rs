//! The analytic end-effector Jacobian (DESIGN §2) against central finite differences
//! of the forward kinematics, for every platform kind with one and two arms.
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::indexing_slicing,
    clippy::panic,
    clippy::needless_range_loop
)] // test code: index loops mirror the maths
mod common;
use comanip_core::robot::{arm_kinematics, state_derivative};
use comanip_core::*;
use common::*;

/// Displaces the state along input `c` by `eps` (platform inputs move the pose
/// along the motion they command, joints move their joint).
fn displaced(cfg: &RobotConfig<f64>, s: &RobotState<f64>, c: usize, eps: f64) -> RobotState<f64> {
    let mut out = *s;
    let p = cfg.platform.inputs();
    if c < p {
        let mut cmd = RobotCommand::zero();
        match (cfg.platform, c) {
            (_, 0) => cmd.u = 1.0,
            (Platform::Omnidirectional, 1) => cmd.u_lat = 1.0,
            _ => cmd.omega = 1.0,
        }
        // Instantaneous velocity of the pose for a unit input (the Jacobian's
        // columns are ∂h/∂v: a first-order displacement along it).
        let mut cfg_u = *cfg;
        cfg_u.platform = if cfg.platform == Platform::CarLike {
            Platform::Unicycle
        } else {
            cfg.platform
        };
        let d = state_derivative(&cfg_u, s, &cmd);
        for (x, dx) in out.pose.iter_mut().zip(d.pose) {
            *x += eps * dx;
        }
    } else {
        let a = (c - p) / 4;
        let k = (c - p) % 4;
        out.q[a][k] += eps;
    }
    out
}

#[test]
fn jacobian_matches_finite_differences() {
    let mut rng = Rng::new(7);
    for platform in [
        Platform::Unicycle,
        Platform::CarLike,
        Platform::Omnidirectional,
    ] {
        for n_arms in [1, 2] {
            let cfg = robot(platform, n_arms);
            for _ in 0..20 {
                let mut s = RobotState::zero();
                s.pose = [
                    rng.uniform(-3.0, 3.0),
                    rng.uniform(-3.0, 3.0),
                    rng.uniform(-4.0, 4.0),
                ];
                for q in s.q.iter_mut() {
                    for x in q.iter_mut() {
                        *x = rng.uniform(-1.5, 1.5);
                    }
                }
                for (a, arm) in cfg.arms().iter().enumerate() {
                    let k = arm_kinematics(cfg.height, arm, &s.pose, &s.q[a]);
                    let cols = k.jacobian(cfg.platform, arm, a);
                    for c in 0..cfg.n_inputs() {
                        let eps = 1e-6;
                        let sp = displaced(&cfg, &s, c, eps);
                        let sm = displaced(&cfg, &s, c, -eps);
                        let hp = arm_kinematics(cfg.height, arm, &sp.pose, &sp.q[a]).h;
                        let hm = arm_kinematics(cfg.height, arm, &sm.pose, &sm.q[a]).h;
                        for ax in 0..3 {
                            let fd = (hp[ax] - hm[ax]) / (2.0 * eps);
                            assert!(
                                (fd - cols[c][ax]).abs() < 1e-7,
                                "{platform:?} arms={n_arms} arm={a} col={c} axis={ax}: fd {fd} vs {}",
                                cols[c][ax]
                            );
                        }
                    }
                    for c in cfg.n_inputs()..MAX_INPUTS {
                        assert_eq!(cols[c], [0.0; 3], "unused column {c} must be zero");
                    }
                }
            }
        }
    }
}

#[test]
fn forward_kinematics_matches_paper_eq1_for_front_and_back_mounts() {
    // Paper eq. 1 with mount ±a on the platform's x-axis.
    let a = 0.25;
    let (x, y, psi) = (1.0, -2.0, 0.7);
    let q = [0.3, 0.4, -0.6, 0.2];
    for sign in [1.0, -1.0] {
        let arm = ArmConfig::new([sign * a, 0.0], LINKS, q);
        let h = arm_kinematics(0.3, &arm, &[x, y, psi], &q).h;
        let [l1, l2, l3, l4] = LINKS;
        let r = l2 * q[1].cos() + l3 * (q[1] + q[2]).cos() + l4 * (q[1] + q[2] + q[3]).cos();
        let want = [
            x + sign * a * psi.cos() + r * (q[0] + psi).cos(),
            y + sign * a * psi.sin() + r * (q[0] + psi).sin(),
            0.3 + l1 + l2 * q[1].sin() + l3 * (q[1] + q[2]).sin() + l4 * (q[1] + q[2] + q[3]).sin(),
        ];
        for ax in 0..3 {
            assert!((h[ax] - want[ax]).abs() < 1e-12);
        }
    }
}
