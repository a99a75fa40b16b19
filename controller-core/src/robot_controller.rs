//! One robot's own controller (DESIGN §12): the kinematic law, eq. 8, for that robot's
//! arms in both modes with every robust-mode feature, at the robot's own rate, from
//! the references a formation coordinator ([`crate::Coordinator`]) sends.
//!
//! Between reference updates it extrapolates the reference to second order, with the
//! change of `ḣ_ref` between the last two references as its rate (DESIGN §12.2); it
//! refuses a reference older than the one it has; when its newest reference is older
//! than `[control] reference_timeout` it brings the robot to a stop (as fast as the
//! acceleration limits allow) and reports [`Status::REFERENCE_STALE`]; it resumes when
//! a fresh reference arrives.

use crate::config::{ConfigError, ControlConfig, FleetConfig, Gains, RobotConfig, MAX_ARMS};
use crate::error::Error;
use crate::formation::Vec3;
use crate::kinematic::Prepared;
use crate::kinematic::{self, RobotTask};
use crate::robot::{arm_kinematics, RobotCommand, RobotState, MAX_INPUTS};
use crate::scalar::Real;
use crate::status::Status;

/// One robot's formation reference, as the coordinator sends it: each end-effector's
/// desired position `h_d` (m) and reference velocity `ḣ_ref` (m/s) in the inertial
/// frame, valid at time `t` (s), numbered `seq`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobotReference<T> {
    /// 0-based robot index.
    pub robot: usize,
    /// Number of end-effectors (the robot's arms, 1 or 2).
    pub n_arms: usize,
    /// Sequence number (increasing; a robot controller refuses one not above its newest).
    pub seq: u32,
    /// Time the reference holds for, s.
    pub t: T,
    /// Desired end-effector positions, m (entries past `n_arms` are zero).
    pub h_d: [Vec3<T>; MAX_ARMS],
    /// Reference end-effector velocities ẋ_ref, m/s.
    pub hdot_ref: [Vec3<T>; MAX_ARMS],
}

impl<T: Real> RobotReference<T> {
    /// A zero reference for robot `robot` with `n_arms` end-effectors (`seq` 0, `t` 0).
    pub fn empty(robot: usize, n_arms: usize) -> Self {
        RobotReference {
            robot,
            n_arms,
            seq: 0,
            t: T::ZERO,
            h_d: [[T::ZERO; 3]; MAX_ARMS],
            hdot_ref: [[T::ZERO; 3]; MAX_ARMS],
        }
    }

    /// The reference extrapolated to `t` with rate `a` (m/s², per end-effector):
    /// `h_d + ḣ_ref τ + a τ²/2` and `ḣ_ref + a τ`, τ = t − t_ref.
    pub fn at(&self, t: T, a: &[Vec3<T>; MAX_ARMS]) -> ([Vec3<T>; MAX_ARMS], [Vec3<T>; MAX_ARMS]) {
        let tau = t - self.t;
        let (mut h, mut v) = (self.h_d, self.hdot_ref);
        for ((p, pv), pa) in h.iter_mut().zip(v.iter_mut()).zip(a) {
            for ((x, xd), xdd) in p.iter_mut().zip(pv.iter_mut()).zip(pa) {
                *x += *xd * tau + T::HALF * *xdd * tau * tau;
                *xd += *xdd * tau;
            }
        }
        (h, v)
    }

    /// `(ḣ_ref − ḣ_ref,prev) / (t − t_prev)` per end-effector from the previous
    /// reference `prev`; zero when the two are further apart than `max_gap` s.
    fn rate_from(&self, prev: &Self, max_gap: T) -> [Vec3<T>; MAX_ARMS] {
        let gap = self.t - prev.t;
        let mut a = [[T::ZERO; 3]; MAX_ARMS];
        if gap > T::ZERO && !(gap > max_gap) {
            for ((pa, v), vp) in a.iter_mut().zip(&self.hdot_ref).zip(&prev.hdot_ref) {
                for ((x, xv), xp) in pa.iter_mut().zip(v).zip(vp) {
                    *x = (*xv - *xp) / gap;
                }
            }
        }
        a
    }

    fn is_finite(&self) -> bool {
        Real::is_finite(self.t)
            && self
                .h_d
                .iter()
                .chain(self.hdot_ref.iter())
                .flatten()
                .all(|x| Real::is_finite(*x))
    }
}

