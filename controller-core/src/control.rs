//! The controller step: the layers composed (DESIGN §4) — task planning
//! ([`crate::planning`]) gives ζ_d, ζ̇_d; the robot layer ([`crate::robot`]) the
//! measured end-effectors; the formation law ([`crate::formation`], eq. 7) the
//! end-effector references; the kinematic law ([`crate::kinematic`], eq. 8) each
//! robot's command.

use crate::config::{ConfigError, FleetConfig, MAX_ARMS, MAX_EE, MAX_ROBOTS, MAX_ZETA};
use crate::error::Error;
use crate::formation::{formation_law, Formation, LawOutput, Points, Vec3, Zeta};
use crate::kinds::TrajectoryKind;
use crate::kinematic::{robot_command, task_velocity, RobotTask};
use crate::planning;
use crate::robot::{fleet_kinematics, ArmKinematics, RobotCommand, RobotState};
use crate::scalar::Real;
use crate::status::Status;

/// An external reference: ζ_d and ζ̇_d (first 3M entries), for trajectory `external`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reference<T> {
    /// Desired formation ζ_d (m, rad).
    pub zeta_d: Zeta<T>,
    /// Its derivative ζ̇_d (m/s, rad/s).
    pub zeta_d_dot: Zeta<T>,
}

impl<T: Real> Reference<T> {
    /// All zeros.
    pub fn zero() -> Self {
        Reference {
            zeta_d: [T::ZERO; MAX_ZETA],
            zeta_d_dot: [T::ZERO; MAX_ZETA],
        }
    }
}

/// Everything one controller step produces. After an error only `commands` is
/// meaningful (all zero: a stopped fleet).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Output<T> {
    /// Velocity commands per robot.
    pub commands: [RobotCommand<T>; MAX_ROBOTS],
    /// Measured end-effector positions h (forward kinematics of the state), m.
    pub ee: Points<T>,
    /// Desired end-effector positions h_d = f⁻¹(ζ_d), m.
    pub ee_d: Points<T>,
    /// Measured formation ζ = f(h).
    pub zeta: Zeta<T>,
    /// Desired formation ζ_d.
    pub zeta_d: Zeta<T>,
    /// Its derivative ζ̇_d.
    pub zeta_d_dot: Zeta<T>,
    /// Formation error ζ̃ = ζ_d − ζ, angles wrapped to (−π, π].
    pub error: Zeta<T>,
    /// Lyapunov function V = ½ ζ̃ᵀζ̃ (paper eq. 6).
    pub lyapunov: T,
    /// Conditions met in the step (every robot's, and the formation's).
    pub status: Status,
    /// Conditions met by each robot's command (DAMPED, STEER_CLAMPED, LIMITED,
    /// JOINT_LIMITED, ACCEL_LIMITED).
    pub robot_status: [Status; MAX_ROBOTS],
}

impl<T: Real> Output<T> {
    /// All zeros.
    pub fn zero() -> Self {
        Output {
            commands: [RobotCommand::zero(); MAX_ROBOTS],
            ee: [[T::ZERO; 3]; MAX_EE],
            ee_d: [[T::ZERO; 3]; MAX_EE],
            zeta: [T::ZERO; MAX_ZETA],
            zeta_d: [T::ZERO; MAX_ZETA],
            zeta_d_dot: [T::ZERO; MAX_ZETA],
            error: [T::ZERO; MAX_ZETA],
            lyapunov: T::ZERO,
            status: Status::default(),
            robot_status: [Status::default(); MAX_ROBOTS],
        }
    }
}

/// What the controller remembers between periods (DESIGN §4.7): the commands it
/// last issued and when. The acceleration limits act on the change from them; after
/// construction, [`Controller::reset`] or an error the robots are taken to be at rest.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct History<T> {
    /// The last commands (zero: at rest).
    pub commands: [RobotCommand<T>; MAX_ROBOTS],
    /// When they were issued, s (`None`: never; the first period is `[simulation] step`).
    pub t: Option<T>,
}

impl<T: Real> History<T> {
    /// Robots at rest, no command issued yet.
    pub fn rest() -> Self {
        History {
            commands: [RobotCommand::zero(); MAX_ROBOTS],
            t: None,
        }
    }
}

