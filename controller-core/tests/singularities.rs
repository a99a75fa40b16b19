//! Singularities: the formation with d → 0 and φ → ±π/2, two
//! end-effectors vertically stacked, arms fully stretched or folded, a car-like
//! robot at u = 0 asked to turn — in f64 and f32.
//!
//! What the core guarantees there (and these tests check):
//!
//! - **Formation.** J_F⁻¹ loses rank where `d_k = 0` or `cos φ_k = 0`; the step
//!   reports [`Status::NEAR_SINGULAR`] when a measured `d_k` or `|cos φ_k|` is below
//!   [`comanip_core::formation::NEAR_SINGULAR`] = 1e-3 and its commands stay finite
//!   and bounded. Exactly stacked end-effectors (`hypot(Δx, Δy) = 0`) make the
//!   forward map undefined: [`Error::FormationUndefined`] with zero commands.
//! - **Arms (robust mode).** Variable damping engages when the smallest singular
//!   value of `J W^-½` falls below `ε = control.damping_threshold` (default 0.05):
//!   `λ² = (1 − (σ_min/ε)²) λ_max²`, `λ_max = control.damping_max` (default 0.05);
//!   the step reports [`Status::DAMPED`], and the per-robot limits (one common
//!   scale factor, [`Status::LIMITED`]) bound every command. In `paper` mode an
//!   exactly singular robot Jacobian is [`Error::Singular`] with zero commands.
//! - **Car-like at u = 0.** The yaw rate is clamped to `|u| tan δmax / L`
//!   ([`Status::STEER_CLAMPED`]), `|δ| ≤ δmax`, and ω is what δ realises.
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::indexing_slicing,
    clippy::panic,
    clippy::needless_range_loop
)] // test code
mod common;
use comanip_core::robot::fleet_kinematics;
use comanip_core::robot::ArmKinematics;
use comanip_core::*;
use common::*;
use std::f64::consts::FRAC_PI_2;

fn states_of(cfg: &FleetConfig<f64>) -> Vec<RobotState<f64>> {
    cfg.robots().iter().map(RobotState::initial).collect()
}

fn ee(cfg: &FleetConfig<f64>, st: &[RobotState<f64>]) -> Vec<[f64; 3]> {
    let mut kin: [Option<ArmKinematics<f64>>; MAX_EE] = [None; MAX_EE];
    let m = fleet_kinematics(cfg, st, &mut kin);
    kin[..m].iter().map(|k| k.unwrap().h).collect()
}

/// Two omnidirectional single-arm robots whose end-effectors are `delta` apart
/// (robot 2 is translated so that h2 = h1 + delta; `dz` is added to its height).
fn pair_at(delta: [f64; 3], mode: ControlMode) -> (FleetConfig<f64>, Vec<RobotState<f64>>) {
    let mut cfg = two_robot_fleet();
    cfg.robots[1] = robot(Platform::Omnidirectional, 1);
    cfg.robots[1].pose0 = [0.0, 0.6, -FRAC_PI_2];
    cfg.robots[1].height += delta[2];
    cfg.control.mode = mode;
    let h = ee(&cfg, &states_of(&cfg));
    cfg.robots[1].pose0[0] += h[0][0] + delta[0] - h[1][0];
    cfg.robots[1].pose0[1] += h[0][1] + delta[1] - h[1][1];
    let st = states_of(&cfg);
    let h = ee(&cfg, &st);
    for ax in 0..2 {
        assert!((h[1][ax] - h[0][ax] - delta[ax]).abs() < 1e-12);
    }
    (cfg, st)
}

fn cast_states<T: Real>(st: &[RobotState<f64>]) -> Vec<RobotState<T>> {
    st.iter()
        .map(|s| RobotState {
            pose: s.pose.map(T::of),
            q: s.q.map(|q| q.map(T::of)),
        })
        .collect()
}