/// Why a robot controller refused a reference.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReferenceError {
    /// For another robot, or with another number of end-effectors.
    WrongRobot,
    /// Not newer than the one it has (sequence number or time not above).
    Stale,
    /// A NaN or infinite value.
    NonFinite,
}

impl core::fmt::Display for ReferenceError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ReferenceError::WrongRobot => write!(f, "reference for another robot or arm count"),
            ReferenceError::Stale => write!(f, "reference not newer than the current one"),
            ReferenceError::NonFinite => write!(f, "non-finite reference"),
        }
    }
}

/// What one robot-controller step produces.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobotOutput<T> {
    /// The robot's command.
    pub command: RobotCommand<T>,
    /// Measured end-effector positions (forward kinematics of the state), m.
    pub ee: [Vec3<T>; MAX_ARMS],
    /// The reference used: `h_d` extrapolated to the step time, m.
    pub h_d: [Vec3<T>; MAX_ARMS],
    /// Age of the reference used, s (∞: none yet).
    pub reference_age: T,
    /// Conditions met.
    pub status: Status,
}

impl<T: Real> RobotOutput<T> {
    /// All zeros, no reference.
    pub fn zero() -> Self {
        RobotOutput {
            command: RobotCommand::zero(),
            ee: [[T::ZERO; 3]; MAX_ARMS],
            h_d: [[T::ZERO; 3]; MAX_ARMS],
            reference_age: T::of(f64::INFINITY),
            status: Status::default(),
        }
    }
}

/// What a robot controller carries from one step to the next (DESIGN §12.2), for
/// saving and restoring it: the newest reference, the rate of `ḣ_ref` estimated from
/// the last two (m/s²), the last command and its time (s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobotMemory<T> {
    /// The newest reference accepted.
    pub reference: Option<RobotReference<T>>,
    /// Rate of `ḣ_ref` used for extrapolation, m/s², per end-effector.
    pub rate: [Vec3<T>; MAX_ARMS],
    /// The last command.
    pub prev: RobotCommand<T>,
    /// Time of the last step, s.
    pub last_t: Option<T>,
}

/// The kinematic law of one robot, from formation references. `SHAPES` are the robot
/// shapes it has solves for ([`kinematic::shapes`], DESIGN §4.8; every one by
/// default): a robot's own MCU names its robot's with
/// [`RobotController::with_shapes`] and links no other.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobotController<T, const SHAPES: u8 = { kinematic::shapes::ALL }> {
    robot: usize,
    config: RobotConfig<T>,
    gains: Gains<T>,
    control: ControlConfig<T>,
    period: T,
    reference: Option<RobotReference<T>>,
    rate: [Vec3<T>; MAX_ARMS],
    prev: RobotCommand<T>,
    last_t: Option<T>,
    /// What its robust solve needs of the configuration ([`Prepared::of`]).
    prepared: Prepared<T>,
}

impl<T: Real> RobotController<T> {
    /// The controller of robot `robot` of `fleet` (only that robot's parameters, the
    /// gains k3, k4, the `[control]` and `[simulation]` sections are used and checked),
    /// with every shape's solve.
    pub fn new(fleet: &FleetConfig<T>, robot: usize) -> Result<Self, ConfigError> {
        Self::with_shapes(fleet, robot)
    }
}

impl<T: Real, const SHAPES: u8> RobotController<T, SHAPES> {
    /// As [`RobotController::new`], with the solves of `SHAPES` only: refuses a robot
    /// of another shape ([`ConfigError::ShapeNotBuilt`]).
    pub fn with_shapes(fleet: &FleetConfig<T>, robot: usize) -> Result<Self, ConfigError> {
        fleet.validate_robot(robot)?;
        let config = *fleet.robots.get(robot).ok_or(ConfigError::TooManyRobots)?;
        kinematic::shapes::check_robot(SHAPES, robot, &config)?;
        Ok(RobotController {
            robot,
            config,
            gains: fleet.gains,
            control: fleet.control,
            period: fleet.simulation.step,
            reference: None,
            rate: [[T::ZERO; 3]; MAX_ARMS],
            prev: RobotCommand::zero(),
            last_t: None,
            prepared: Prepared::of(&fleet.control, &config),
        })
    }

