//! The fleet's fixed-size configuration and the parameter table it is declared from
//! (DESIGN §6): one row per parameter — fleet-file key, shape, unit, default, valid
//! range, description, tunable or fixed, FMU exposure. The `schema!` macro turns the
//! rows into the section structs ([`Trajectory`], [`FormationConfig`], [`Gains`],
//! [`ControlConfig`], [`SimulationConfig`], [`RobotConfig`], [`ArmConfig`]), the
//! [`ParamId`] enum and the [`PARAMS`] table. Adding a parameter is one row here plus
//! its use in a law; the loader, [`FleetConfig::validate`], the FMUs, the C API and the
//! JSON export pick it up from the table.

use crate::fields::{FieldMut, FieldRef};
use crate::kinds::{ControlMode, Platform, ThetaMode, TrajectoryKind, Weighting};
use crate::scalar::Real;
use crate::schema::{schema, DefaultRule, Extent, Fmu, Range, Section, Shape, Unit, When};
use core::fmt;

/// Maximum number of robots in one fleet.
pub const MAX_ROBOTS: usize = 16;
/// Maximum number of arms on one robot.
pub const MAX_ARMS: usize = 2;
/// Joints per arm (the paper's 4-DOF anthropomorphic arm).
pub const JOINTS: usize = 4;
/// Maximum number of end-effectors `M` in one fleet.
pub const MAX_EE: usize = 16;
/// Maximum length `3M` of the formation vector ζ.
pub const MAX_ZETA: usize = 3 * MAX_EE;
/// Maximum number of shape triples `M − 1`.
pub const MAX_SHAPES: usize = MAX_EE - 1;

const PERIODIC: When = When::Trajectory(&[TrajectoryKind::Circle, TrajectoryKind::FigureEight]);
const PLANNED: When = When::Trajectory(&[
    TrajectoryKind::Hold,
    TrajectoryKind::Line,
    TrajectoryKind::Circle,
    TrajectoryKind::FigureEight,
]);
const CAR: When = When::Platform(Platform::CarLike);
const POS: &[Range] = &[Range::POSITIVE];
const NON_NEG: &[Range] = &[Range::NON_NEGATIVE];
const LIMIT: &[Range] = &[Range::POSITIVE_OR_INF];
const SHAPE_RANGES: &[Range] = &[Range::POSITIVE, Range::FINITE, Range::ELEVATION];