/// Runs one step in type `T`; on success checks finite commands, the robust
/// limits and the steering limit, and returns the status.
fn step<T: Real>(cfg: &FleetConfig<f64>, st: &[RobotState<f64>]) -> Result<Status, Error> {
    let c: FleetConfig<T> = cfg.cast();
    let mut ctl = Controller::new(c).unwrap();
    let mut out = Output::zero();
    out.commands[0].u = T::of(3.0); // must be overwritten or zeroed
    let r = ctl.step(T::ZERO, &cast_states::<T>(st), None, &mut out);
    match r {
        Err(_) => assert!(out.commands.iter().all(|c| *c == RobotCommand::zero())),
        Ok(_) => {
            let tol = 1.0 + 1e-4;
            let p = c.control;
            for (rc, cmd) in c.robots().iter().zip(&out.commands) {
                assert!(cmd.is_finite(), "{cmd:?}");
                if rc.platform == Platform::CarLike {
                    assert!(cmd.delta.abs().to_f64() <= rc.max_steer.to_f64() * tol);
                }
                if c.control.mode == ControlMode::Robust {
                    assert!(cmd.u.abs() <= p.max_speed * T::of(tol));
                    assert!(cmd.u_lat.abs() <= p.max_speed * T::of(tol));
                    assert!(cmd.omega.abs() <= p.max_yaw_rate * T::of(tol));
                    assert!(cmd
                        .dq
                        .iter()
                        .flatten()
                        .all(|x| x.abs() <= p.max_joint_rate * T::of(tol)));
                }
            }
        }
    }
    r
}

fn both(cfg: &FleetConfig<f64>, st: &[RobotState<f64>]) -> [Result<Status, Error>; 2] {
    [step::<f64>(cfg, st), step::<f32>(cfg, st)]
}

#[test]
fn formation_d_to_zero_is_reported_and_bounded() {
    for mode in [ControlMode::Robust, ControlMode::Paper] {
        for dx in [1e-1, 1e-2, 2e-3, 9e-4, 1e-4, 1e-6, 1e-9] {
            let (cfg, st) = pair_at([dx, 0.0, 0.0], mode);
            for (i, r) in both(&cfg, &st).into_iter().enumerate() {
                let ty = ["f64", "f32"][i];
                if i == 1 && dx < 1e-6 && r == Err(Error::FormationUndefined { k: 0 }) {
                    continue; // below f32 resolution at ~1 m the two points coincide
                }
                let s = r.unwrap_or_else(|e| panic!("{mode:?} {ty} d = {dx}: {e:?}"));
                assert_eq!(
                    s.has(Status::NEAR_SINGULAR),
                    dx < 1e-3,
                    "{mode:?} {ty} d = {dx}: {s:?}"
                );
            }
        }
        // d = 0 exactly: the forward map is undefined.
        let (cfg, st) = pair_at([0.0, 0.0, 0.0], mode);
        for r in both(&cfg, &st) {
            assert_eq!(r, Err(Error::FormationUndefined { k: 0 }));
        }
    }
}

#[test]
fn formation_phi_to_half_pi_and_vertically_stacked() {
    for mode in [ControlMode::Robust, ControlMode::Paper] {
        for sign in [1.0f64, -1.0] {
            // Δz = ±0.4 m; the horizontal offset shrinks: cos φ ≈ ρ / 0.4.
            for rho in [1e-1, 1e-3, 3e-4, 1e-5] {
                let dz: f64 = sign * 0.4;
                let (mut cfg, st) = pair_at([0.0, rho, dz.max(0.0)], mode);
                if dz < 0.0 {
                    cfg.robots[0].height += -dz;
                }
                let st = if dz < 0.0 { states_of(&cfg) } else { st };
                let h = ee(&cfg, &st);
                let d = [h[1][0] - h[0][0], h[1][1] - h[0][1], h[1][2] - h[0][2]];
                let cos_phi = d[0].hypot(d[1]) / (d[0].hypot(d[1]).hypot(d[2]));
                for (i, r) in both(&cfg, &st).into_iter().enumerate() {
                    let s = r.unwrap_or_else(|e| panic!("{mode:?} {i} rho {rho}: {e:?}"));
                    assert_eq!(
                        s.has(Status::NEAR_SINGULAR),
                        cos_phi < 1e-3,
                        "{s:?} {cos_phi}"
                    );
                }
            }
            // exactly stacked: Δx = Δy = 0, Δz ≠ 0
            let (cfg, st) = pair_at([0.0, 0.0, 0.4], mode);
            for r in both(&cfg, &st) {
                assert_eq!(r, Err(Error::FormationUndefined { k: 0 }));
            }
        }
    }
    // A desired φ next to π/2 (valid: |φ| < π/2) stays bounded too.
    let mut cfg = two_robot_fleet();
    cfg.formation.shape[0] = [1.2, 0.3, FRAC_PI_2 - 1e-6];
    for r in both(&cfg, &states_of(&cfg)) {
        r.unwrap();
    }
}