    /// The robot's configuration.
    pub fn config(&self) -> &RobotConfig<T> {
        &self.config
    }

    /// The newest reference accepted.
    pub fn reference(&self) -> Option<&RobotReference<T>> {
        self.reference.as_ref()
    }

    /// Takes a new reference; refuses one for another robot, a non-finite one, or one
    /// not newer than the current (sequence number above, time not below), keeping the
    /// current one. The rate of `ḣ_ref` for extrapolation is re-estimated from the
    /// current and the new reference when they are at most the timeout apart.
    pub fn accept(&mut self, r: &RobotReference<T>) -> Result<(), ReferenceError> {
        if r.robot != self.robot || r.n_arms != self.config.n_arms {
            return Err(ReferenceError::WrongRobot);
        }
        if !r.is_finite() {
            return Err(ReferenceError::NonFinite);
        }
        let mut rate = [[T::ZERO; 3]; MAX_ARMS];
        if let Some(cur) = &self.reference {
            if !(r.seq > cur.seq && r.t >= cur.t) {
                return Err(ReferenceError::Stale);
            }
            rate = r.rate_from(cur, self.control.reference_timeout);
        }
        self.reference = Some(*r);
        self.rate = rate;
        Ok(())
    }

    /// What the controller remembers between steps.
    pub fn memory(&self) -> RobotMemory<T> {
        RobotMemory {
            reference: self.reference,
            rate: self.rate,
            prev: self.prev,
            last_t: self.last_t,
        }
    }

    /// Restores what [`RobotController::memory`] returned; refuses a reference for
    /// another robot or a non-finite one (unchanged then).
    pub fn set_memory(&mut self, m: &RobotMemory<T>) -> Result<(), ReferenceError> {
        if let Some(r) = &m.reference {
            if r.robot != self.robot || r.n_arms != self.config.n_arms {
                return Err(ReferenceError::WrongRobot);
            }
            if !r.is_finite() {
                return Err(ReferenceError::NonFinite);
            }
        }
        self.reference = m.reference;
        self.rate = m.rate;
        self.prev = m.prev;
        self.last_t = m.last_t;
        Ok(())
    }

    /// Takes this robot's parameters, the gains and the `[control]` and
    /// `[simulation]` sections from `fleet` (checked as in
    /// [`RobotController::with_shapes`]: the robot's shape must be one it has; the arm
    /// count must stay); unchanged on error. The memory is kept.
    pub fn retune(&mut self, fleet: &FleetConfig<T>) -> Result<(), ConfigError> {
        let next = Self::with_shapes(fleet, self.robot)?;
        if next.config.n_arms != self.config.n_arms {
            return Err(ConfigError::ArmCount { robot: self.robot });
        }
        (
            self.config,
            self.gains,
            self.control,
            self.period,
            self.prepared,
        ) = (
            next.config,
            next.gains,
            next.control,
            next.period,
            next.prepared,
        );
        Ok(())
    }

    /// Forgets the reference and the last command (robot at rest, waiting).
    pub fn reset(&mut self) {
        self.reference = None;
        self.rate = [[T::ZERO; 3]; MAX_ARMS];
        self.prev = RobotCommand::zero();
        self.last_t = None;
    }

    /// One control period at time `t` (s) with the robot's measured state. With a
    /// reference no older than the timeout: eq. 8 towards the reference extrapolated
    /// to `t`; without: a stop ([`Status::REFERENCE_STALE`]). On error the command is
    /// zero.
    pub fn step(
        &mut self,
        t: T,
        state: &RobotState<T>,
        out: &mut RobotOutput<T>,
    ) -> Result<Status, Error> {
        let r = self.step_inner(t, state, out);
        if r.is_err() {
            out.command = RobotCommand::zero();
            out.status = Status::default();
        }
        if Real::is_finite(t) {
            self.prev = out.command;
            self.last_t = Some(t);
        }
        r
    }

