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

/// The kinematic law of one robot, from formation references.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobotController<T> {
    robot: usize,
    config: RobotConfig<T>,
    gains: Gains<T>,
    control: ControlConfig<T>,
    period: T,
    reference: Option<RobotReference<T>>,
    rate: [Vec3<T>; MAX_ARMS],
    prev: RobotCommand<T>,
    last_t: Option<T>,
}

impl<T: Real> RobotController<T> {
    /// The controller of robot `robot` of `fleet` (only that robot's parameters, the
    /// gains k3, k4, the `[control]` and `[simulation]` sections are used and checked).
    pub fn new(fleet: &FleetConfig<T>, robot: usize) -> Result<Self, ConfigError> {
        fleet.validate_robot(robot)?;
        let config = *fleet.robots.get(robot).ok_or(ConfigError::TooManyRobots)?;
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
    /// `[simulation]` sections from `fleet` (checked as in [`RobotController::new`];
    /// the arm count must stay); unchanged on error. The memory is kept.
    pub fn retune(&mut self, fleet: &FleetConfig<T>) -> Result<(), ConfigError> {
        let next = RobotController::new(fleet, self.robot)?;
        if next.config.n_arms != self.config.n_arms {
            return Err(ConfigError::ArmCount { robot: self.robot });
        }
        (self.config, self.gains, self.control, self.period) =
            (next.config, next.gains, next.control, next.period);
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
            kins,
            (&out.h_d, &hdot_ref),
            &self.gains,
            &self.prev,
            dt,
        );
        out.command = kinematic::robot_command(&self.control, self.robot, &task, &mut status)?;
        out.status = status;
        Ok(status)
    }

    /// The command that brings the robot to rest as fast as its acceleration limits
    /// allow (robust mode; immediately without them, and in paper mode).
    fn stop(&self, state: &RobotState<T>, dt: T, status: &mut Status) -> RobotCommand<T> {
        if self.control.mode != crate::kinds::ControlMode::Robust {
            return RobotCommand::zero();
        }
        let w = kinematic::limits::Window::new(&self.control, &self.config, state, &self.prev, dt);
        let mut v = nalgebra::SVector::<T, MAX_INPUTS>::zeros();
        kinematic::limits::limit_change(&w, &mut v, status);
        let mut a = [T::ZERO; MAX_INPUTS];
        a.iter_mut().zip(v.iter()).for_each(|(x, y)| *x = *y);
        kinematic::finish_command(&self.control, &self.config, &a, &self.prev, dt, status)
    }
}
