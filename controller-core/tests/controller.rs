//! The control laws through the public interface: eq. 8 realised exactly in paper
//! mode, the Lyapunov property of eq. 6, singularities, and every error path.
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::indexing_slicing,
    clippy::panic,
    clippy::needless_range_loop
)] // test code: index loops mirror the maths
mod common;
use comanip_core::formation::Points;
use comanip_core::robot::arm_kinematics;
use comanip_core::*;
use common::*;

fn states_of(cfg: &FleetConfig<f64>) -> Vec<RobotState<f64>> {
    cfg.robots().iter().map(RobotState::initial).collect()
}

/// End-effector velocities that a command produces, by finite differences of the
/// plant over a tiny step (independent of the controller's Jacobian).
fn ee_velocity(
    cfg: &FleetConfig<f64>,
    states: &[RobotState<f64>],
    cmds: &[RobotCommand<f64>],
) -> Points<f64> {
    let dt = 1e-7;
    let mut plant = Plant::new(*cfg, 1).unwrap();
    for (i, s) in states.iter().enumerate() {
        plant.set_state(i, *s).unwrap();
    }
    let mut h0 = [[0.0; 3]; MAX_EE];
    plant.ee_positions(&mut h0);
    plant.step(cmds, dt).unwrap();
    let mut h1 = [[0.0; 3]; MAX_EE];
    plant.ee_positions(&mut h1);
    let mut v = [[0.0; 3]; MAX_EE];
    for e in 0..MAX_EE {
        for ax in 0..3 {
            v[e][ax] = (h1[e][ax] - h0[e][ax]) / dt;
        }
    }
    v
}

#[test]
fn paper_mode_realises_eq8_exactly_including_dual_arm() {
    let mut cfg = FleetConfig::empty();
    let mut a = robot(Platform::Unicycle, 1);
    a.pose0 = [0.1, -0.7, 1.4];
    let mut b = robot(Platform::Omnidirectional, 2);
    b.pose0 = [-0.2, 0.6, 1.7];
    cfg.push_robot(a).unwrap();
    cfg.push_robot(b).unwrap();
    cfg.formation.shape[0] = [1.2, std::f64::consts::FRAC_PI_2, 0.0];
    cfg.formation.shape[1] = [0.7, 0.3, 0.05];
    cfg.trajectory = Trajectory::circle([0.0, 0.0, 0.55], 1.5, 40.0);
    cfg.control.mode = ControlMode::Paper;
    let mut ctl = Controller::new(cfg).unwrap();
    let states = states_of(&cfg);
    let mut out = Output::zero();
    let t = 3.0;
    ctl.step(t, &states, None, &mut out).unwrap();
    // The target of eq. 8, computed here from the formation layer's outputs.
    let mut xref = [[0.0; 3]; MAX_EE];
    let mut out2 = Output::zero();
    ctl.formation_law(t, &out.ee, None, &mut out2, &mut xref)
        .unwrap();
    let v = ee_velocity(&cfg, &states, &out.commands[..2]);
    for e in 0..3 {
        for ax in 0..3 {
            let target = xref[e][ax] + 0.5 * f64::tanh(1.0 * (out.ee_d[e][ax] - out.ee[e][ax]));
            assert!(
                (v[e][ax] - target).abs() < 1e-5,
                "ee {e} axis {ax}: {} vs {target}",
                v[e][ax]
            );
        }
    }
}