schema! {
    /// Trajectory of the point of interest (DESIGN §5).
    section Trajectory (Trajectory) {
        kind: TrajectoryKind => TrajectoryKind {
            key: "kind", desc: "Trajectory kind of the point of interest",
            shape: Shape::Choice(&TrajectoryKind::CHOICES), default: DefaultRule::Choice(0),
        },
        center: [T; 3] => Center {
            key: "center", desc: "Center (hold, circle, figure-eight) or start point (line) of the point of interest, m; its z is the carrying height",
            shape: Shape::Array(3), unit: Unit::One("m"), default: DefaultRule::Num(0.0),
            tunable: true, when: PLANNED, fmu: Fmu::Controller,
        },
        velocity: [T; 3] => Velocity {
            key: "velocity", desc: "Velocity of the point of interest on a line, m/s",
            shape: Shape::Array(3), unit: Unit::One("m/s"), default: DefaultRule::Num(0.0),
            tunable: true, when: When::Trajectory(&[TrajectoryKind::Line]), fmu: Fmu::Controller,
        },
        radius: T => Radius {
            key: "radius", desc: "Radius R of the circle or figure-eight, m",
            unit: Unit::One("m"), default: DefaultRule::Num(1.0), range: NON_NEG,
            tunable: true, when: PERIODIC, fmu: Fmu::Controller,
        },
        period: T => Period {
            key: "period", desc: "Time per lap of the circle or figure-eight, s",
            unit: Unit::One("s"), default: DefaultRule::Num(60.0), range: POS,
            tunable: true, when: PERIODIC, fmu: Fmu::Controller,
        },
    }
    extra {}

    /// The formation's desired shape and weighting (DESIGN §3, §5).
    section FormationConfig (Formation) {
        weighting: Weighting => Weighting {
            key: "weighting", desc: "Weighting of the formation chain: midpoint (alpha = 1/2) or centroid (alpha_k = 1/(k+1))",
            shape: Shape::Choice(&Weighting::CHOICES), default: DefaultRule::Choice(0),
        },
        theta: ThetaMode => Theta {
            key: "theta", desc: "Desired theta_k: fixed (the shape's theta_k) or tangent (path heading + shape theta_k)",
            shape: Shape::Choice(&ThetaMode::CHOICES), default: DefaultRule::Choice(1), tunable: true,
        },
        shape: [[T; 3]; MAX_SHAPES] => FormationShape {
            key: "shape", desc: "Desired shape (d_k m, theta_k or theta offset rad, phi_k rad) for k = 1..M-1",
            shape: Shape::Shapes, unit: Unit::Cycle(&["m", "rad", "rad"]), range: SHAPE_RANGES,
            tunable: true, fmu: Fmu::Controller,
        },
    }
    extra {}

    /// Gains of eqs. 7–8 (DESIGN §4.2, §4.3); all entries ≥ 0.
    section Gains (Gains) {
        k1: [T; MAX_ZETA] => K1 {
            key: "k1", desc: "K1 of the formation law: cap of the corrective formation velocity, per zeta component",
            shape: Shape::PerZeta, unit: Unit::Zeta { length: "m/s", angle: "rad/s" },
            default: DefaultRule::Num(0.5), range: NON_NEG, tunable: true, fmu: Fmu::Controller,
        },
        k2: [T; MAX_ZETA] => K2 {
            key: "k2", desc: "K2 of the formation law: slope of the formation correction, per zeta component",
            shape: Shape::PerZeta, unit: Unit::Zeta { length: "1/m", angle: "1/rad" },
            default: DefaultRule::Num(1.0), range: NON_NEG, tunable: true, fmu: Fmu::Controller,
        },
        k3: [T; 3] => K3 {
            key: "k3", desc: "k3 of the kinematic law: cap of the end-effector position correction, per axis x, y, z",
            shape: Shape::PerAxis, unit: Unit::One("m/s"),
            default: DefaultRule::Num(0.5), range: NON_NEG, tunable: true, fmu: Fmu::Controller,
        },
        k4: [T; 3] => K4 {
            key: "k4", desc: "k4 of the kinematic law: slope of the end-effector position correction, per axis x, y, z",
            shape: Shape::PerAxis, unit: Unit::One("1/m"),
            default: DefaultRule::Num(1.0), range: NON_NEG, tunable: true, fmu: Fmu::Controller,
        },
    }
    extra {}

    /// Control mode and the parameters of the robust mode (DESIGN §4.5).
    section ControlConfig (Control) {
        mode: ControlMode => Mode {
            key: "mode", desc: "Control mode: paper (the law as published) or robust",
            shape: Shape::Choice(&ControlMode::CHOICES), default: DefaultRule::Choice(1),
        },
        platform_weight: T => PlatformWeight {
            key: "platform_weight", desc: "Robust mode: weight of each platform input in W",
            default: DefaultRule::Num(5.0), range: POS, tunable: true, fmu: Fmu::Controller,
        },
        joint_weight: T => JointWeight {
            key: "joint_weight", desc: "Robust mode: weight of each joint in W",
            default: DefaultRule::Num(1.0), range: POS, tunable: true, fmu: Fmu::Controller,
        },
        damping_threshold: T => DampingThreshold {
            key: "damping_threshold", desc: "Robust mode: epsilon, damping starts when sigma_min(J W^-1/2) < epsilon",
            default: DefaultRule::Num(0.05), range: POS, tunable: true, fmu: Fmu::Controller,
        },
        damping_max: T => DampingMax {
            key: "damping_max", desc: "Robust mode: lambda_max, the damping at sigma_min = 0",
            default: DefaultRule::Num(0.05), range: NON_NEG, tunable: true, fmu: Fmu::Controller,
        },
        posture_gain: T => PostureGain {
            key: "posture_gain", desc: "Robust mode: gain of the joint-centring term nu_q = k (q_nominal - q), 1/s",
            unit: Unit::One("1/s"), default: DefaultRule::Num(1.0), range: NON_NEG, tunable: true, fmu: Fmu::Controller,
        },
        base_heading_gain: T => BaseHeadingGain {
            key: "base_heading_gain", desc: "Robust mode: gain of the base-follows-end-effector heading term nu_omega = k a, 1/s",
            unit: Unit::One("1/s"), default: DefaultRule::Num(2.0), range: NON_NEG, tunable: true, fmu: Fmu::Controller,
        },
        base_reach_gain: T => BaseReachGain {
            key: "base_reach_gain", desc: "Robust mode: gain of the base-follows-end-effector reach term, 1/s",
            unit: Unit::One("1/s"), default: DefaultRule::Num(1.0), range: NON_NEG, tunable: true, fmu: Fmu::Controller,
        },
        dual_arm_gain: T => DualArmGain {
            key: "dual_arm_gain", desc: "Robust mode: gain of the dual-arm term that keeps the end-effector pair parallel to the mount pair, 1/s",
            unit: Unit::One("1/s"), default: DefaultRule::Same("base_heading_gain"), range: NON_NEG, tunable: true, fmu: Fmu::Controller,
        },
        limit_gain: T => LimitGain {
            key: "limit_gain", desc: "Robust mode: gain of the null-space term that moves a joint back from within limit_margin of a range bound, 1/s",
            unit: Unit::One("1/s"), default: DefaultRule::Num(2.0), range: NON_NEG, tunable: true, fmu: Fmu::Controller,
        },
        limit_margin: T => LimitMargin {
            key: "limit_margin", desc: "Robust mode: distance from a joint's range bound within which the null-space term moves it back, rad",
            unit: Unit::One("rad"), default: DefaultRule::Num(0.1), range: NON_NEG, tunable: true, fmu: Fmu::Controller,
        },
        max_speed: T => MaxSpeed {
            key: "max_speed", desc: "Robust mode: platform speed limit |u|, |u_lat|, m/s",
            unit: Unit::One("m/s"), default: DefaultRule::Num(1.5), range: POS, tunable: true, fmu: Fmu::Controller,
        },
        max_yaw_rate: T => MaxYawRate {
            key: "max_yaw_rate", desc: "Robust mode: platform yaw-rate limit |omega|, rad/s",
            unit: Unit::One("rad/s"), default: DefaultRule::Num(3.0), range: POS, tunable: true, fmu: Fmu::Controller,
        },
        max_joint_rate: T => MaxJointRate {
            key: "max_joint_rate", desc: "Robust mode: joint-rate limit |dq|, rad/s",
            unit: Unit::One("rad/s"), default: DefaultRule::Num(3.0), range: POS, tunable: true, fmu: Fmu::Controller,
        },
        reference_timeout: T => ReferenceTimeout {
            key: "reference_timeout", desc: "Decentralized: a robot controller whose newest formation reference is older than this brings its robot to a stop until a fresh one arrives, s (inf: never)",
            unit: Unit::One("s"), default: DefaultRule::Num(0.25), range: &[Range::POSITIVE_OR_INF], tunable: true, fmu: Fmu::Controller,
        },
        max_measurement_age: T => MaxMeasurementAge {
            key: "max_measurement_age", desc: "C API watchdog: a measurement older than this (step time minus its timestamp) halts the controller, s (inf: off)",
            unit: Unit::One("s"), default: DefaultRule::Num(0.1), range: &[Range::POSITIVE_OR_INF],
        },
    }
    extra {}

    /// Closed-loop simulation settings (DESIGN §4.7).
    section SimulationConfig (Simulation) {
        step: T => Step {
            key: "step", desc: "Control period Delta t of the closed loop (the FMUs' default step), s",
            unit: Unit::One("s"), default: DefaultRule::Num(0.01), range: POS,
        },
        duration: T => Duration {
            key: "duration", desc: "Simulated duration of the closed loop (the FMUs' default stop time), s",
            unit: Unit::One("s"), default: DefaultRule::Laps { laps: 3.0, min: 60.0 }, range: POS,
        },
    }
    extra {}

    /// One mobile manipulator (DESIGN §1, §2).
    section RobotConfig (Robot) {
        platform: Platform => Platform {
            key: "platform", desc: "Platform kind",
            shape: Shape::Choice(&Platform::CHOICES), default: DefaultRule::Required,
        },
        height: T => Height {
            key: "height", desc: "Height h_alt of the arm bases above the ground, m",
            unit: Unit::One("m"), default: DefaultRule::Num(0.0), range: NON_NEG, fmu: Fmu::Plant,
        },
        pose0: [T; 3] => Pose0 {
            key: "pose", desc: "Initial platform pose (x m, y m, psi rad) of the plant",
            shape: Shape::Array(3), unit: Unit::Cycle(&["m", "m", "rad"]), default: DefaultRule::Num(0.0),
            fmu: Fmu::Plant, fmu_key: Some("x0,y0,psi0"),
        },
        wheelbase: T => Wheelbase {
            key: "wheelbase", desc: "Car-like wheelbase L (rear axle to front axle), m",
            unit: Unit::One("m"), range: &[Range::WHEELBASE], when: CAR, fmu: Fmu::Plant,
        },
        max_steer: T => MaxSteer {
            key: "max_steer", desc: "Car-like steering limit delta_max, rad, in (0, pi/2)",
            unit: Unit::One("rad"), range: &[Range::STEER], when: CAR, fmu: Fmu::Plant,
        },
        max_speed: T => RobotMaxSpeed {
            key: "max_speed", desc: "Robust mode: speed limit |u|, |u_lat| of this robot, m/s (inf: the control section's max_speed applies)",
            unit: Unit::One("m/s"), default: DefaultRule::Num(f64::INFINITY), range: LIMIT, tunable: true, fmu: Fmu::Controller,
        },
        max_yaw_rate: T => RobotMaxYawRate {
            key: "max_yaw_rate", desc: "Robust mode: yaw-rate limit |omega| of this robot, rad/s (inf: the control section's max_yaw_rate applies)",
            unit: Unit::One("rad/s"), default: DefaultRule::Num(f64::INFINITY), range: LIMIT, tunable: true, fmu: Fmu::Controller,
        },
        max_accel: T => MaxAccel {
            key: "max_accel", desc: "Robust mode: acceleration limit |du/dt|, |du_lat/dt| of the platform, m/s^2 (inf: none)",
            unit: Unit::One("m/s2"), default: DefaultRule::Num(f64::INFINITY), range: LIMIT, tunable: true, fmu: Fmu::Controller,
        },
        max_yaw_accel: T => MaxYawAccel {
            key: "max_yaw_accel", desc: "Robust mode: yaw acceleration limit |d omega/dt| of the platform, rad/s^2 (inf: none)",
            unit: Unit::One("rad/s2"), default: DefaultRule::Num(f64::INFINITY), range: LIMIT, tunable: true, fmu: Fmu::Controller,
        },
        max_steer_rate: T => MaxSteerRate {
            key: "max_steer_rate", desc: "Robust mode: steering-rate limit |d delta/dt| of a car-like platform, rad/s (inf: none)",
            unit: Unit::One("rad/s"), default: DefaultRule::Num(f64::INFINITY), range: LIMIT, tunable: true, when: CAR, fmu: Fmu::Controller,
        },
    }
    extra {
        /// Number of arms (1 or 2).
        n_arms: usize = 1,
        /// Arms; entries past `n_arms` are ignored.
        arms: [ArmConfig<T>; MAX_ARMS] = [ArmConfig::default(); MAX_ARMS],
    }

    /// One 4-DOF arm (DESIGN §1, §2).
    section ArmConfig (Arm) {
        mount: [T; 2] => Mount {
            key: "mount", desc: "Mount point (mx, my) of the arm in the platform frame (x forward, y left), m",
            shape: Shape::Array(2), unit: Unit::One("m"), default: DefaultRule::Num(0.0), fmu: Fmu::Plant,
        },
        links: [T; 4] => Links {
            key: "links", desc: "Link lengths l1 (vertical) .. l4, m",
            shape: Shape::Array(4), unit: Unit::One("m"), range: NON_NEG, fmu: Fmu::Plant,
        },
        q0: [T; 4] => Q0 {
            key: "q", desc: "Initial joints q1 (yaw) .. q4 of the plant, rad",
            shape: Shape::Array(4), unit: Unit::One("rad"), default: DefaultRule::Num(0.0),
            fmu: Fmu::Plant, fmu_key: Some("q0"),
        },
        q_nominal: [T; 4] => QNominal {
            key: "q_nominal", desc: "Robust mode: nominal posture of the joint-centring term, rad",
            shape: Shape::Array(4), unit: Unit::One("rad"), default: DefaultRule::Same("q"),
        },
        q_min: [T; 4] => QMin {
            key: "q_min", desc: "Robust mode: lower bound of each joint q1..q4, rad (-inf: none)",
            shape: Shape::Array(4), unit: Unit::One("rad"), default: DefaultRule::Num(f64::NEG_INFINITY),
            range: &[Range::BOUND], tunable: true, fmu: Fmu::Controller,
        },
        q_max: [T; 4] => QMax {
            key: "q_max", desc: "Robust mode: upper bound of each joint q1..q4, rad (inf: none)",
            shape: Shape::Array(4), unit: Unit::One("rad"), default: DefaultRule::Num(f64::INFINITY),
            range: &[Range::BOUND], tunable: true, fmu: Fmu::Controller,
        },
        dq_max: [T; 4] => DqMax {
            key: "dq_max", desc: "Robust mode: rate limit |dq| of each joint, rad/s (inf: the control section's max_joint_rate applies)",
            shape: Shape::Array(4), unit: Unit::One("rad/s"), default: DefaultRule::Num(f64::INFINITY),
            range: LIMIT, tunable: true, fmu: Fmu::Controller,
        },
        ddq_max: [T; 4] => DdqMax {
            key: "ddq_max", desc: "Robust mode: acceleration limit |d dq/dt| of each joint, rad/s^2 (inf: none)",
            shape: Shape::Array(4), unit: Unit::One("rad/s2"), default: DefaultRule::Num(f64::INFINITY),
            range: LIMIT, tunable: true, fmu: Fmu::Controller,
        },
        reach: T => Reach {
            key: "reach", desc: "Robust mode: nominal horizontal reach from the mount point of the base-follows-end-effector term, m",
            unit: Unit::One("m"), default: DefaultRule::Reach, range: NON_NEG,
        },
    }
    extra {}
}

