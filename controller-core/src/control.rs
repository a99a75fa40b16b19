//! The centralized controller (DESIGN §4): the coordinator ([`crate::coordinator`]:
//! task planning and the formation law, eq. 7) composed with every robot's kinematic
//! law ([`crate::kinematic`], eq. 8) at the same instant, from the fleet's measured
//! states (the robot layer, [`crate::robot`], gives the end-effectors).

use crate::config::{ConfigError, FleetConfig, MAX_ARMS, MAX_EE, MAX_ROBOTS};
use crate::coordinator::Coordinator;
use crate::error::Error;
use crate::formation::{Formation, Points, Vec3};
use crate::kinematic::{robot_command, RobotTask};
use crate::robot::{fleet_kinematics, ArmKinematics, RobotCommand, RobotState};
use crate::scalar::Real;
use crate::status::Status;

pub use crate::output::{Output, Reference};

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
    coordinator: Coordinator<T>,
    history: History<T>,
}

impl<T: Real> Controller<T> {
    /// A controller for a validated configuration.
    pub fn new(cfg: FleetConfig<T>) -> Result<Self, ConfigError> {
        Ok(Controller {
            coordinator: Coordinator::new(cfg)?,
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
        self.coordinator.config()
    }

    /// The formation chain.
    pub fn formation(&self) -> &Formation {
        self.coordinator.formation()
    }

    /// The coordinator (task planning and the formation law) of this controller.
    pub fn coordinator(&self) -> &Coordinator<T> {
        &self.coordinator
    }

    /// Replaces the tunable parameters (the schema's tunable rows: gains, trajectory
    /// parameters, formation shape and θ mode, robust-mode parameters) by those of
    /// `cfg` after validating; the geometry, mode and trajectory kind stay.
    /// On error the controller is unchanged.
    pub fn retune(&mut self, cfg: &FleetConfig<T>) -> Result<(), ConfigError> {
        self.coordinator.retune(cfg)
    }

    /// Task planning and the formation law (eq. 7) at measured end-effector positions
    /// `h`: [`Coordinator::step`] of this controller's coordinator.
    pub fn formation_law(
        &self,
        t: T,
        h: &[Vec3<T>],
        reference: Option<&Reference<T>>,
        out: &mut Output<T>,
        xdot_ref: &mut Points<T>,
    ) -> Result<Status, Error> {
        self.coordinator.step(t, h, reference, out, xdot_ref)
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
        let dt = self.period(t);
        self.step_with_period(t, dt, states, reference, out)
    }

    /// As [`Controller::step`], with the period `dt` (s) the commands hold for given
    /// by the caller instead of derived from `t` and the last step's time. For a
    /// caller whose clock is more precise than `T` (the C API's `double` time in
    /// the `float` flavour): `t` then only places the trajectory, while `dt` (the
    /// acceleration limits' period, DESIGN §4.7) stays exact however large `t` is.
    /// A `dt` that is not finite and > 0 is [`Error::StepSize`].
    pub fn step_with_period(
        &mut self,
        t: T,
        dt: T,
        states: &[RobotState<T>],
        reference: Option<&Reference<T>>,
        out: &mut Output<T>,
    ) -> Result<Status, Error> {
        let r = if !Real::is_finite(t) {
            Err(Error::NonFinite)
        } else if Real::is_finite(dt) && dt > T::ZERO {
            self.step_inner(t, dt, states, reference, out)
        } else {
            Err(Error::StepSize)
        };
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
            _ => self.config().simulation.step,
        }
    }

    fn step_inner(
        &self,
        t: T,
        dt: T,
        states: &[RobotState<T>],
        reference: Option<&Reference<T>>,
        out: &mut Output<T>,
    ) -> Result<Status, Error> {
        let cfg = self.config();
        let robots = cfg.robots();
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
        let m = fleet_kinematics(cfg, states, &mut kin);
        for (h, k) in out.ee.iter_mut().zip(kin.iter()).take(m) {
            if let Some(k) = k {
                *h = k.h;
            }
        }
        let mut xdot_ref = [[T::ZERO; 3]; MAX_EE];
        let ee = out.ee;
        let mut status = self
            .coordinator
            .step(t, &ee, reference, out, &mut xdot_ref)?;
        let mut e = 0;
        for (i, (rc, st)) in robots.iter().zip(states).enumerate() {
            // The robot's slice of the coordinator's output: what its own controller
            // would receive as its reference at this instant (DESIGN §12).
            let mut kins = [None; MAX_ARMS];
            let (mut h_d, mut hdot) = ([[T::ZERO; 3]; MAX_ARMS], [[T::ZERO; 3]; MAX_ARMS]);
            for ((k, d), v) in kins
                .iter_mut()
                .zip(h_d.iter_mut())
                .zip(hdot.iter_mut())
                .take(rc.n_arms)
            {
                if let (Some(ks), Some(hd), Some(xr)) =
                    (kin.get(e), out.ee_d.get(e), xdot_ref.get(e))
                {
                    (*k, *d, *v) = (*ks, *hd, *xr);
                }
                e += 1;
            }
            let prev = self
                .history
                .commands
                .get(i)
                .copied()
                .unwrap_or(RobotCommand::zero());
            let task = RobotTask::new(rc, st, kins, (&h_d, &hdot), &cfg.gains, &prev, dt);
            let mut robot_status = Status::default();
            let cmd = robot_command(&cfg.control, i, &task, &mut robot_status)?;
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