#[test]
fn lyapunov_never_increases_on_hold_with_exact_velocity_tracking() {
    // DESIGN §4 stability: plant realises ẋ_ref exactly, λ = 0, k3 = 0, constant reference.
    let mut cfg = FleetConfig::empty();
    for (i, p) in [
        Platform::Unicycle,
        Platform::CarLike,
        Platform::Omnidirectional,
    ]
    .into_iter()
    .enumerate()
    {
        let mut r = robot(p, 1);
        r.pose0 = [0.3 * i as f64, -0.5 + 0.6 * i as f64, 1.0];
        cfg.push_robot(r).unwrap();
    }
    cfg.formation.shape[0] = [1.0, 0.4, 0.1];
    cfg.formation.shape[1] = [0.8, -1.0, -0.1];
    cfg.trajectory = Trajectory::hold([0.5, 1.0, 0.6]);
    cfg.gains = Gains::uniform(0.5, 1.0, 0.0, 1.0);
    let mut ctl = Controller::new(cfg).unwrap();
    let m = cfg.n_ee();
    let mut h = [[0.0; 3]; MAX_EE];
    let mut out = Output::zero();
    ctl.step(0.0, &states_of(&cfg), None, &mut out).unwrap();
    h[..m].copy_from_slice(&out.ee[..m]);
    let v_of = |h: &Points<f64>| {
        let mut o = Output::zero();
        let mut x = [[0.0; 3]; MAX_EE];
        ctl.formation_law(0.0, h, None, &mut o, &mut x).unwrap();
        (o.lyapunov, x)
    };
    let (v0, _) = v_of(&h);
    assert!(v0 > 0.1, "the test must start off the formation (V = {v0})");
    let dt = 0.01;
    let mut v_prev = v0;
    for _ in 0..3000 {
        // RK4 of ḣ = ẋ_ref(h).
        let axpy = |h: &Points<f64>, k: f64, d: &Points<f64>| {
            let mut o = *h;
            for e in 0..m {
                for ax in 0..3 {
                    o[e][ax] += k * d[e][ax];
                }
            }
            o
        };
        let (_, k1) = v_of(&h);
        let (_, k2) = v_of(&axpy(&h, dt / 2.0, &k1));
        let (_, k3) = v_of(&axpy(&h, dt / 2.0, &k2));
        let (_, k4) = v_of(&axpy(&h, dt, &k3));
        for e in 0..m {
            for ax in 0..3 {
                h[e][ax] += dt / 6.0 * (k1[e][ax] + 2.0 * k2[e][ax] + 2.0 * k3[e][ax] + k4[e][ax]);
            }
        }
        let (v, _) = v_of(&h);
        assert!(v <= v_prev + 1e-15, "V increased: {v_prev} -> {v}");
        v_prev = v;
    }
    assert!(v_prev < 1e-12 * v0.max(1.0), "V did not converge: {v_prev}");
}

#[test]
fn stretched_arm_singularity_fails_in_paper_mode_and_is_damped_in_robust_mode() {
    let mut cfg = two_robot_fleet();
    // Arm 1 straight up: r = 0 and every z column vanishes, J Jᵀ loses rank.
    cfg.robots[0].arms[0].q0 = [0.0, std::f64::consts::FRAC_PI_2, 0.0, 0.0];
    cfg.control.mode = ControlMode::Paper;
    let states = states_of(&cfg);
    let mut out = Output::zero();
    out.commands[0].u = 9.0; // must be zeroed on error
    let r = Controller::new(cfg)
        .unwrap()
        .step(0.0, &states, None, &mut out);
    assert_eq!(r, Err(Error::Singular { robot: 0 }));
    assert!(out.commands.iter().all(|c| *c == RobotCommand::zero()));

    cfg.control.mode = ControlMode::Robust;
    let status = Controller::new(cfg)
        .unwrap()
        .step(0.0, &states, None, &mut out)
        .unwrap();
    assert!(status.has(Status::DAMPED));
    assert!(out.commands.iter().all(|c| c.is_finite()));
    let p = cfg.control;
    for c in &out.commands[..2] {
        assert!(c.u.abs() <= p.max_speed + 1e-12 && c.omega.abs() <= p.max_yaw_rate + 1e-12);
        assert!(c
            .dq
            .iter()
            .flatten()
            .all(|x| x.abs() <= p.max_joint_rate + 1e-12));
    }
}