/// String-valued keys of the fleet file (names; not part of the core's configuration).
pub const NAME_KEYS: [(&str, &str); 2] = [
    ("", "name: name of the fleet (default: the file stem)"),
    ("robot", "name: name of the robot (default: r<i>)"),
];

/// Everything the controller and the plant need to know about a fleet.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FleetConfig<T> {
    /// Number of robots (1..=[`MAX_ROBOTS`]).
    pub n_robots: usize,
    /// Robots; entries past `n_robots` are ignored.
    pub robots: [RobotConfig<T>; MAX_ROBOTS],
    /// Desired trajectory of the point of interest.
    pub trajectory: Trajectory<T>,
    /// Desired formation.
    pub formation: FormationConfig<T>,
    /// Gains.
    pub gains: Gains<T>,
    /// Control mode and robust-mode parameters.
    pub control: ControlConfig<T>,
    /// Closed-loop simulation settings.
    pub simulation: SimulationConfig<T>,
}

/// A parameter component's place in a fleet: which row, robot, arm and component.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct At {
    /// The row.
    pub param: ParamId,
    /// 0-based robot (robot and arm sections).
    pub robot: Option<usize>,
    /// 0-based arm (arm section).
    pub arm: Option<usize>,
    /// 0-based component (`None`: a scalar, or the whole list).
    pub index: Option<usize>,
}