    fn step_inner(
        &self,
        t: T,
        state: &RobotState<T>,
        out: &mut RobotOutput<T>,
    ) -> Result<Status, Error> {
        if !Real::is_finite(t) || !state.is_finite(self.config.n_arms) {
            return Err(Error::NonFinite);
        }
        let dt = match self.last_t {
            Some(tp) if t > tp => t - tp,
            _ => self.period,
        };
        let mut kins = [None; MAX_ARMS];
        for ((k, arm), (q, h)) in kins
            .iter_mut()
            .zip(self.config.arms())
            .zip(state.q.iter().zip(out.ee.iter_mut()))
        {
            let a = arm_kinematics(self.config.height, arm, &state.pose, q);
            *h = a.h;
            *k = Some(a);
        }
        let mut status = Status::default();
        let fresh = self
            .reference
            .filter(|r| !(t - r.t > self.control.reference_timeout));
        let Some(r) = fresh else {
            out.reference_age = self.reference.map_or(T::of(f64::INFINITY), |r| t - r.t);
            out.h_d = out.ee;
            out.command = self.stop(state, dt, &mut status);
            status.set(Status::REFERENCE_STALE);
            out.status = status;
            return Ok(status);
        };
        out.reference_age = t - r.t;
        let hdot_ref;
        (out.h_d, hdot_ref) = r.at(t, &self.rate);
        let task = RobotTask::new(
            &self.config,
            state,
            &kins,
            (&out.h_d, &hdot_ref),
            &self.gains,
            &self.prev,
            dt,
            &self.prepared,
        );
        out.command =
            kinematic::robot_command::<T, SHAPES>(&self.control, self.robot, &task, &mut status)?;
        out.status = status;
        Ok(status)
    }

    /// The command that brings the robot to rest as fast as its acceleration limits
    /// allow (robust mode; immediately without them, and in paper mode).
    fn stop(&self, state: &RobotState<T>, dt: T, status: &mut Status) -> RobotCommand<T> {
        if self.control.mode != crate::kinds::ControlMode::Robust {
            return RobotCommand::zero();
        }
        let rates = &self.prepared.rates;
        let w = kinematic::limits::Window::new(rates, &self.config, state, &self.prev, dt);
        let mut v = nalgebra::SVector::<T, MAX_INPUTS>::zeros();
        kinematic::limits::limit_change(&w, &mut v, status);
        let mut a = [T::ZERO; MAX_INPUTS];
        a.iter_mut().zip(v.iter()).for_each(|(x, y)| *x = *y);
        kinematic::finish_command(&self.control, &self.config, &a, &self.prev, dt, status)
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::config::{ArmConfig, Trajectory};
    use crate::kinds::Platform;

    /// Two robots (a two-arm unicycle and a car-like robot) on a circle; also the
    /// fleet of the crate's decentralized-against-centralized tests.
    pub(crate) fn fleet() -> FleetConfig<f64> {
        let arm = ArmConfig::new([0.2, 0.0], [0.1, 0.35, 0.3, 0.1], [0.0, 0.6, -0.9, 0.3]);
        let mut cfg = FleetConfig::empty();
        let mut a = RobotConfig::new(Platform::Unicycle, 0.3, [0.0, -0.6, 1.5], arm);
        a.n_arms = 2;
        a.arms[1] = ArmConfig::new([0.2, 0.2], [0.1, 0.35, 0.3, 0.1], [0.3, 0.6, -0.9, 0.3]);
        let mut b = RobotConfig::new(Platform::CarLike, 0.3, [0.1, 0.7, 1.6], arm);
        b.wheelbase = 0.5;
        b.max_steer = 0.5;
        cfg.push_robot(a).unwrap();
        cfg.push_robot(b).unwrap();
        cfg.formation.shape[0] = [0.3, 0.5, 0.0];
        cfg.formation.shape[1] = [1.2, 1.5, 0.0];
        cfg.trajectory = Trajectory::circle([0.3, 0.1, 0.5], 0.4, 20.0);
        cfg
    }

    #[test]
    fn reference_extrapolation_and_rate() {
        let mut r = RobotReference::<f64>::empty(0, 2);
        r.t = 1.0;
        r.h_d = [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]];
        r.hdot_ref = [[0.1, 0.2, 0.3], [0.4, 0.5, 0.6]];
        let a = [[1.0, 0.0, -2.0], [0.0, 0.5, 0.0]];
        let (h, v) = r.at(1.5, &a);
        assert!((h[0][0] - (1.0 + 0.05 + 0.125)).abs() < 1e-15);
        assert!((h[0][2] - (3.0 + 0.15 - 0.25)).abs() < 1e-15);
        assert!((h[1][1] - (5.0 + 0.25 + 0.0625)).abs() < 1e-15);
        assert!((v[0][0] - 0.6).abs() < 1e-15 && (v[0][2] + 0.7).abs() < 1e-15);
        let mut next = r;
        next.t = 1.25;
        next.hdot_ref[0][1] = 0.3;
        let rate = next.rate_from(&r, 0.5);
        assert!((rate[0][1] - 0.4).abs() < 1e-12 && rate[0][0] == 0.0);
        // too far apart, or not after: no rate
        assert_eq!(next.rate_from(&r, 0.2), [[0.0; 3]; 2]);
        assert_eq!(r.rate_from(&next, 0.5), [[0.0; 3]; 2]);
        // exactly at the gap limit still counts
        assert!(next.rate_from(&r, 0.25)[0][1] != 0.0);
    }