#[test]
fn folded_arm_and_vertical_pair_stay_finite_in_robust_mode() {
    let mut cfg = two_robot_fleet();
    cfg.robots[1].arms[0].q0 = [0.0, 1.2, -2.9, 2.8]; // folded
    let mut ctl = Controller::new(cfg).unwrap();
    let mut out = Output::zero();
    let s = ctl.step(0.0, &states_of(&cfg), None, &mut out);
    assert!(s.is_ok(), "{s:?}");
    assert!(out.commands.iter().all(|c| c.is_finite()));
}

#[test]
fn car_like_at_standstill_asked_to_turn_is_clamped_and_bounded() {
    let mut cfg = FleetConfig::empty();
    let mut car = robot(Platform::CarLike, 1);
    car.pose0 = [0.0, 0.0, 0.0];
    let mut other = robot(Platform::Omnidirectional, 1);
    other.pose0 = [0.0, 1.2, 0.0];
    cfg.push_robot(car).unwrap();
    cfg.push_robot(other).unwrap();
    cfg.formation.shape[0] = [1.2, std::f64::consts::FRAC_PI_2, 0.0];
    cfg.formation.theta = ThetaMode::Fixed;
    // Desired: rotate the pair by 90° in place, a pure turn for the car.
    cfg.trajectory = Trajectory::hold([0.4, 0.6, 0.5]);
    cfg.formation.shape[0] = [1.2, 3.0, 0.0];
    // A cheap platform (low weight) makes the robust solve ask for a sharp turn too.
    cfg.control.platform_weight = 0.05;
    for mode in [ControlMode::Paper, ControlMode::Robust] {
        cfg.control.mode = mode;
        let mut ctl = Controller::new(cfg).unwrap();
        let mut out = Output::zero();
        let st = ctl.step(0.0, &states_of(&cfg), None, &mut out).unwrap();
        let c = out.commands[0];
        assert!(c.is_finite());
        assert!(c.delta.abs() <= 0.6 + 1e-12, "{mode:?}: delta {}", c.delta);
        assert!(
            (c.omega - c.u * c.delta.tan() / 0.5).abs() < 1e-12,
            "omega is what delta realises"
        );
        assert!(
            c.omega.abs() <= c.u.abs() * 0.6f64.tan() / 0.5 + 1e-12,
            "{mode:?}: yaw rate beyond the steering limit"
        );
        assert!(st.has(Status::STEER_CLAMPED), "{mode:?}: {st:?} {c:?}");
    }
}

#[test]
fn bad_inputs_are_typed_errors_with_zero_commands() {
    let cfg = two_robot_fleet();
    let mut ctl = Controller::new(cfg).unwrap();
    let good = states_of(&cfg);
    let mut out = Output::zero();
    let check = |r: Result<Status, Error>, want: Error, out: &Output<f64>| {
        assert_eq!(r, Err(want));
        assert!(out.commands.iter().all(|c| *c == RobotCommand::zero()));
    };
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut s = good.clone();
        s[1].q[0][2] = bad;
        out.commands[0].u = 1.0;
        check(ctl.step(0.0, &s, None, &mut out), Error::NonFinite, &out);
        let mut s = good.clone();
        s[0].pose[2] = bad;
        check(ctl.step(0.0, &s, None, &mut out), Error::NonFinite, &out);
        check(ctl.step(bad, &good, None, &mut out), Error::NonFinite, &out);
    }
    // Too few states.
    check(
        ctl.step(0.0, &good[..1], None, &mut out),
        Error::Count {
            expected: 2,
            given: 1,
        },
        &out,
    );
    // Two end-effectors stacked vertically: the forward map is undefined.
    let mut stacked = cfg;
    stacked.robots[1] = stacked.robots[0];
    stacked.robots[1].height = 0.8;
    let mut c2 = Controller::new(stacked).unwrap();
    check(
        c2.step(0.0, &states_of(&stacked), None, &mut out),
        Error::FormationUndefined { k: 0 },
        &out,
    );
    // External reference: missing, non-finite.
    let mut ext = cfg;
    ext.trajectory = Trajectory::external();
    let mut c3 = Controller::new(ext).unwrap();
    check(c3.step(0.0, &good, None, &mut out), Error::Reference, &out);
    let mut r = Reference::zero();
    r.zeta_d[2] = 0.55;
    r.zeta_d[3] = 1.2;
    assert!(c3.step(0.0, &good, Some(&r), &mut out).is_ok());
    r.zeta_d_dot[4] = f64::NAN;
    check(
        c3.step(0.0, &good, Some(&r), &mut out),
        Error::NonFinite,
        &out,
    );
}