impl At {
    /// A fleet-level parameter as a whole.
    pub const fn fleet(param: ParamId) -> At {
        At {
            param,
            robot: None,
            arm: None,
            index: None,
        }
    }
    /// A parameter of robot `robot` (and arm `arm` for arm parameters), as a whole.
    pub const fn of(param: ParamId, robot: usize, arm: usize) -> At {
        At {
            param,
            robot: Some(robot),
            arm: Some(arm),
            index: None,
        }
    }
}

/// The fleet-file key of a place, 1-based: `robot[2].arm[1].links[3]`,
/// `formation.shape[2] (phi)`, `control.max_speed`.
impl fmt::Display for At {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let p = self.param.row();
        match (p.section, self.robot, self.arm) {
            (Section::Robot, Some(i), _) => write!(f, "robot[{}].{}", i + 1, p.key)?,
            (Section::Arm, Some(i), Some(j)) => {
                write!(f, "robot[{}].arm[{}].{}", i + 1, j + 1, p.key)?
            }
            (s, _, _) => write!(f, "{}.{}", s.name(), p.key)?,
        }
        match (p.shape, self.index) {
            (Shape::Shapes, Some(c)) => {
                let what = ["d", "theta", "phi"].get(c % 3).copied().unwrap_or("");
                write!(f, "[{}] ({what})", c / 3 + 1)
            }
            (_, Some(c)) => write!(f, "[{}]", c + 1),
            (_, None) => Ok(()),
        }
    }
}

/// A configuration the controller or plant refuses ([`FleetConfig::validate`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ConfigError {
    /// The fleet has no robots.
    NoRobots,
    /// More robots than [`MAX_ROBOTS`].
    TooManyRobots,
    /// A robot index past the fleet's robots (a robot controller for robot `robot`).
    NoSuchRobot {
        /// The 0-based index asked for.
        robot: usize,
    },
    /// A robot has no arm or more than [`MAX_ARMS`].
    ArmCount {
        /// 0-based robot index.
        robot: usize,
    },
    /// Fewer than two end-effectors in the fleet.
    TooFewEndEffectors,
    /// More end-effectors than [`MAX_EE`].
    TooManyEndEffectors,
    /// A value outside its row's range (NaN, or ±∞ where not allowed, included).
    Value {
        /// Where.
        at: At,
        /// The value refused.
        value: f64,
    },
    /// A joint whose lower bound is above its upper bound (`q_min[k] > q_max[k]`).
    JointRange {
        /// 0-based robot index.
        robot: usize,
        /// 0-based arm index.
        arm: usize,
        /// 0-based joint index.
        joint: usize,
    },
    /// An initial joint (`q`) outside its range `[q_min, q_max]`.
    InitialJoint {
        /// 0-based robot index.
        robot: usize,
        /// 0-based arm index.
        arm: usize,
        /// 0-based joint index.
        joint: usize,
        /// The initial value, rad.
        value: f64,
    },
    /// An arm whose links l2 + l3 + l4 have no length: no horizontal reach at all.
    NoReach {
        /// 0-based robot index.
        robot: usize,
        /// 0-based arm index.
        arm: usize,
    },
    /// A robot whose shape the controller was built without
    /// ([`crate::kinematic::shapes`]).
    ShapeNotBuilt {
        /// 0-based robot index.
        robot: usize,
        /// Its platform.
        platform: Platform,
        /// Its arm count.
        arms: usize,
    },
}

