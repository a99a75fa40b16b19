//! The fleet's fixed-size configuration (SPEC §6): robots, arms, formation shape,
//! trajectory, gains and control mode. Built by the std-side fleet-file loader, the
//! C API or by hand; [`FleetConfig::validate`] checks it before a controller uses it.

use crate::error::ConfigError;
use crate::scalar::Real;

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

/// Mobile platform kind (SPEC §2).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum Platform {
    /// Differential drive: inputs `u` (m/s), `ω` (rad/s).
    Unicycle = 0,
    /// Ackermann steering (rear-axle reference): inputs `u` (m/s), `δ` (rad).
    CarLike = 1,
    /// Holonomic: inputs `u`, `u_lat` (m/s), `ω` (rad/s).
    Omnidirectional = 2,
}

impl Platform {
    /// Number of platform velocity inputs the controller solves for:
    /// 2 (`u, ω`) for unicycle and car-like, 3 (`u, u_lat, ω`) for omnidirectional.
    pub fn inputs(self) -> usize {
        match self {
            Platform::Omnidirectional => 3,
            Platform::Unicycle | Platform::CarLike => 2,
        }
    }
    /// The fleet-file spelling (`unicycle`, `car-like`, `omnidirectional`).
    pub fn name(self) -> &'static str {
        match self {
            Platform::Unicycle => "unicycle",
            Platform::CarLike => "car-like",
            Platform::Omnidirectional => "omnidirectional",
        }
    }
}

/// One 4-DOF arm (SPEC §1–2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArmConfig<T> {
    /// Mount point `(mx, my)` in the platform frame, m.
    pub mount: [T; 2],
    /// Link lengths `l1..l4`, m (`l1` vertical, `l2..l4` in the arm's vertical plane).
    pub links: [T; 4],
    /// Initial joints `q1..q4` of the plant, rad.
    pub q0: [T; 4],
    /// Nominal posture of the robust mode's null-space term, rad (default: `q0`).
    pub q_nominal: [T; 4],
    /// Nominal horizontal reach from the mount point for the robust mode's
    /// base-follows-end-effector term, m (default: the reach at `q_nominal`).
    pub reach: T,
}

/// One mobile manipulator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobotConfig<T> {
    /// Platform kind.
    pub platform: Platform,
    /// `h_alt`: height of the arm bases above the ground, m.
    pub height: T,
    /// Initial platform pose `(x, y, ψ)` of the plant, m, m, rad.
    pub pose0: [T; 3],
    /// Car-like wheelbase `L`, m (unused for other platforms).
    pub wheelbase: T,
    /// Car-like steering limit `δmax`, rad, in (0, π/2) (unused for other platforms).
    pub max_steer: T,
    /// Number of arms (1 or 2).
    pub n_arms: usize,
    /// Arms; entries past `n_arms` are ignored.
    pub arms: [ArmConfig<T>; MAX_ARMS],
}

/// Weighting of the formation chain (SPEC §3).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum Weighting {
    /// α_k = ½ (the paper's midpoint).
    Midpoint = 0,
    /// α_k = 1/(k+1): the point of interest is the centroid of all end-effectors.
    Centroid = 1,
}

/// How the desired θ_k are produced (SPEC §5).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum ThetaMode {
    /// θ_k = shape θ_k.
    Fixed = 0,
    /// θ_k = path heading χ + shape θ_k.
    Tangent = 1,
}

/// Trajectory of the point of interest (SPEC §5).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Trajectory<T> {
    /// `P_d = center`.
    Hold {
        /// m.
        center: [T; 3],
    },
    /// `P_d = center + velocity·t`.
    Line {
        /// m.
        center: [T; 3],
        /// m/s.
        velocity: [T; 3],
    },
    /// `P_d = center + R [cos wt, sin wt, 0]`, `w = 2π/period`.
    Circle {
        /// m.
        center: [T; 3],
        /// R, m.
        radius: T,
        /// s per lap.
        period: T,
    },
    /// Gerono lemniscate `P_d = center + [R sin wt, R sin wt cos wt, 0]`.
    FigureEight {
        /// m.
        center: [T; 3],
        /// R, m.
        radius: T,
        /// s per lap.
        period: T,
    },
    /// ζ_d and ζ̇_d are supplied by the caller at every step.
    External,
}