#[test]
fn external_reference_equals_planner_reference() {
    let mut cfg = two_robot_fleet();
    cfg.trajectory = Trajectory::circle([0.0, 0.0, 0.55], 2.0, 60.0);
    let mut planned = Controller::new(cfg).unwrap();
    let mut ext = cfg;
    ext.trajectory = Trajectory::external();
    let mut external = Controller::new(ext).unwrap();
    let t = 7.3;
    let mut r = Reference::zero();
    comanip_core::planning::desired(
        &cfg.trajectory,
        &cfg.formation,
        2,
        t,
        &mut r.zeta_d,
        &mut r.zeta_d_dot,
    );
    let (mut a, mut b) = (Output::zero(), Output::zero());
    let s = states_of(&cfg);
    planned.step(t, &s, None, &mut a).unwrap();
    external.step(t, &s, Some(&r), &mut b).unwrap();
    assert_eq!(a.commands, b.commands);
}

#[test]
fn configuration_errors() {
    use ConfigError as E;
    let good = two_robot_fleet();
    assert_eq!(good.validate(), Ok(()));
    assert_eq!(FleetConfig::<f64>::empty().validate(), Err(E::NoRobots));
    let mut full = FleetConfig::<f64>::empty();
    for _ in 0..MAX_ROBOTS {
        full.push_robot(robot(Platform::Unicycle, 1)).unwrap();
    }
    assert_eq!(
        full.push_robot(robot(Platform::Unicycle, 1)),
        Err(E::TooManyRobots)
    );
    let mut c = good;
    c.robots[0].n_arms = 3;
    assert_eq!(c.validate(), Err(E::ArmCount { robot: 0 }));
    let mut c = good;
    c.n_robots = 1;
    assert_eq!(c.validate(), Err(E::TooFewEndEffectors));
    let mut c = good;
    c.robots[1].arms[0].links[2] = -0.1;
    assert_eq!(bad_at(&c), (ParamId::Links, Some(1), Some(0), Some(2)));
    let mut c = good;
    c.formation.shape[0][0] = 0.0;
    assert_eq!(bad_at(&c), (ParamId::FormationShape, None, None, Some(0)));
    let mut c = good;
    c.formation.shape[0][2] = 1.6;
    assert_eq!(bad_at(&c), (ParamId::FormationShape, None, None, Some(2)));
    let mut c = good;
    c.robots[0].platform = Platform::CarLike;
    c.robots[0].wheelbase = 0.0;
    assert_eq!(bad_at(&c), (ParamId::Wheelbase, Some(0), Some(0), None));
    c.robots[0].wheelbase = 0.5;
    c.robots[0].max_steer = 1.6;
    assert_eq!(bad_at(&c), (ParamId::MaxSteer, Some(0), Some(0), None));
    let mut c = good;
    c.gains.k1[3] = -1.0;
    assert_eq!(bad_at(&c), (ParamId::K1, None, None, Some(3)));
    let mut c = good;
    c.trajectory = Trajectory::circle([0.0; 3], 1.0, 0.0);
    assert_eq!(bad_at(&c), (ParamId::Period, None, None, None));
    let mut c = good;
    c.control.damping_threshold = 0.0;
    assert_eq!(bad_at(&c), (ParamId::DampingThreshold, None, None, None));
    let mut c = good;
    c.robots[0].pose0[1] = f64::NAN;
    assert_eq!(bad_at(&c), (ParamId::Pose0, Some(0), Some(0), Some(1)));
    assert!(c.validate().unwrap_err().is_non_finite());
    assert!(Controller::new(c).is_err());
    // A controller refuses a retune that would be invalid and stays unchanged.
    let mut ctl = Controller::new(good).unwrap();
    let mut bad = good;
    bad.gains.k2[0] = f64::NAN;
    assert!(matches!(ctl.retune(&bad), Err(E::Value { at, .. }) if at.param == ParamId::K2));
    assert_eq!(ctl.config(), &good);
}