impl ConfigError {
    /// The fleet-file key the error is about (`robot[2].arm[1].links[3]`, `robot`).
    pub fn key(&self) -> impl fmt::Display + '_ {
        Key(self)
    }
    /// What is wrong, without the key (`must be >= 0, got -0.1`).
    pub fn problem(&self) -> impl fmt::Display + '_ {
        Problem(self)
    }
    /// True for a NaN or infinite value that its row does not allow.
    pub fn is_non_finite(&self) -> bool {
        match self {
            ConfigError::Value { at, value } => {
                value.is_nan() || (value.is_infinite() && !at.param.rule().range_of(0).infinite)
            }
            _ => false,
        }
    }
}

struct Key<'a>(&'a ConfigError);
struct Problem<'a>(&'a ConfigError);

impl fmt::Display for Key<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use ConfigError as E;
        match *self.0 {
            E::ArmCount { robot } => write!(f, "robot[{}].arm", robot + 1),
            E::Value { at, .. } => write!(f, "{at}"),
            E::NoReach { robot, arm } => write!(f, "robot[{}].arm[{}].links", robot + 1, arm + 1),
            E::ShapeNotBuilt { robot, .. } => write!(f, "robot[{}]", robot + 1),
            E::JointRange { robot, arm, .. } => {
                write!(f, "robot[{}].arm[{}].q_min", robot + 1, arm + 1)
            }
            E::InitialJoint {
                robot, arm, joint, ..
            } => write!(f, "robot[{}].arm[{}].q[{}]", robot + 1, arm + 1, joint + 1),
            E::NoRobots
            | E::TooManyRobots
            | E::NoSuchRobot { .. }
            | E::TooFewEndEffectors
            | E::TooManyEndEffectors => {
                write!(f, "robot")
            }
        }
    }
}

impl fmt::Display for Problem<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use ConfigError as E;
        match *self.0 {
            E::NoRobots => write!(f, "the fleet has no robot"),
            E::TooManyRobots => write!(f, "more than {MAX_ROBOTS} robots"),
            E::NoSuchRobot { robot } => write!(f, "the fleet has no robot {}", robot + 1),
            E::ArmCount { .. } => write!(f, "a robot carries 1 or 2 arms"),
            E::TooFewEndEffectors => write!(f, "the fleet needs at least 2 end-effectors (arms)"),
            E::TooManyEndEffectors => write!(f, "more than {MAX_EE} end-effectors"),
            E::Value { at, value } => {
                let range = at.param.rule().range_of(at.index.unwrap_or(0));
                if self.0.is_non_finite() {
                    write!(f, "must be finite, got {value}")
                } else {
                    write!(f, "{}, got {value}", range.text)
                }
            }
            E::NoReach { .. } => write!(f, "l2 + l3 + l4 must be > 0"),
            E::ShapeNotBuilt { platform, arms, .. } => write!(
                f,
                "the controller was built without the solve for its shape ({}, {arms} arm{})",
                platform.name(),
                if arms == 1 { "" } else { "s" }
            ),
            E::JointRange { joint, .. } => {
                write!(f, "q_min[{0}] > q_max[{0}]", joint + 1)
            }
            E::InitialJoint { joint, value, .. } => write!(
                f,
                "initial q[{}] = {value} is outside [q_min, q_max]",
                joint + 1
            ),
        }
    }
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.key(), self.problem())
    }
}

impl<T: Real> RobotConfig<T> {
    /// A robot with one arm; car-like parameters zero (set them for car-like robots).
    pub fn new(platform: Platform, height: T, pose0: [T; 3], arm: ArmConfig<T>) -> Self {
        let mut r = RobotConfig {
            platform,
            height,
            pose0,
            ..Default::default()
        };
        if let Some(a) = r.arms.first_mut() {
            *a = arm;
        }
        r
    }
    /// The robot's active arms.
    pub fn arms(&self) -> &[ArmConfig<T>] {
        self.arms.get(..self.n_arms).unwrap_or(&[])
    }
    /// Number of velocity inputs `n` of the robot: platform inputs + 4 per arm.
    pub fn n_inputs(&self) -> usize {
        self.platform.inputs() + JOINTS * self.n_arms
    }
    /// True when some active arm has a finite joint bound (`q_min` or `q_max`).
    pub fn has_joint_ranges(&self) -> bool {
        self.arms()
            .iter()
            .any(|a| a.q_min.iter().chain(&a.q_max).any(|x| Real::is_finite(*x)))
    }
    /// True when the platform or an active arm has a finite acceleration limit
    /// (`max_accel`, `max_yaw_accel` or a `ddq_max`).
    pub fn has_accel_limits(&self) -> bool {
        Real::is_finite(self.max_accel)
            || Real::is_finite(self.max_yaw_accel)
            || self
                .arms()
                .iter()
                .any(|a| a.ddq_max.iter().any(|x| Real::is_finite(*x)))
    }
}