/// An arm configuration per name; `q1` turns the arm sideways (with the mount on
/// the platform's centre the radial direction is then unreachable for a unicycle
/// or a car).
fn arm_cases() -> Vec<(&'static str, [f64; 4])> {
    vec![
        (
            "stretched horizontally, sideways",
            [FRAC_PI_2, 0.0, 0.0, 0.0],
        ),
        ("stretched horizontally, forward", [0.0, 0.0, 0.0, 0.0]),
        ("stretched up", [0.0, FRAC_PI_2, 0.0, 0.0]),
        ("stretched down", [0.0, -FRAC_PI_2, 0.0, 0.0]),
        ("folded", [0.0, 1.2, -std::f64::consts::PI, 0.0]),
        ("folded tight", [0.0, 0.3, -3.0, 2.9]),
    ]
}

#[test]
fn arms_stretched_or_folded_engage_damping_and_stay_bounded() {
    for platform in [
        Platform::Unicycle,
        Platform::CarLike,
        Platform::Omnidirectional,
    ] {
        for (name, q) in arm_cases() {
            let mut cfg = two_robot_fleet();
            let pose = cfg.robots[0].pose0;
            cfg.robots[0] = robot(platform, 1);
            cfg.robots[0].pose0 = pose;
            cfg.robots[0].arms[0].q0 = q;
            if name.ends_with("sideways") {
                // mount on the platform's centre: rotating the platform then moves
                // the end-effector only tangentially, like q1 and (sideways) u
                cfg.robots[0].arms[0].mount = [0.0, 0.0];
            }
            cfg.control.mode = ControlMode::Robust;
            let st = states_of(&cfg);
            for (i, r) in both(&cfg, &st).into_iter().enumerate() {
                let s = r.unwrap_or_else(|e| panic!("{platform:?} {name} ({i}): {e:?}"));
                // The sideways stretch of a unicycle/car and the vertical ones are
                // exact rank losses: damping must engage there.
                let exact = name.starts_with("stretched up")
                    || name.starts_with("stretched down")
                    || (name == "stretched horizontally, sideways"
                        && platform != Platform::Omnidirectional);
                if exact {
                    assert!(s.has(Status::DAMPED), "{platform:?} {name} ({i}): {s:?}");
                }
            }
            // Paper mode: an exact rank loss is a typed error, never a crash.
            cfg.control.mode = ControlMode::Paper;
            for r in both(&cfg, &st) {
                assert!(
                    matches!(r, Ok(_) | Err(Error::Singular { robot: 0 })),
                    "{platform:?} {name}: {r:?}"
                );
            }
        }
    }
}

#[test]
fn approaching_the_stretch_damping_grows_continuously() {
    // The elbow q3 → 0 (q4 = 0: the arm straightens) with the arm sideways on a
    // unicycle: σ_min → 0; the commands stay
    // within the limits all the way and DAMPED appears below the threshold.
    let mut seen_damped = false;
    let mut prev_damped = false;
    for elbow in [1.2, 0.6, 0.3, 0.1, 0.03, 0.01, 1e-3, 1e-5, 0.0] {
        let mut cfg = two_robot_fleet();
        cfg.robots[0].arms[0].q0 = [FRAC_PI_2, 0.3, -elbow, 0.0];
        cfg.robots[0].arms[0].mount = [0.0, 0.0];
        let st = states_of(&cfg);
        let s = step::<f64>(&cfg, &st).unwrap();
        let d = s.has(Status::DAMPED);
        assert!(
            !prev_damped || d,
            "damping switched off closer to the singularity"
        );
        prev_damped = d;
        seen_damped |= d;
        step::<f32>(&cfg, &st).unwrap();
    }
    assert!(seen_damped);
}