#[test]
fn plant_rejects_bad_steps_and_keeps_its_state() {
    let cfg = two_robot_fleet();
    let mut plant = Plant::new(cfg, 2).unwrap();
    let before = plant.states().to_vec();
    let cmds = [RobotCommand::zero(); 2];
    assert_eq!(plant.step(&cmds, 0.0), Err(Error::StepSize));
    assert_eq!(plant.step(&cmds, -0.01), Err(Error::StepSize));
    assert_eq!(plant.step(&cmds, f64::NAN), Err(Error::StepSize));
    let mut bad = cmds;
    bad[1].dq[0][1] = f64::INFINITY;
    assert_eq!(plant.step(&bad, 0.01), Err(Error::NonFinite));
    assert_eq!(
        plant.step(&cmds[..1], 0.01),
        Err(Error::Count {
            expected: 2,
            given: 1
        })
    );
    assert_eq!(
        plant.set_state(2, before[0]),
        Err(Error::NoSuchRobot { robot: 2 })
    );
    assert_eq!(plant.states(), &before[..]);
}

#[test]
fn plant_rk4_matches_the_closed_form_of_a_constant_turn() {
    // Unicycle with constant (u, ω): an arc of radius u/ω.
    let mut cfg = two_robot_fleet();
    cfg.robots[0].pose0 = [0.0, 0.0, 0.0];
    let mut plant = Plant::new(cfg, 4).unwrap();
    let mut cmds = [RobotCommand::zero(); 2];
    cmds[0].u = 0.5;
    cmds[0].omega = 0.25;
    cmds[0].dq[0] = [0.1, -0.2, 0.05, 0.0];
    for _ in 0..100 {
        plant.step(&cmds, 0.1).unwrap();
    }
    let t: f64 = 10.0;
    let s = plant.states()[0];
    let rr = 0.5 / 0.25;
    assert!((s.pose[0] - rr * (0.25 * t).sin()).abs() < 1e-9);
    assert!((s.pose[1] - rr * (1.0 - (0.25 * t).cos())).abs() < 1e-9);
    assert!((s.pose[2] - 0.25 * t).abs() < 1e-12);
    assert!((s.q[0][1] - (Q0[1] - 0.2 * t)).abs() < 1e-12);
    // The plant's end-effectors are the forward kinematics of its state.
    let mut h = [[0.0; 3]; MAX_EE];
    plant.ee_positions(&mut h);
    let k = arm_kinematics(
        cfg.robots[0].height,
        &cfg.robots[0].arms[0],
        &s.pose,
        &s.q[0],
    );
    assert_eq!(h[0], k.h);
}

#[test]
fn car_like_plant_integrates_u_and_delta() {
    let mut cfg = two_robot_fleet();
    cfg.robots[0].platform = Platform::CarLike;
    cfg.robots[0].wheelbase = 0.5;
    cfg.robots[0].max_steer = 0.6;
    cfg.robots[0].pose0 = [0.0, 0.0, 0.0];
    let mut plant = Plant::new(cfg, 1).unwrap();
    let mut cmds = [RobotCommand::zero(); 2];
    cmds[0].u = 0.4;
    cmds[0].delta = 0.3;
    cmds[0].omega = 99.0; // ignored by a car-like plant
    for _ in 0..100 {
        plant.step(&cmds, 0.05).unwrap();
    }
    let w = 0.4 * 0.3f64.tan() / 0.5;
    assert!((plant.states()[0].pose[2] - w * 5.0).abs() < 1e-12);
}