impl<T: Real> Trajectory<T> {
    /// Hold the point of interest at `center`, m.
    pub fn hold(center: [T; 3]) -> Self {
        Self::of(TrajectoryKind::Hold, center, [T::ZERO; 3], T::ZERO, T::ONE)
    }
    /// A straight line from `center` (m) at `velocity` (m/s).
    pub fn line(center: [T; 3], velocity: [T; 3]) -> Self {
        Self::of(TrajectoryKind::Line, center, velocity, T::ZERO, T::ONE)
    }
    /// A circle of `radius` (m) around `center` (m), `period` s per lap.
    pub fn circle(center: [T; 3], radius: T, period: T) -> Self {
        Self::of(TrajectoryKind::Circle, center, [T::ZERO; 3], radius, period)
    }
    /// A figure-eight (Gerono lemniscate) of `radius` (m) around `center` (m),
    /// `period` s per lap.
    pub fn figure_eight(center: [T; 3], radius: T, period: T) -> Self {
        Self::of(
            TrajectoryKind::FigureEight,
            center,
            [T::ZERO; 3],
            radius,
            period,
        )
    }
    /// ζ_d and ζ̇_d supplied by the caller at every step.
    pub fn external() -> Self {
        Self::of(
            TrajectoryKind::External,
            [T::ZERO; 3],
            [T::ZERO; 3],
            T::ZERO,
            T::ONE,
        )
    }
    fn of(kind: TrajectoryKind, center: [T; 3], velocity: [T; 3], radius: T, period: T) -> Self {
        Trajectory {
            kind,
            center,
            velocity,
            radius,
            period,
        }
    }
}

impl<T: Real> Gains<T> {
    /// Scalar gains for every component.
    pub fn uniform(k1: T, k2: T, k3: T, k4: T) -> Self {
        Gains {
            k1: [k1; MAX_ZETA],
            k2: [k2; MAX_ZETA],
            k3: [k3; 3],
            k4: [k4; 3],
        }
    }
}

impl<T: Real> FleetConfig<T> {
    /// A configuration with no robots yet (invalid until robots are added) and every
    /// other parameter at its schema default: gains k1 = 0.5, k2 = 1, k3 = 0.5,
    /// k4 = 1, robust mode, midpoint weighting, tangent θ, a `hold` at the origin.
    pub fn empty() -> Self {
        FleetConfig {
            n_robots: 0,
            robots: [RobotConfig::default(); MAX_ROBOTS],
            trajectory: Trajectory::default(),
            formation: FormationConfig::default(),
            gains: Gains::default(),
            control: ControlConfig::default(),
            simulation: SimulationConfig::default(),
        }
    }

    /// Appends a robot; `Err(TooManyRobots)` past the capacity.
    pub fn push_robot(&mut self, robot: RobotConfig<T>) -> Result<(), ConfigError> {
        let slot = self
            .robots
            .get_mut(self.n_robots)
            .ok_or(ConfigError::TooManyRobots)?;
        *slot = robot;
        self.n_robots += 1;
        Ok(())
    }

    /// The active robots.
    pub fn robots(&self) -> &[RobotConfig<T>] {
        self.robots.get(..self.n_robots).unwrap_or(&[])
    }

    /// Number of end-effectors `M` (arms of all active robots).
    pub fn n_ee(&self) -> usize {
        self.robots().iter().map(|r| r.n_arms).sum()
    }

    /// Length `3M` of ζ.
    pub fn n_zeta(&self) -> usize {
        3 * self.n_ee()
    }

    /// Number of active components of parameter `id` in this fleet (3M for k1, …).
    pub fn len(&self, id: ParamId) -> usize {
        id.rule().extent.len(self.n_ee())
    }