    #[test]
    fn accept_refuses_wrong_stale_and_non_finite_references() {
        let cfg = fleet();
        let mut rc = RobotController::new(&cfg, 1).unwrap();
        let mut r = RobotReference::empty(1, 1);
        r.seq = 5;
        r.t = 1.0;
        assert_eq!(
            rc.accept(&RobotReference::empty(0, 1)),
            Err(ReferenceError::WrongRobot)
        );
        assert_eq!(
            rc.accept(&RobotReference::empty(1, 2)),
            Err(ReferenceError::WrongRobot)
        );
        let mut bad = r;
        bad.hdot_ref[0][2] = f64::NAN;
        assert_eq!(rc.accept(&bad), Err(ReferenceError::NonFinite));
        bad = r;
        bad.t = f64::INFINITY;
        assert_eq!(rc.accept(&bad), Err(ReferenceError::NonFinite));
        assert!(rc.reference().is_none());
        rc.accept(&r).unwrap();
        let mut older = r;
        older.seq = 5; // same number
        older.t = 2.0;
        assert_eq!(rc.accept(&older), Err(ReferenceError::Stale));
        older.seq = 6;
        older.t = 0.5; // earlier time
        assert_eq!(rc.accept(&older), Err(ReferenceError::Stale));
        let mut newer = r;
        newer.seq = 6;
        newer.t = 1.0; // same time, newer number: accepted
        newer.hdot_ref[0][0] = 1.0;
        rc.accept(&newer).unwrap();
        assert_eq!(rc.reference(), Some(&newer));
        // the rate comes from the two last references (zero gap: none)
        assert_eq!(rc.memory().rate, [[0.0; 3]; 2]);
        let mut third = newer;
        third.seq = 7;
        third.t = 1.1;
        third.hdot_ref[0][0] = 2.0;
        rc.accept(&third).unwrap();
        assert!((rc.memory().rate[0][0] - 10.0).abs() < 1e-9);
    }

    #[test]
    fn memory_round_trip_and_retune() {
        let cfg = fleet();
        let mut rc = RobotController::new(&cfg, 0).unwrap();
        let mut r = RobotReference::empty(0, 2);
        r.seq = 1;
        rc.accept(&r).unwrap();
        let mut m = rc.memory();
        m.prev.u = 0.5;
        m.last_t = Some(2.0);
        let mut other = RobotController::new(&cfg, 0).unwrap();
        other.set_memory(&m).unwrap();
        assert_eq!(other.memory(), m);
        let mut wrong = m;
        wrong.reference = Some(RobotReference::empty(1, 2));
        assert_eq!(other.set_memory(&wrong), Err(ReferenceError::WrongRobot));
        wrong.reference = Some(RobotReference::empty(0, 1));
        assert_eq!(other.set_memory(&wrong), Err(ReferenceError::WrongRobot));
        let mut nan = r;
        nan.h_d[1][0] = f64::NAN;
        wrong.reference = Some(nan);
        assert_eq!(other.set_memory(&wrong), Err(ReferenceError::NonFinite));
        assert_eq!(other.memory(), m, "unchanged on error");
        let mut c2 = cfg;
        c2.gains.k3 = [0.1; 3];
        other.retune(&c2).unwrap();
        assert_eq!(other.gains.k3, [0.1; 3]);
        assert_eq!(other.memory(), m, "memory kept");
        c2.robots[0].n_arms = 1;
        assert_eq!(other.retune(&c2), Err(ConfigError::ArmCount { robot: 0 }));
    }
}