/// Where `validate` says a value is out of range: (row, robot, arm, component).
fn bad_at(c: &FleetConfig<f64>) -> (ParamId, Option<usize>, Option<usize>, Option<usize>) {
    match c.validate() {
        Err(ConfigError::Value { at, .. }) => (at.param, at.robot, at.arm, at.index),
        other => panic!("expected a value error, got {other:?}"),
    }
}

/// A state held inside a caller's own record (as the C API's measurement holds it).
#[derive(Clone, Copy)]
struct Measured {
    _timestamp: f64,
    state: RobotState<f64>,
}

impl AsRef<RobotState<f64>> for Measured {
    fn as_ref(&self) -> &RobotState<f64> {
        &self.state
    }
}

/// A caller's command record, made from the core's.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Sent(RobotCommand<f64>);

impl From<RobotCommand<f64>> for Sent {
    fn from(c: RobotCommand<f64>) -> Self {
        Sent(c)
    }
}

/// `step_with_period_into`: states read from the caller's records, commands written to
/// the caller's (uninitialised) slots; the same step as `step_with_period`.
#[test]
fn states_and_commands_in_the_callers_records_give_the_same_step() {
    use std::mem::MaybeUninit;
    let mut cfg = two_robot_fleet();
    cfg.control.mode = ControlMode::Robust;
    cfg.robots[0].max_accel = 1.0;
    let st = states_of(&cfg);
    let records: Vec<Measured> = st
        .iter()
        .map(|&state| Measured {
            _timestamp: 0.0,
            state,
        })
        .collect();
    let (mut a, mut b) = (Controller::new(cfg).unwrap(), Controller::new(cfg).unwrap());
    let (mut out_a, mut out_b) = (Output::zero(), Output::zero());
    let mut slots = [MaybeUninit::<Sent>::uninit(); 3];
    for (t, dt) in [(0.0, 0.01), (0.01, 0.01), (0.03, 0.02)] {
        let sa = a.step_with_period(t, dt, &st, None, &mut out_a).unwrap();
        let sb = b
            .step_with_period_into(t, dt, &records, None, &mut out_b, &mut slots[..])
            .unwrap();
        assert_eq!(sa, sb);
        for (i, slot) in slots.iter().take(2).enumerate() {
            // SAFETY: the step wrote the fleet's two slots.
            assert_eq!(unsafe { slot.assume_init() }, Sent(out_a.commands[i]));
        }
        assert_ne!(out_a.commands[0], RobotCommand::zero());
        assert_eq!(
            out_b.commands,
            [RobotCommand::zero(); MAX_ROBOTS],
            "not written"
        );
        assert_eq!((out_a.ee, out_a.zeta), (out_b.ee, out_b.zeta));
        assert_eq!(out_a.robot_status, out_b.robot_status);
        assert_eq!(a.history(), b.history());
    }
    // an error: the fleet's slots are zero too, and the stop is remembered
    let mut bad = records.clone();
    bad[1].state.pose[0] = f64::NAN;
    assert_eq!(
        b.step_with_period_into(0.05, 0.02, &bad, None, &mut out_b, &mut slots[..]),
        Err(Error::NonFinite)
    );
    for slot in slots.iter().take(2) {
        // SAFETY: the failed step wrote zero to the fleet's two slots.
        assert_eq!(unsafe { slot.assume_init() }, Sent(RobotCommand::zero()));
    }
    assert_eq!(b.history().commands[0], RobotCommand::zero());
}

/// `steps` closed-loop periods of a controller with every shape and one with
/// `SHAPES` only, each driving its own plant: the same outputs, bit for bit.
fn same_closed_loop<const SHAPES: u8>(cfg: FleetConfig<f64>, steps: usize) {
    let mut all = Controller::new(cfg).unwrap();
    let mut some = Controller::<f64, SHAPES>::with_shapes(cfg).unwrap();
    let (mut pa, mut ps) = (Plant::new(cfg, 1).unwrap(), Plant::new(cfg, 1).unwrap());
    let (mut oa, mut os) = (Output::zero(), Output::zero());
    let dt = cfg.simulation.step;
    for k in 0..steps {
        let t = k as f64 * dt;
        let sa = all.step(t, pa.states(), None, &mut oa).unwrap();
        let ss = some.step(t, ps.states(), None, &mut os).unwrap();
        assert_eq!((sa, oa), (ss, os), "step {k}");
        pa.step(&oa.commands, dt).unwrap();
        ps.step(&os.commands, dt).unwrap();
    }
    assert_ne!(oa.commands[0], RobotCommand::zero());
}