    /// The slot of a parameter at a place (robot and arm are needed for robot and
    /// arm parameters; the component index is ignored).
    pub fn field(&self, at: At) -> Option<FieldRef<'_, T>> {
        let id = at.param;
        match id.rule().section {
            Section::Trajectory => self.trajectory.field(id),
            Section::Formation => self.formation.field(id),
            Section::Gains => self.gains.field(id),
            Section::Control => self.control.field(id),
            Section::Simulation => self.simulation.field(id),
            Section::Robot => self.robots.get(at.robot?)?.field(id),
            Section::Arm => self.robots.get(at.robot?)?.arms.get(at.arm?)?.field(id),
        }
    }

    /// Mutable slot of a parameter at a place (see [`FleetConfig::field`]).
    pub fn field_mut(&mut self, at: At) -> Option<FieldMut<'_, T>> {
        let id = at.param;
        match id.rule().section {
            Section::Trajectory => self.trajectory.field_mut(id),
            Section::Formation => self.formation.field_mut(id),
            Section::Gains => self.gains.field_mut(id),
            Section::Control => self.control.field_mut(id),
            Section::Simulation => self.simulation.field_mut(id),
            Section::Robot => self.robots.get_mut(at.robot?)?.field_mut(id),
            Section::Arm => self
                .robots
                .get_mut(at.robot?)?
                .arms
                .get_mut(at.arm?)?
                .field_mut(id),
        }
    }

    /// The numbers of a parameter at a place, its active components only.
    pub fn values(&self, at: At) -> Option<&[T]> {
        let n = self.len(at.param);
        match self.field(at)? {
            FieldRef::Reals(v) => v.get(..n),
            FieldRef::Choice(_) => None,
        }
    }

    /// Calls `visit` for every place of parameter `id` in this fleet: once for a
    /// fleet-level row, per active robot, or per active arm of every robot.
    pub fn for_each_place<E>(
        &self,
        id: ParamId,
        visit: impl FnMut(At) -> Result<(), E>,
    ) -> Result<(), E> {
        places(self.n_robots, &self.robots.map(|r| r.n_arms), id, visit)
    }

    /// True when parameter `at.param` is used at `at` (its row's `when`).
    pub fn uses(&self, at: At) -> bool {
        let platform = at
            .robot
            .and_then(|i| self.robots().get(i))
            .map(|r| r.platform);
        at.param.rule().when.holds(platform, self.trajectory.kind)
    }

    /// Converts every value to another scalar type (e.g. an `f64` file to `f32`).
    pub fn cast<U: Real>(&self) -> FleetConfig<U> {
        let mut out = FleetConfig::<U>::empty();
        out.n_robots = self.n_robots;
        for (o, r) in out.robots.iter_mut().zip(self.robots.iter()) {
            o.n_arms = r.n_arms;
        }
        for &id in ParamId::ALL {
            let row = id.rule();
            let robots = if matches!(row.section, Section::Robot | Section::Arm) {
                MAX_ROBOTS
            } else {
                1
            };
            for i in 0..robots {
                for j in 0..if row.section == Section::Arm {
                    MAX_ARMS
                } else {
                    1
                } {
                    let at = At::of(id, i, j);
                    if let (Some(src), Some(dst)) = (self.field(at), out.field_mut(at)) {
                        copy_field(src, dst, |x: T| U::of(x.to_f64()));
                    }
                }
            }
        }
        out
    }

    /// Copies every tunable parameter (gains, trajectory parameters, formation
    /// shape and θ mode, robust-mode parameters…) from `other`; geometry, mode and
    /// trajectory kind stay.
    pub fn copy_tunable(&mut self, other: &FleetConfig<T>) {
        let arms = self.robots.map(|r| r.n_arms);
        for &id in ParamId::ALL.iter().filter(|id| id.rule().tunable) {
            let _ = places(self.n_robots, &arms, id, |at| {
                if let (Some(src), Some(dst)) = (other.field(at), self.field_mut(at)) {
                    copy_field(src, dst, |x: T| x);
                }
                Ok::<(), ()>(())
            });
        }
    }

    /// Checks the configuration against the schema (DESIGN §6): robot, arm and
    /// end-effector counts, then every used component of every parameter against its
    /// row's range (finite numbers, positive lengths, steering limit in (0, π/2),
    /// feasible shapes, non-negative gains…), then that every arm can reach
    /// horizontally. The fleet-file loader reports these errors by key.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.check_counts()?;
        for &id in ParamId::ALL {
            self.for_each_place(id, |at| self.check_values(at))?;
        }
        for (i, r) in self.robots().iter().enumerate() {
            for (j, a) in r.arms().iter().enumerate() {
                check_arm(a, i, j)?;
            }
        }
        Ok(())
    }

    /// [`FleetConfig::validate`] restricted to what one robot's own controller uses
    /// (DESIGN §12): robot `robot`'s rows and arms, and the gains, control and
    /// simulation sections; the fleet's robot and end-effector counts are not
    /// checked (a robot's controller may know only its own robot).
    pub fn validate_robot(&self, robot: usize) -> Result<(), ConfigError> {
        let r = self
            .robots()
            .get(robot)
            .ok_or(ConfigError::NoSuchRobot { robot })?;
        if r.n_arms == 0 || r.n_arms > MAX_ARMS {
            return Err(ConfigError::ArmCount { robot });
        }
        for &id in ParamId::ALL {
            let section = id.rule().section;
            match section {
                Section::Robot => self.check_values(At::of(id, robot, 0))?,
                Section::Arm => {
                    (0..r.n_arms).try_for_each(|j| self.check_values(At::of(id, robot, j)))?
                }
                Section::Control | Section::Simulation | Section::Gains
                    if id != ParamId::K1 && id != ParamId::K2 =>
                {
                    self.check_values(At::fleet(id))?
                }
                _ => {}
            }
        }
        r.arms()
            .iter()
            .enumerate()
            .try_for_each(|(j, a)| check_arm(a, robot, j))
    }

    fn check_counts(&self) -> Result<(), ConfigError> {
        if self.n_robots == 0 {
            return Err(ConfigError::NoRobots);
        }
        if self.n_robots > MAX_ROBOTS {
            return Err(ConfigError::TooManyRobots);
        }
        if let Some(i) = self
            .robots()
            .iter()
            .position(|r| r.n_arms == 0 || r.n_arms > MAX_ARMS)
        {
            return Err(ConfigError::ArmCount { robot: i });
        }
        match self.n_ee() {
            m if m < 2 => Err(ConfigError::TooFewEndEffectors),
            m if m > MAX_EE => Err(ConfigError::TooManyEndEffectors),
            _ => Ok(()),
        }
    }

    fn check_values(&self, at: At) -> Result<(), ConfigError> {
        let row = at.param.rule();
        if !self.uses(at) {
            return Ok(());
        }
        let Some(values) = self.values(at) else {
            return Ok(());
        };
        for (c, x) in values.iter().enumerate() {
            let value = x.to_f64();
            if !row.range_of(c).contains(value) {
                let index = (row.extent != Extent::One).then_some(c);
                return Err(ConfigError::Value {
                    at: At { index, ..at },
                    value,
                });
            }
        }
        Ok(())
    }
}

/// The checks of one arm that involve several of its rows: some horizontal reach,
/// joint bounds in order, initial joints within them.
fn check_arm<T: Real>(a: &ArmConfig<T>, robot: usize, arm: usize) -> Result<(), ConfigError> {
    let [_, l2, l3, l4] = a.links;
    if !(l2 + l3 + l4 > T::ZERO) {
        return Err(ConfigError::NoReach { robot, arm });
    }
    for (joint, ((lo, hi), q)) in a.q_min.iter().zip(&a.q_max).zip(&a.q0).enumerate() {
        if lo > hi {
            return Err(ConfigError::JointRange { robot, arm, joint });
        }
        if q < lo || q > hi {
            return Err(ConfigError::InitialJoint {
                robot,
                arm,
                joint,
                value: q.to_f64(),
            });
        }
    }
    Ok(())
}

/// Calls `visit` for every place of parameter `id` in a fleet of `n_robots` robots
/// with `arms[i]` arms each.
fn places<E>(
    n_robots: usize,
    arms: &[usize; MAX_ROBOTS],
    id: ParamId,
    mut visit: impl FnMut(At) -> Result<(), E>,
) -> Result<(), E> {
    match id.rule().section {
        Section::Robot => (0..n_robots).try_for_each(|i| visit(At::of(id, i, 0))),
        Section::Arm => arms
            .iter()
            .take(n_robots)
            .enumerate()
            .try_for_each(|(i, &n)| (0..n).try_for_each(|j| visit(At::of(id, i, j)))),
        _ => visit(At::fleet(id)),
    }
}