/// The multi-layer controller: planning → formation law → kinematic law.
/// Between steps it remembers only its last commands and their time ([`History`]),
/// which the robust mode's acceleration limits need.
///
/// ```
/// use comanip_core::{ArmConfig, Controller, FleetConfig, Output, Platform, RobotConfig, RobotState};
///
/// // Two single-arm robots holding a 1.2 m bar, the point of interest held still.
/// let mut cfg = FleetConfig::<f64>::empty();
/// let arm = ArmConfig::new([0.2, 0.0], [0.1, 0.35, 0.3, 0.1], [0.0, 0.6, -0.9, 0.3]);
/// cfg.push_robot(RobotConfig::new(Platform::Unicycle, 0.3, [0.0, -0.6, 1.57], arm))?;
/// cfg.push_robot(RobotConfig::new(Platform::Omnidirectional, 0.3, [0.0, 0.6, 1.57], arm))?;
/// cfg.formation.shape[0] = [1.2, 1.5708, 0.0];
/// cfg.trajectory.center = [0.2, 0.0, 0.55];
/// let mut ctl = Controller::new(cfg)?;
///
/// let states: Vec<RobotState<f64>> = cfg.robots().iter().map(RobotState::initial).collect();
/// let mut out = Output::zero();
/// ctl.step(0.0, &states, None, &mut out).expect("a valid step");
/// assert!(out.commands[0].u.is_finite() && out.lyapunov >= 0.0);
/// # Ok::<(), comanip_core::ConfigError>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Controller<T> {
    cfg: FleetConfig<T>,
    formation: Formation,
    history: History<T>,
}

impl<T: Real> Controller<T> {
    /// A controller for a validated configuration.
    pub fn new(cfg: FleetConfig<T>) -> Result<Self, ConfigError> {
        cfg.validate()?;
        Ok(Controller {
            formation: Formation {
                m: cfg.n_ee(),
                weighting: cfg.formation.weighting,
            },
            cfg,
            history: History::rest(),
        })
    }

    /// What the controller remembers from the last step.
    pub fn history(&self) -> &History<T> {
        &self.history
    }

    /// Replaces what the controller remembers (an FMU state being restored, or a
    /// master that evaluates one period twice).
    pub fn set_history(&mut self, h: History<T>) {
        self.history = h;
    }

    /// Forgets the last commands: the robots are taken to be at rest.
    pub fn reset(&mut self) {
        self.history = History::rest();
    }

    /// The configuration.
    pub fn config(&self) -> &FleetConfig<T> {
        &self.cfg
    }

    /// The formation chain.
    pub fn formation(&self) -> &Formation {
        &self.formation
    }

    /// Replaces the tunable parameters (the schema's tunable rows: gains, trajectory
    /// parameters, formation shape and θ mode, robust-mode parameters) by those of
    /// `cfg` after validating; the geometry, mode and trajectory kind stay.
    /// On error the controller is unchanged.
    pub fn retune(&mut self, cfg: &FleetConfig<T>) -> Result<(), ConfigError> {
        let mut next = self.cfg;
        next.copy_tunable(cfg);
        next.validate()?;
        self.cfg = next;
        Ok(())
    }

    /// ζ_d and ζ̇_d at time `t`: from the planner, or from `reference` for `external`.
    fn desired(
        &self,
        t: T,
        reference: Option<&Reference<T>>,
        out: &mut Output<T>,
    ) -> Result<(), Error> {
        let n = self.cfg.n_zeta();
        match (self.cfg.trajectory.kind, reference) {
            (TrajectoryKind::External, Some(r)) => {
                let zd = r.zeta_d.get(..n).ok_or(Error::Reference)?;
                let zdd = r.zeta_d_dot.get(..n).ok_or(Error::Reference)?;
                if !zd.iter().chain(zdd).all(|x| Real::is_finite(*x)) {
                    return Err(Error::NonFinite);
                }
                out.zeta_d = r.zeta_d;
                out.zeta_d_dot = r.zeta_d_dot;
                Ok(())
            }
            (TrajectoryKind::External, None) => Err(Error::Reference),
            _ => {
                planning::desired(
                    &self.cfg.trajectory,
                    &self.cfg.formation,
                    self.formation.m,
                    t,
                    &mut out.zeta_d,
                    &mut out.zeta_d_dot,
                );
                Ok(())
            }
        }
    }