impl<T: Copy> Trajectory<T> {
    /// `center`, m: every kind but `External`.
    pub fn center_mut(&mut self) -> Option<&mut [T; 3]> {
        match self {
            Trajectory::Hold { center }
            | Trajectory::Line { center, .. }
            | Trajectory::Circle { center, .. }
            | Trajectory::FigureEight { center, .. } => Some(center),
            Trajectory::External => None,
        }
    }
    /// `velocity`, m/s: `Line` only.
    pub fn velocity_mut(&mut self) -> Option<&mut [T; 3]> {
        match self {
            Trajectory::Line { velocity, .. } => Some(velocity),
            _ => None,
        }
    }
    /// `(radius, period)`, m and s: `Circle` and `FigureEight`.
    pub fn radius_period_mut(&mut self) -> Option<(&mut T, &mut T)> {
        match self {
            Trajectory::Circle { radius, period, .. }
            | Trajectory::FigureEight { radius, period, .. } => Some((radius, period)),
            _ => None,
        }
    }
    /// `center`, m, if the kind has one.
    pub fn center(&self) -> Option<[T; 3]> {
        let mut t = *self;
        t.center_mut().map(|c| *c)
    }
    /// `velocity`, m/s, if the kind has one.
    pub fn velocity(&self) -> Option<[T; 3]> {
        let mut t = *self;
        t.velocity_mut().map(|v| *v)
    }
    /// `(radius, period)`, m and s, if the kind has them.
    pub fn radius_period(&self) -> Option<(T, T)> {
        let mut t = *self;
        t.radius_period_mut().map(|(r, p)| (*r, *p))
    }
}

/// The formation's desired shape and weighting (SPEC §3, §5).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FormationConfig<T> {
    /// Chain weighting.
    pub weighting: Weighting,
    /// Fixed or tangent θ.
    pub theta: ThetaMode,
    /// `(d_k, θ_k or θ-offset, φ_k)` for k = 1..M−1 (m, rad, rad); entries past M−1 unused.
    pub shape: [[T; 3]; MAX_SHAPES],
}

/// Gains of eqs. 7–8 (SPEC §4); all entries ≥ 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gains<T> {
    /// K1 per ζ component (caps the corrective formation velocity; m/s or rad/s).
    pub k1: [T; MAX_ZETA],
    /// K2 per ζ component (1/m or 1/rad).
    pub k2: [T; MAX_ZETA],
    /// k3 per axis x, y, z of every end-effector (m/s).
    pub k3: [T; 3],
    /// k4 per axis x, y, z (1/m).
    pub k4: [T; 3],
}

/// Control mode (SPEC §4).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum ControlMode {
    /// The law as the paper writes it: W = I, λ = 0, ν = 0, steering clamped after the solve.
    Paper = 0,
    /// Weights, variable damping, null-space terms, car-like clamp-and-resolve, limits.
    Robust = 1,
}

/// Parameters of the `robust` mode (SPEC §4), fleet-file `[control]` keys in brackets.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobustParams<T> {
    /// Weight of each platform input in W [`platform_weight`, default 5].
    pub platform_weight: T,
    /// Weight of each joint in W [`joint_weight`, default 1].
    pub joint_weight: T,
    /// ε: damping starts when σ_min(J W^-½) < ε [`damping_threshold`, default 0.05].
    pub damping_threshold: T,
    /// λ_max: damping at σ_min = 0 [`damping_max`, default 0.05].
    pub damping_max: T,
    /// Gain of the joint-centring term ν_q = k (q_nom − q), 1/s [`posture_gain`, default 1].
    pub posture_gain: T,
    /// Gain of the heading term ν_ω = k a, 1/s [`base_heading_gain`, default 2].
    pub base_heading_gain: T,
    /// Gain of the reach term ν_u = k (reach − nominal) cos a, 1/s [`base_reach_gain`, default 1].
    pub base_reach_gain: T,
    /// Platform speed limit |u|, |u_lat|, m/s [`max_speed`, default 1.5].
    pub max_speed: T,
    /// Platform yaw-rate limit |ω|, rad/s [`max_yaw_rate`, default 3].
    pub max_yaw_rate: T,
    /// Joint rate limit |q̇|, rad/s [`max_joint_rate`, default 3].
    pub max_joint_rate: T,
}