/// Copies a slot into another of the same row, converting numbers with `conv`.
fn copy_field<T: Copy, U>(src: FieldRef<'_, T>, dst: FieldMut<'_, U>, conv: impl Fn(T) -> U) {
    match (src, dst) {
        (FieldRef::Reals(s), FieldMut::Reals(d)) => {
            for (d, s) in d.iter_mut().zip(s) {
                *d = conv(*s);
            }
        }
        (FieldRef::Choice(i), FieldMut::Choice(c)) => {
            c.set_index(i);
        }
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_rule_is_its_rows() {
        assert_eq!(RULES.len(), ParamId::ALL.len());
        for &id in ParamId::ALL {
            assert_eq!(*id.rule(), id.row().rule(), "{id:?}");
        }
    }

    #[test]
    fn every_row_has_a_slot_of_its_shape() {
        let cfg = FleetConfig::<f64>::empty();
        for &id in ParamId::ALL {
            let row = id.row();
            assert!(!row.key.is_empty() && !row.desc.is_empty(), "{id:?}");
            match (cfg.field(At::of(id, 0, 0)), row.shape) {
                (Some(FieldRef::Choice(i)), Shape::Choice(c)) => assert!(i < c.names.len()),
                (Some(FieldRef::Reals(v)), s) => assert!(v.len() >= s.len(MAX_EE), "{id:?}"),
                (other, s) => panic!("{id:?}: slot {other:?} for shape {s:?}"),
            }
        }
    }

    #[test]
    fn defaults_come_from_the_rows() {
        let c = FleetConfig::<f64>::empty();
        assert_eq!(c.gains.k1, [0.5; MAX_ZETA]);
        assert_eq!(c.gains.k4, [1.0; 3]);
        assert_eq!(c.control.mode, ControlMode::Robust);
        assert_eq!(c.control.platform_weight, 5.0);
        assert_eq!(c.control.max_joint_rate, 3.0);
        assert_eq!(c.formation.theta, ThetaMode::Tangent);
        assert_eq!(c.trajectory.kind, TrajectoryKind::Hold);
        assert_eq!(c.trajectory.period, 60.0);
        assert_eq!(c.simulation.step, 0.01);
    }

    /// A non-finite value is reported as such only where its row refuses ±∞: −∞ for a
    /// watchdog age whose +∞ means "off" is out of range, not non-finite.
    #[test]
    fn non_finite_errors_follow_the_rows_infinity_rule() {
        let err = |param, value| ConfigError::Value {
            at: At::fleet(param),
            value,
        };
        assert!(!err(ParamId::MaxMeasurementAge, f64::NEG_INFINITY).is_non_finite());
        assert!(err(ParamId::MaxMeasurementAge, f64::NAN).is_non_finite());
        assert!(err(ParamId::Step, f64::INFINITY).is_non_finite());
        assert!(!err(ParamId::Step, -1.0).is_non_finite());
    }

    /// A robot's own controller checks that robot's rows and arms and the shared
    /// sections, not the other robots' nor the formation's (DESIGN §12).
    #[test]
    fn validate_robot_checks_that_robot_only() {
        use crate::kinds::Platform;
        let arm = ArmConfig::new([0.2, 0.0], [0.1, 0.35, 0.3, 0.1], [0.0, 0.6, -0.9, 0.3]);
        let mut cfg = FleetConfig::<f64>::empty();
        let mut car = RobotConfig::new(Platform::CarLike, 0.3, [0.0; 3], arm);
        (car.wheelbase, car.max_steer) = (0.5, 0.6);
        cfg.push_robot(RobotConfig::new(Platform::Unicycle, 0.3, [0.0; 3], arm))
            .unwrap();
        cfg.push_robot(car).unwrap();
        // no formation shape given: the fleet is invalid, each robot is not
        assert!(cfg.validate().is_err());
        assert_eq!(cfg.validate_robot(0), Ok(()));
        assert_eq!(cfg.validate_robot(1), Ok(()));
        assert_eq!(
            cfg.validate_robot(2),
            Err(ConfigError::NoSuchRobot { robot: 2 })
        );
        cfg.robots[1].wheelbase = 1e-4;
        assert!(
            matches!(cfg.validate_robot(1), Err(ConfigError::Value { at, .. }) if at.param == ParamId::Wheelbase)
        );
        assert_eq!(cfg.validate_robot(0), Ok(()));
        cfg.robots[1].wheelbase = 0.5;
        cfg.robots[1].arms[0].q_min[2] = 1.0;
        cfg.robots[1].arms[0].q_max[2] = -1.0;
        assert!(matches!(
            cfg.validate_robot(1),
            Err(ConfigError::JointRange {
                robot: 1,
                arm: 0,
                ..
            })
        ));
        cfg.control.max_speed = -1.0;
        assert!(
            matches!(cfg.validate_robot(0), Err(ConfigError::Value { at, .. }) if at.param == ParamId::MaxSpeed)
        );
    }

    #[test]
    fn keys_are_fleet_file_paths() {
        use std::string::ToString;
        let links = At {
            index: Some(2),
            ..At::of(ParamId::Links, 1, 0)
        };
        assert_eq!(links.to_string(), "robot[2].arm[1].links[3]");
        assert_eq!(
            At::fleet(ParamId::MaxSpeed).to_string(),
            "control.max_speed"
        );
        let phi = At {
            index: Some(5),
            ..At::fleet(ParamId::FormationShape)
        };
        assert_eq!(phi.to_string(), "formation.shape[2] (phi)");
        assert_eq!(At::of(ParamId::Height, 0, 0).to_string(), "robot[1].height");
    }
}