    /// Task planning and the formation law (eq. 7) at measured end-effector positions
    /// `h`: fills ζ, ζ_d, ζ̇_d, ζ̃, V and h_d = f⁻¹(ζ_d) in `out`, and writes
    /// `ẋ_ref = J_F⁻¹(ζ) (ζ̇_d + K1 tanh(K2 ζ̃))` into `xdot_ref[..M]`.
    pub fn formation_law(
        &self,
        t: T,
        h: &[Vec3<T>],
        reference: Option<&Reference<T>>,
        out: &mut Output<T>,
        xdot_ref: &mut Points<T>,
    ) -> Result<Status, Error> {
        let m = self.formation.m;
        if !Real::is_finite(t) {
            return Err(Error::NonFinite);
        }
        if h.len() < m || !h.iter().take(m).flatten().all(|x| Real::is_finite(*x)) {
            return Err(Error::NonFinite);
        }
        self.desired(t, reference, out)?;
        let law = LawOutput {
            zeta: &mut out.zeta,
            error: &mut out.error,
            lyapunov: &mut out.lyapunov,
            ee_d: &mut out.ee_d,
            xdot_ref,
        };
        let cond = formation_law(
            &self.formation,
            &self.cfg.gains,
            h,
            &out.zeta_d,
            &out.zeta_d_dot,
            law,
        )?;
        let mut status = Status::default();
        if cond.near_singular {
            status.set(Status::NEAR_SINGULAR);
        }
        Ok(status)
    }

    /// One control period at time `t` (s) with the measured robot `states`
    /// (at least `n_robots` entries) and, for trajectory `external`, the reference.
    /// The commands hold until the next step; the controller remembers them.
    /// On error every command in `out` is zero (remembered as such) and the error
    /// says why.
    pub fn step(
        &mut self,
        t: T,
        states: &[RobotState<T>],
        reference: Option<&Reference<T>>,
        out: &mut Output<T>,
    ) -> Result<Status, Error> {
        let r = self.step_inner(t, states, reference, out);
        match r {
            Ok(s) => out.status = s,
            Err(_) => {
                out.commands = [RobotCommand::zero(); MAX_ROBOTS];
                out.status = Status::default();
                out.robot_status = [Status::default(); MAX_ROBOTS];
            }
        }
        if Real::is_finite(t) {
            self.history = History {
                commands: out.commands,
                t: Some(t),
            };
        }
        r
    }

    /// The period a step at `t` holds for: the time since the last step, or
    /// `[simulation] step` for the first one (or when time did not advance).
    fn period(&self, t: T) -> T {
        match self.history.t {
            Some(tp) if t > tp => t - tp,
            _ => self.cfg.simulation.step,
        }
    }

    fn step_inner(
        &self,
        t: T,
        states: &[RobotState<T>],
        reference: Option<&Reference<T>>,
        out: &mut Output<T>,
    ) -> Result<Status, Error> {
        let robots = self.cfg.robots();
        if states.len() < robots.len() {
            return Err(Error::Count {
                expected: robots.len(),
                given: states.len(),
            });
        }
        if !robots
            .iter()
            .zip(states)
            .all(|(r, s)| s.is_finite(r.n_arms))
        {
            return Err(Error::NonFinite);
        }
        let mut kin: [Option<ArmKinematics<T>>; MAX_EE] = [None; MAX_EE];
        let m = fleet_kinematics(&self.cfg, states, &mut kin);
        for (h, k) in out.ee.iter_mut().zip(kin.iter()).take(m) {
            if let Some(k) = k {
                *h = k.h;
            }
        }
        let mut xdot_ref = [[T::ZERO; 3]; MAX_EE];
        let ee = out.ee;
        let mut status = self.formation_law(t, &ee, reference, out, &mut xdot_ref)?;
        let dt = self.period(t);
        let mut e = 0;
        for (i, (rc, st)) in robots.iter().zip(states).enumerate() {
            let prev = self
                .history
                .commands
                .get(i)
                .copied()
                .unwrap_or(RobotCommand::zero());
            let mut task = RobotTask {
                config: rc,
                state: st,
                kins: [None; MAX_ARMS],
                target: [[T::ZERO; 3]; MAX_ARMS],
                prev: &prev,
                dt,
            };
            for a in 0..rc.n_arms {
                let (Some(Some(k)), Some(hd), Some(xr)) =
                    (kin.get(e), out.ee_d.get(e), xdot_ref.get(e))
                else {
                    continue;
                };
                if let (Some(tg), Some(slot)) = (task.target.get_mut(a), task.kins.get_mut(a)) {
                    *tg = task_velocity(&self.cfg.gains, &k.h, hd, xr);
                    *slot = Some(*k);
                }
                e += 1;
            }
            let mut robot_status = Status::default();
            let cmd = robot_command(&self.cfg.control, i, &task, &mut robot_status)?;
            status.merge(robot_status);
            if let (Some(c), Some(s)) = (out.commands.get_mut(i), out.robot_status.get_mut(i)) {
                *c = cmd;
                *s = robot_status;
            }
        }
        for c in out.commands.iter_mut().skip(robots.len()) {
            *c = RobotCommand::zero();
        }
        Ok(status)
    }
}