impl<T: Real> Default for RobustParams<T> {
    fn default() -> Self {
        RobustParams {
            platform_weight: T::of(5.0),
            joint_weight: T::ONE,
            damping_threshold: T::of(0.05),
            damping_max: T::of(0.05),
            posture_gain: T::ONE,
            base_heading_gain: T::TWO,
            base_reach_gain: T::ONE,
            max_speed: T::of(1.5),
            max_yaw_rate: T::of(3.0),
            max_joint_rate: T::of(3.0),
        }
    }
}

/// Everything the controller and the plant need to know about a fleet.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FleetConfig<T> {
    /// Number of robots (1..=[`MAX_ROBOTS`]).
    pub n_robots: usize,
    /// Robots; entries past `n_robots` are ignored.
    pub robots: [RobotConfig<T>; MAX_ROBOTS],
    /// Desired formation.
    pub formation: FormationConfig<T>,
    /// Desired trajectory of the point of interest.
    pub trajectory: Trajectory<T>,
    /// Gains.
    pub gains: Gains<T>,
    /// Control mode.
    pub mode: ControlMode,
    /// Robust-mode parameters (ignored in `paper` mode).
    pub robust: RobustParams<T>,
}

impl<T: Real> ArmConfig<T> {
    /// An arm with `q_nominal = q0` and `reach` = the horizontal reach at `q0`.
    pub fn new(mount: [T; 2], links: [T; 4], q0: [T; 4]) -> Self {
        let mut arm = ArmConfig {
            mount,
            links,
            q0,
            q_nominal: q0,
            reach: T::ZERO,
        };
        arm.reach = crate::robot::arm_reach(&arm.links, &arm.q_nominal);
        arm
    }
}

impl<T: Real> Default for ArmConfig<T> {
    fn default() -> Self {
        ArmConfig::new([T::ZERO; 2], [T::ZERO; 4], [T::ZERO; 4])
    }
}

impl<T: Real> RobotConfig<T> {
    /// A robot with one arm and no car-like parameters.
    pub fn new(platform: Platform, height: T, pose0: [T; 3], arm: ArmConfig<T>) -> Self {
        RobotConfig {
            platform,
            height,
            pose0,
            wheelbase: T::ZERO,
            max_steer: T::ZERO,
            n_arms: 1,
            arms: [arm, ArmConfig::default()],
        }
    }
    /// The robot's active arms.
    pub fn arms(&self) -> &[ArmConfig<T>] {
        self.arms.get(..self.n_arms).unwrap_or(&[])
    }
    /// Number of velocity inputs `n` of the robot: platform inputs + 4 per arm.
    pub fn n_inputs(&self) -> usize {
        self.platform.inputs() + JOINTS * self.n_arms
    }
}