#[test]
fn damping_threshold_is_the_documented_parameter() {
    // Along the approach to the sideways stretch, damping starts further from the
    // singularity with the default ε = 0.05 than with ε = 0.01: the damped set of
    // the smaller threshold is a strict subset of the default's.
    let damped = |eps: f64| -> Vec<bool> {
        [
            1.2, 0.9, 0.6, 0.4, 0.3, 0.2, 0.15, 0.1, 0.05, 0.02, 0.01, 0.0,
        ]
        .iter()
        .map(|&elbow| {
            let mut cfg = two_robot_fleet();
            cfg.robots[0].arms[0].q0 = [FRAC_PI_2, 0.3, -elbow, 0.0];
            cfg.robots[0].arms[0].mount = [0.0, 0.0];
            cfg.control.damping_threshold = eps;
            step::<f64>(&cfg, &states_of(&cfg))
                .unwrap()
                .has(Status::DAMPED)
        })
        .collect()
    };
    assert_eq!(ControlConfig::<f64>::default().damping_threshold, 0.05);
    assert_eq!(ControlConfig::<f64>::default().damping_max, 0.05);
    let big = damped(0.05);
    let small = damped(0.01);
    assert!(
        big.iter().zip(&small).all(|(b, s)| *b || !*s),
        "{big:?} {small:?}"
    );
    let n = |v: &[bool]| v.iter().filter(|x| **x).count();
    assert!(n(&small) < n(&big), "{big:?} {small:?}");
    assert!(
        *small.last().unwrap(),
        "the exact singularity is damped for any ε > 0"
    );
}

#[test]
fn car_like_at_zero_speed_asked_to_turn() {
    // The car sits still; the desired pair is rotated in place by various angles,
    // so the solve asks the car for a yaw rate at u ≈ 0.
    for mode in [ControlMode::Paper, ControlMode::Robust] {
        for theta in [0.5, 1.5, 3.0, -1.0, -3.0] {
            let mut cfg = FleetConfig::empty();
            let mut car = robot(Platform::CarLike, 1);
            car.pose0 = [0.0, 0.0, 0.0];
            let mut other = robot(Platform::Omnidirectional, 1);
            other.pose0 = [0.0, 1.2, 0.0];
            cfg.push_robot(car).unwrap();
            cfg.push_robot(other).unwrap();
            cfg.formation.theta = ThetaMode::Fixed;
            cfg.formation.shape[0] = [1.2, theta, 0.0];
            cfg.trajectory = Trajectory::hold([0.4, 0.6, 0.5]);
            cfg.control.platform_weight = 0.05;
            cfg.control.mode = mode;
            let st = states_of(&cfg);
            for (i, r) in both(&cfg, &st).into_iter().enumerate() {
                let s = r.unwrap_or_else(|e| panic!("{mode:?} θ {theta} ({i}): {e:?}"));
                let _ = s; // bounds checked in `step`
            }
            // and the f64 command realises its yaw rate with the clamped steering
            let mut ctl = Controller::new(cfg).unwrap();
            let mut out = Output::zero();
            let s = ctl.step(0.0, &st, None, &mut out).unwrap();
            let c = out.commands[0];
            assert!((c.omega - c.u * c.delta.tan() / 0.5).abs() < 1e-12);
            assert!(c.omega.abs() <= c.u.abs() * 0.6f64.tan() / 0.5 + 1e-12);
            if c.delta.abs() >= 0.6 - 1e-12 {
                assert!(s.has(Status::STEER_CLAMPED), "{mode:?} θ {theta}: {s:?}");
            }
        }
    }
}

/// Found by the property tests: robust mode in f32 with `damping_max` ≤ 1e-3 (or
/// any type with `damping_max = 0`) returned `Error::Singular` at an exact
/// singularity, because λ² fell below Cholesky's pivot tolerance. λ² is now raised
/// just above it: robust mode never reports `Singular`.
#[test]
fn robust_mode_is_never_singular_even_with_tiny_damping() {
    for lmax in [0.05, 0.01, 0.003, 0.001, 1e-4, 0.0] {
        for (name, q) in arm_cases() {
            let mut cfg = two_robot_fleet();
            cfg.robots[0].arms[0].q0 = q;
            cfg.robots[0].arms[0].mount = [0.0, 0.0];
            cfg.control.damping_max = lmax;
            let st = states_of(&cfg);
            for (i, r) in both(&cfg, &st).into_iter().enumerate() {
                assert!(r.is_ok(), "λ_max {lmax} {name} ({i}): {r:?}");
            }
        }
    }
}