/// A controller built with a fleet's shapes only steps as one with every shape, in
/// both modes, and so does one with the three-input solves only, which serve the
/// two-input robots as well; one with no solve for a robot refuses the fleet, naming
/// the robot, and its in-place form leaves the slot as it was.
#[test]
fn a_controller_with_the_fleets_shapes_only_is_the_same_controller() {
    use comanip_core::kinematic::shapes;
    use std::mem::MaybeUninit;
    let mut one_arm = two_robot_fleet();
    let mut car = robot(Platform::CarLike, 1);
    car.pose0 = [0.6, 0.0, 1.0];
    one_arm.push_robot(car).unwrap();
    one_arm.formation.shape[1] = [1.0, 0.4, 0.0];
    one_arm.trajectory.kind = TrajectoryKind::Circle;
    let mut dual = FleetConfig::empty();
    for (p, y) in [(Platform::CarLike, -0.6), (Platform::Omnidirectional, 0.6)] {
        let mut r = robot(p, 2);
        r.pose0 = [0.0, y, std::f64::consts::FRAC_PI_2];
        dual.push_robot(r).unwrap();
    }
    for k in 0..3 {
        dual.formation.shape[k] = [0.4, 0.3 * k as f64, 0.0];
    }
    dual.trajectory = Trajectory::hold([0.2, 0.0, 0.6]);
    assert_eq!(shapes::of_fleet(&one_arm), shapes::ONE_ARM);
    let two_arms = shapes::TWO_INPUTS_TWO_ARMS | shapes::THREE_INPUTS_TWO_ARMS;
    assert_eq!(shapes::of_fleet(&dual), two_arms);
    for mode in [ControlMode::Paper, ControlMode::Robust] {
        one_arm.control.mode = mode;
        dual.control.mode = mode;
        same_closed_loop::<{ shapes::ONE_ARM }>(one_arm, 300);
        same_closed_loop::<{ shapes::TWO_INPUTS_TWO_ARMS | shapes::THREE_INPUTS_TWO_ARMS }>(
            dual, 300,
        );
        // the three-input solves serve the two-input robots too (a zero last column)
        same_closed_loop::<{ shapes::THREE_INPUTS_ONE_ARM }>(one_arm, 300);
        same_closed_loop::<{ shapes::THREE_INPUTS_TWO_ARMS }>(dual, 300);
    }

    let err = Controller::<f64, { shapes::ONE_ARM }>::with_shapes(dual).unwrap_err();
    let refused = ConfigError::ShapeNotBuilt {
        robot: 0,
        platform: Platform::CarLike,
        arms: 2,
    };
    assert_eq!(err, refused);
    assert_eq!(
        err.to_string(),
        "robot[1]: the controller was built without the solve for its shape (car-like, 2 arms)"
    );
    // the first robot no carried solve serves: a two-input solve has no column for
    // an omnidirectional platform's third input
    let two_inputs = Controller::<f64, { shapes::TWO_INPUTS_ONE_ARM }>::with_shapes(one_arm);
    assert_eq!(
        two_inputs.unwrap_err(),
        ConfigError::ShapeNotBuilt {
            robot: 1,
            platform: Platform::Omnidirectional,
            arms: 1
        }
    );
    let built = Controller::<f64, { shapes::ONE_ARM }>::with_shapes(one_arm).unwrap();
    let mut slot = MaybeUninit::new(built);
    assert_eq!(
        Controller::with_shapes_in(&mut slot, &dual).unwrap_err(),
        refused
    );
    // SAFETY: the slot was initialised above and the refusal did not write it.
    assert_eq!(unsafe { slot.assume_init() }, built);
}