impl<T: Real> Default for RobotConfig<T> {
    fn default() -> Self {
        RobotConfig::new(
            Platform::Unicycle,
            T::ZERO,
            [T::ZERO; 3],
            ArmConfig::default(),
        )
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
    /// An empty (invalid until robots are added) configuration with the SPEC's
    /// default gains (k1 = 0.5, k2 = 1, k3 = 0.5, k4 = 1), robust mode, midpoint
    /// weighting, tangent θ and a `hold` trajectory at the origin.
    pub fn empty() -> Self {
        FleetConfig {
            n_robots: 0,
            robots: [RobotConfig::default(); MAX_ROBOTS],
            formation: FormationConfig {
                weighting: Weighting::Midpoint,
                theta: ThetaMode::Tangent,
                shape: [[T::ZERO; 3]; MAX_SHAPES],
            },
            trajectory: Trajectory::Hold {
                center: [T::ZERO; 3],
            },
            gains: Gains::uniform(T::HALF, T::ONE, T::HALF, T::ONE),
            mode: ControlMode::Robust,
            robust: RobustParams::default(),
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

    /// Chain weight α_k for k = 1..M−1 (SPEC §3).
    pub fn alpha(&self, k: usize) -> T {
        match self.formation.weighting {
            Weighting::Midpoint => T::HALF,
            Weighting::Centroid => T::ONE / T::of_usize(k + 1),
        }
    }

    /// Converts every value to another scalar type (e.g. an `f64` file to `f32`).
    pub fn cast<U: Real>(&self) -> FleetConfig<U> {
        let c = |x: T| U::of(x.to_f64());
        let c3 = |a: [T; 3]| a.map(c);
        let arm = |a: &ArmConfig<T>| ArmConfig {
            mount: a.mount.map(c),
            links: a.links.map(c),
            q0: a.q0.map(c),
            q_nominal: a.q_nominal.map(c),
            reach: c(a.reach),
        };
        let robot = |r: &RobotConfig<T>| RobotConfig {
            platform: r.platform,
            height: c(r.height),
            pose0: c3(r.pose0),
            wheelbase: c(r.wheelbase),
            max_steer: c(r.max_steer),
            n_arms: r.n_arms,
            arms: [arm(&r.arms[0]), arm(&r.arms[1])],
        };
        let traj = match self.trajectory {
            Trajectory::Hold { center } => Trajectory::Hold { center: c3(center) },
            Trajectory::Line { center, velocity } => Trajectory::Line {
                center: c3(center),
                velocity: c3(velocity),
            },
            Trajectory::Circle {
                center,
                radius,
                period,
            } => Trajectory::Circle {
                center: c3(center),
                radius: c(radius),
                period: c(period),
            },
            Trajectory::FigureEight {
                center,
                radius,
                period,
            } => Trajectory::FigureEight {
                center: c3(center),
                radius: c(radius),
                period: c(period),
            },
            Trajectory::External => Trajectory::External,
        };
        let p = &self.robust;
        FleetConfig {
            n_robots: self.n_robots,
            robots: self.robots.each_ref().map(robot),
            formation: FormationConfig {
                weighting: self.formation.weighting,
                theta: self.formation.theta,
                shape: self.formation.shape.map(c3),
            },
            trajectory: traj,
            gains: Gains {
                k1: self.gains.k1.map(c),
                k2: self.gains.k2.map(c),
                k3: c3(self.gains.k3),
                k4: c3(self.gains.k4),
            },
            mode: self.mode,
            robust: RobustParams {
                platform_weight: c(p.platform_weight),
                joint_weight: c(p.joint_weight),
                damping_threshold: c(p.damping_threshold),
                damping_max: c(p.damping_max),
                posture_gain: c(p.posture_gain),
                base_heading_gain: c(p.base_heading_gain),
                base_reach_gain: c(p.base_reach_gain),
                max_speed: c(p.max_speed),
                max_yaw_rate: c(p.max_yaw_rate),
                max_joint_rate: c(p.max_joint_rate),
            },
        }
    }

    /// Checks every value: counts within capacity, M ≥ 2, finite numbers, positive
    /// lengths, car-like wheelbase and steering limit, feasible shapes (d_k > 0,
    /// |φ_k| < π/2), non-negative gains, positive periods and robust parameters.
    pub fn validate(&self) -> Result<(), ConfigError> {
        use ConfigError as E;
        if self.n_robots == 0 {
            return Err(E::NoRobots);
        }
        if self.n_robots > MAX_ROBOTS {
            return Err(E::TooManyRobots);
        }
        let fin = |x: T, what: E| {
            if Real::is_finite(x) {
                Ok(())
            } else {
                Err(what)
            }
        };
        for (i, r) in self.robots().iter().enumerate() {
            if r.n_arms == 0 || r.n_arms > MAX_ARMS {
                return Err(E::ArmCount { robot: i });
            }
            fin(r.height, E::NonFinite { robot: Some(i) })?;
            if r.height < T::ZERO {
                return Err(E::NegativeHeight { robot: i });
            }
            for &x in &r.pose0 {
                fin(x, E::NonFinite { robot: Some(i) })?;
            }
            if r.platform == Platform::CarLike {
                if !(r.wheelbase > T::ZERO) || !Real::is_finite(r.wheelbase) {
                    return Err(E::Wheelbase { robot: i });
                }
                let half_pi = T::HALF * T::PI;
                if !(r.max_steer > T::ZERO && r.max_steer < half_pi) {
                    return Err(E::MaxSteer { robot: i });
                }
            }
            for (j, a) in r.arms().iter().enumerate() {
                for &x in a
                    .mount
                    .iter()
                    .chain(a.q0.iter())
                    .chain(a.q_nominal.iter())
                    .chain(core::iter::once(&a.reach))
                {
                    fin(x, E::NonFinite { robot: Some(i) })?;
                }
                for &l in &a.links {
                    if !(l >= T::ZERO) || !Real::is_finite(l) {
                        return Err(E::LinkLength { robot: i, arm: j });
                    }
                }
                let [_, l2, l3, l4] = a.links;
                if !(l2 + l3 + l4 > T::ZERO) {
                    return Err(E::LinkLength { robot: i, arm: j });
                }
                if a.reach < T::ZERO {
                    return Err(E::NegativeReach { robot: i, arm: j });
                }
            }
        }
        let m = self.n_ee();
        if m < 2 {
            return Err(E::TooFewEndEffectors);
        }
        if m > MAX_EE {
            return Err(E::TooManyEndEffectors);
        }
        let half_pi = T::HALF * T::PI;
        for (k, s) in self.formation.shape.iter().take(m - 1).enumerate() {
            for &x in s {
                fin(x, E::Shape { k })?;
            }
            if !(s[0] > T::ZERO) {
                return Err(E::Shape { k });
            }
            if !(s[2].abs() < half_pi) {
                return Err(E::Shape { k });
            }
        }
        let g = &self.gains;
        for &x in
            g.k1.iter()
                .chain(g.k2.iter())
                .chain(g.k3.iter())
                .chain(g.k4.iter())
        {
            if !(x >= T::ZERO) || !Real::is_finite(x) {
                return Err(E::Gain);
            }
        }
        match self.trajectory {
            Trajectory::Hold { center } => {
                for x in center {
                    fin(x, E::Trajectory)?;
                }
            }
            Trajectory::Line { center, velocity } => {
                for x in center.into_iter().chain(velocity) {
                    fin(x, E::Trajectory)?;
                }
            }
            Trajectory::Circle {
                center,
                radius,
                period,
            }
            | Trajectory::FigureEight {
                center,
                radius,
                period,
            } => {
                for x in center {
                    fin(x, E::Trajectory)?;
                }
                if !(radius >= T::ZERO) || !Real::is_finite(radius) {
                    return Err(E::Trajectory);
                }
                if !(period > T::ZERO) || !Real::is_finite(period) {
                    return Err(E::Trajectory);
                }
            }
            Trajectory::External => {}
        }
        let p = &self.robust;
        for x in [
            p.platform_weight,
            p.joint_weight,
            p.damping_threshold,
            p.max_speed,
            p.max_yaw_rate,
            p.max_joint_rate,
        ] {
            if !(x > T::ZERO) || !Real::is_finite(x) {
                return Err(E::Robust);
            }
        }
        for x in [
            p.damping_max,
            p.posture_gain,
            p.base_heading_gain,
            p.base_reach_gain,
        ] {
            if !(x >= T::ZERO) || !Real::is_finite(x) {
                return Err(E::Robust);
            }
        }
        Ok(())
    }
}
