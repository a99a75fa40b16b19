//! The centralized controller (DESIGN §4): the coordinator ([`crate::coordinator`]:
//! task planning and the formation law, eq. 7) composed with every robot's kinematic
//! law ([`crate::kinematic`], eq. 8) at the same instant, from the fleet's measured
//! states (the robot layer, [`crate::robot`], gives the end-effectors).

use crate::config::{ConfigError, FleetConfig, MAX_EE, MAX_ROBOTS};
use crate::coordinator::Coordinator;
use crate::error::Error;
use crate::formation::{Formation, Points, Vec3};
use crate::kinematic::limits::Rates;
use crate::kinematic::null_space::Nominal;
use crate::kinematic::{robot_command, shapes, Prepared, RobotTask};
use crate::robot::{fleet_kinematics, ArmKinematics, RobotCommand, RobotState, MAX_INPUTS};
use crate::scalar::Real;
use crate::status::Status;
use core::mem::MaybeUninit;

use crate::output::{CommandSink, IntoOutput};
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
/// `SHAPES` are the robot shapes it carries solves for ([`shapes`], DESIGN §4.8):
/// every one by default; a firmware names its fleet's ([`shapes::of_fleet`]) with
/// [`Controller::with_shapes`] to link no other.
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
pub struct Controller<T, const SHAPES: u8 = { shapes::ALL }> {
    coordinator: Coordinator<T>,
    history: History<T>,
    /// What each robot's robust solve needs of the configuration (not per step).
    prepared: [Prepared<T>; MAX_ROBOTS],
    scratch: Scratch<T>,
}

/// A step's working arrays, kept in the controller so that a step does not zero-fill
/// them every period (a `memset` call each on an MCU): each step writes the entries
/// it reads. No state: any two are equal.
#[derive(Clone, Copy, Debug)]
struct Scratch<T> {
    /// The measured end-effector positions h of the step, m.
    ee: Points<T>,
    /// Their reference velocities ẋ_ref from the formation law, m/s.
    xdot_ref: Points<T>,
}

impl<T: Real> Scratch<T> {
    fn new() -> Self {
        Scratch {
            ee: [[T::ZERO; 3]; MAX_EE],
            xdot_ref: [[T::ZERO; 3]; MAX_EE],
        }
    }
}

impl<T> PartialEq for Scratch<T> {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

/// [`Prepared::of`] every robot of `cfg` (zero past them), read in place: no copy
/// of the robots' configurations on the stack.
fn prepare<T: Real>(cfg: &FleetConfig<T>) -> [Prepared<T>; MAX_ROBOTS] {
    let zero = Prepared {
        nominal: Nominal {
            x: T::ZERO,
            y: T::ZERO,
            bearing: T::ZERO,
            reach: T::ZERO,
        },
        rates: Rates {
            speed: [T::ZERO; MAX_INPUTS],
            ranged: false,
            changing: false,
        },
    };
    let mut n = [zero; MAX_ROBOTS];
    for (n, r) in n.iter_mut().zip(cfg.robots()) {
        *n = Prepared::of(&cfg.control, r);
    }
    n
}

impl<T: Real> Controller<T> {
    /// A controller for a validated configuration, with every shape's solve.
    pub fn new(cfg: FleetConfig<T>) -> Result<Self, ConfigError> {
        Self::with_shapes(cfg)
    }

    /// As [`Controller::with_shapes_in`], with every shape's solve.
    pub fn new_in<'s>(
        slot: &'s mut MaybeUninit<Self>,
        cfg: &FleetConfig<T>,
    ) -> Result<&'s mut Self, ConfigError> {
        Self::with_shapes_in(slot, cfg)
    }
}

impl<T: Real, const SHAPES: u8> Controller<T, SHAPES> {
    /// A controller for a validated configuration whose robots' shapes are all in
    /// `SHAPES` (else [`ConfigError::ShapeNotBuilt`]).
    pub fn with_shapes(cfg: FleetConfig<T>) -> Result<Self, ConfigError> {
        let coordinator = Coordinator::new(cfg)?;
        shapes::check(SHAPES, &cfg)?;
        Ok(Controller {
            coordinator,
            history: History::rest(),
            prepared: prepare(&cfg),
            scratch: Scratch::new(),
        })
    }

    /// As [`Controller::with_shapes`], built in `slot` instead of returned: the
    /// configuration is copied from `cfg` straight into the slot, with no by-value
    /// configuration or `Result<Controller>` on the stack (≈ 6 KB each in f32) — for an
    /// MCU that keeps the controller in a static. On error the slot is left as it was.
    ///
    /// ```
    /// use comanip_core::{ArmConfig, Controller, FleetConfig, Platform, RobotConfig};
    /// use core::mem::MaybeUninit;
    ///
    /// let mut cfg = FleetConfig::<f32>::empty();
    /// let arm = ArmConfig::new([0.2, 0.0], [0.1, 0.35, 0.3, 0.1], [0.0, 0.6, -0.9, 0.3]);
    /// cfg.push_robot(RobotConfig::new(Platform::Unicycle, 0.3, [0.0, -0.6, 1.57], arm))?;
    /// cfg.push_robot(RobotConfig::new(Platform::Unicycle, 0.3, [0.0, 0.6, 1.57], arm))?;
    /// cfg.formation.shape[0] = [1.2, 1.5708, 0.0];
    /// // e.g. `static mut SLOT` on an MCU
    /// let mut slot = MaybeUninit::uninit();
    /// let ctl = Controller::new_in(&mut slot, &cfg)?;
    /// assert_eq!(ctl.config(), &cfg);
    /// assert_eq!(ctl, &Controller::new(cfg)?);
    /// // a configuration `new` refuses is refused here too
    /// cfg.formation.shape[0] = [0.0, 1.5708, 0.0];
    /// assert!(Controller::new_in(&mut MaybeUninit::uninit(), &cfg).is_err());
    /// # Ok::<(), comanip_core::ConfigError>(())
    /// ```
    pub fn with_shapes_in<'s>(
        slot: &'s mut MaybeUninit<Self>,
        cfg: &FleetConfig<T>,
    ) -> Result<&'s mut Self, ConfigError> {
        cfg.validate()?;
        shapes::check(SHAPES, cfg)?;
        Ok(slot.write(Controller {
            coordinator: Coordinator::of_valid(cfg),
            history: History::rest(),
            prepared: prepare(cfg),
            scratch: Scratch::new(),
        }))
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
        self.coordinator.retune(cfg)?;
        self.prepared = prepare(self.config());
        Ok(())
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
        self.step_into(t, states, reference, out, &mut IntoOutput)
    }

    /// As [`Controller::step`], with the commands written to `commands`
    /// ([`CommandSink`]) instead of `out.commands` (the controller FMU writes them
    /// straight into its flat array of output values). On error the fleet's robots'
    /// commands are zero there too.
    #[inline]
    pub fn step_into<S, W>(
        &mut self,
        t: T,
        states: &[S],
        reference: Option<&Reference<T>>,
        out: &mut Output<T>,
        commands: &mut W,
    ) -> Result<Status, Error>
    where
        S: AsRef<RobotState<T>>,
        W: CommandSink<T> + ?Sized,
    {
        let dt = self.period(t);
        self.step_with_period_into(t, dt, states, reference, out, commands)
    }

    /// As [`Controller::step`], with the period `dt` (s) the commands hold for given
    /// by the caller instead of derived from `t` and the last step's time. For a
    /// caller whose clock is more precise than `T` (the C API's `double` time in
    /// the `float` flavour): `t` then only places the trajectory, while `dt` (the
    /// acceleration limits' period, DESIGN §4.7) stays exact however large `t` is.
    /// A `dt` that is not finite and > 0 is [`Error::StepSize`]. `states` may be
    /// anything that holds a robot's state (the C API passes its callers' measurements,
    /// read in place).
    pub fn step_with_period<S: AsRef<RobotState<T>>>(
        &mut self,
        t: T,
        dt: T,
        states: &[S],
        reference: Option<&Reference<T>>,
        out: &mut Output<T>,
    ) -> Result<Status, Error> {
        self.step_with_period_into(t, dt, states, reference, out, &mut IntoOutput)
    }

    /// As [`Controller::step_with_period`], with the commands written to `commands`
    /// ([`CommandSink`]) instead of `out.commands` (the C API writes its callers'
    /// command array in place). On error the fleet's robots' commands are zero there
    /// too.
    #[inline]
    pub fn step_with_period_into<S, W>(
        &mut self,
        t: T,
        dt: T,
        states: &[S],
        reference: Option<&Reference<T>>,
        out: &mut Output<T>,
        commands: &mut W,
    ) -> Result<Status, Error>
    where
        S: AsRef<RobotState<T>>,
        W: CommandSink<T> + ?Sized,
    {
        let r = if !Real::is_finite(t) {
            Err(Error::NonFinite)
        } else if Real::is_finite(dt) && dt > T::ZERO {
            self.step_inner(t, dt, states, reference, out, commands)
        } else {
            Err(Error::StepSize)
        };
        match r {
            Ok(s) => out.status = s,
            Err(_) => {
                out.commands = [RobotCommand::zero(); MAX_ROBOTS];
                out.status = Status::default();
                out.robot_status = [Status::default(); MAX_ROBOTS];
                commands.stop(out, self.config().n_robots);
            }
        }
        if Real::is_finite(t) {
            if r.is_err() {
                // The stop is remembered (a success remembered its commands in
                // `step_inner`); only the fleet's robots: the others stay at rest.
                let n = self.config().n_robots;
                for h in self.history.commands.iter_mut().take(n) {
                    *h = RobotCommand::zero();
                }
            }
            self.history.t = Some(t);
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

    /// The step proper; on success each robot's command is also in the history
    /// (the caller zeroes both on error). Out of line: one function for every caller
    /// (the M4F firmware's loop, which inlines everything else, spills less around
    /// it).
    #[inline(never)]
    fn step_inner<S: AsRef<RobotState<T>>, W: CommandSink<T> + ?Sized>(
        &mut self,
        t: T,
        dt: T,
        states: &[S],
        reference: Option<&Reference<T>>,
        out: &mut Output<T>,
        commands: &mut W,
    ) -> Result<Status, Error> {
        let cfg = self.coordinator.config();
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
            .all(|(r, s)| s.as_ref().is_finite(r.n_arms))
        {
            return Err(Error::NonFinite);
        }
        let mut kin: [Option<ArmKinematics<T>>; MAX_EE] = [None; MAX_EE];
        let m = fleet_kinematics(cfg, states, &mut kin);
        // h in the scratch array (the coordinator writes `out`), and into `out.ee`.
        let Scratch { ee, xdot_ref } = &mut self.scratch;
        for ((h, o), k) in ee.iter_mut().zip(out.ee.iter_mut()).zip(kin.iter()).take(m) {
            if let Some(k) = k {
                (*h, *o) = (k.h, k.h);
            }
        }
        let h = ee.get(..m).unwrap_or(&ee[..]);
        let mut status = self.coordinator.step(t, h, reference, out, xdot_ref)?;
        let mut e = 0;
        let per_robot = robots
            .iter()
            .zip(states)
            .zip(&self.prepared)
            .zip(self.history.commands.iter_mut());
        for (i, (((rc, st), prepared), last)) in per_robot.enumerate() {
            // The robot's slice of the coordinator's output: what its own controller
            // would receive as its reference at this instant (DESIGN §12).
            let arms = e..e + rc.n_arms;
            e += rc.n_arms;
            let kins = kin.get(arms.clone()).unwrap_or(&[]);
            let h_d = out.ee_d.get(arms.clone()).unwrap_or(&[]);
            let hdot = xdot_ref.get(arms).unwrap_or(&[]);
            let prev = *last;
            let st = st.as_ref();
            let task = RobotTask::new(rc, st, kins, (h_d, hdot), &cfg.gains, &prev, dt, prepared);
            let mut robot_status = Status::default();
            let cmd = robot_command::<T, SHAPES>(&cfg.control, i, &task, &mut robot_status)?;
            status.merge(robot_status);
            *last = cmd;
            if let Some(s) = out.robot_status.get_mut(i) {
                *s = robot_status;
            }
            commands.put(out, i, cmd);
        }
        Ok(status)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{ArmConfig, RobotConfig, Trajectory};
    use crate::kinds::{ControlMode, Platform, TrajectoryKind};

    fn fleet() -> FleetConfig<f64> {
        let arm = ArmConfig::new([0.2, 0.0], [0.1, 0.35, 0.3, 0.1], [0.0, 0.6, -0.9, 0.3]);
        let mut cfg = FleetConfig::empty();
        let mut a = RobotConfig::new(Platform::Unicycle, 0.3, [0.0, -0.6, 1.5], arm);
        a.max_accel = 1.0;
        let b = RobotConfig::new(Platform::Omnidirectional, 0.3, [0.1, 0.7, 1.6], arm);
        cfg.push_robot(a).unwrap();
        cfg.push_robot(b).unwrap();
        cfg.formation.shape[0] = [1.2, 1.5, 0.0];
        cfg.trajectory = Trajectory::hold([1.0, 0.3, 0.6]);
        cfg
    }

    fn states(cfg: &FleetConfig<f64>) -> [RobotState<f64>; 2] {
        [
            RobotState::initial(&cfg.robots[0]),
            RobotState::initial(&cfg.robots[1]),
        ]
    }

    #[test]
    fn the_period_is_the_time_since_the_last_step() {
        let cfg = fleet();
        let st = states(&cfg);
        let mut ctl = Controller::new(cfg).unwrap();
        let mut out = Output::zero();
        // first step: [simulation] step = 0.01 s at 1 m/s² from rest: |u| ≤ 0.01
        ctl.step(0.0, &st, None, &mut out).unwrap();
        assert!(out.robot_status[0].has(Status::ACCEL_LIMITED));
        assert!((out.commands[0].u.abs() - 0.01).abs() < 1e-12);
        assert_eq!(ctl.history().t, Some(0.0));
        assert_eq!(ctl.history().commands[0], out.commands[0]);
        let u0 = out.commands[0].u;
        // 0.05 s later: the change may be 0.05 m/s
        ctl.step(0.05, &st, None, &mut out).unwrap();
        assert!((out.commands[0].u - u0 - 0.05 * u0.signum()).abs() < 1e-12);
        // the same time again: not a zero period, the configured step
        let u1 = out.commands[0].u;
        ctl.step(0.05, &st, None, &mut out).unwrap();
        assert!((out.commands[0].u - u1 - 0.01 * u1.signum()).abs() < 1e-12);
        // set_history: the limits act on the change from the commands given
        let mut h = *ctl.history();
        h.commands[0].u = 0.0;
        h.t = Some(0.0);
        ctl.set_history(h);
        assert_eq!(ctl.history(), &h);
        ctl.step(0.02, &st, None, &mut out).unwrap();
        assert!((out.commands[0].u.abs() - 0.02).abs() < 1e-12);
        // reset: at rest, no time
        ctl.reset();
        assert_eq!(ctl.history(), &History::rest());
        ctl.step(0.03, &st, None, &mut out).unwrap();
        assert!((out.commands[0].u.abs() - 0.01).abs() < 1e-12);
    }

    #[test]
    fn a_given_period_must_be_finite_and_positive() {
        let cfg = fleet();
        let st = states(&cfg);
        let mut ctl = Controller::new(cfg).unwrap();
        let mut out = Output::zero();
        for dt in [0.0, -0.01, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert_eq!(
                ctl.step_with_period(0.0, dt, &st, None, &mut out),
                Err(Error::StepSize),
                "dt = {dt}"
            );
            assert!(out.commands[..2].iter().all(|c| *c == RobotCommand::zero()));
        }
        // the smallest positive period is one: 1 m/s² for 1e-300 s from rest
        ctl.step_with_period(0.0, 1e-300, &st, None, &mut out)
            .unwrap();
        assert!(out.commands[0].u.abs() <= 1e-300);
        ctl.step_with_period(0.01, 0.04, &st, None, &mut out)
            .unwrap();
        assert!(out.commands[0].u.abs() > 0.039 && out.commands[0].u.abs() <= 0.04 + 1e-12);
    }

    #[test]
    fn equality_is_of_the_state_not_of_a_steps_working_arrays() {
        let cfg = fleet();
        let st = states(&cfg);
        let mut stepped = Controller::new(cfg).unwrap();
        let mut out = Output::zero();
        stepped.step(0.0, &st, None, &mut out).unwrap();
        assert_eq!(stepped, stepped.clone());
        // back at rest: the same state as a new controller, whatever the step left
        stepped.reset();
        assert_eq!(stepped, Controller::new(cfg).unwrap());
    }

    #[test]
    fn an_error_stops_every_robot_and_is_remembered() {
        let cfg = fleet();
        let mut st = states(&cfg);
        let mut ctl = Controller::new(cfg).unwrap();
        let mut out = Output::zero();
        ctl.step(0.0, &st, None, &mut out).unwrap();
        assert!(out.commands[1].u != 0.0);
        st[1].q[0][2] = f64::NAN;
        assert_eq!(ctl.step(0.01, &st, None, &mut out), Err(Error::NonFinite));
        assert_eq!(out.commands, [RobotCommand::zero(); MAX_ROBOTS]);
        assert_eq!(out.status, Status::default());
        assert_eq!(out.robot_status, [Status::default(); MAX_ROBOTS]);
        assert_eq!(ctl.history().commands, [RobotCommand::zero(); MAX_ROBOTS]);
        assert_eq!(ctl.history().t, Some(0.01));
        assert_eq!(
            ctl.step(0.02, &st[..1], None, &mut out),
            Err(Error::Count {
                expected: 2,
                given: 1
            })
        );
        // a non-finite time is not remembered
        let st = states(&cfg);
        assert_eq!(
            ctl.step(f64::NAN, &st, None, &mut out),
            Err(Error::NonFinite)
        );
        assert_eq!(ctl.history().t, Some(0.02));
    }

    #[test]
    fn a_step_writes_the_fleets_commands_and_an_error_all() {
        let cfg = fleet();
        let mut st = states(&cfg);
        let mut ctl = Controller::new(cfg).unwrap();
        let mut out = Output::zero();
        let mut mark = RobotCommand::zero();
        mark.u = 7.0;
        out.commands[2] = mark;
        ctl.step(0.0, &st, None, &mut out).unwrap();
        assert!(out.commands[0].u != 0.0 && out.commands[1].u != 0.0);
        assert_eq!(out.commands[2], mark, "past the fleet: as it was");
        assert_eq!(&ctl.history().commands[..2], &out.commands[..2]);
        assert_eq!(ctl.history().commands[2], RobotCommand::zero());
        st[0].pose[0] = f64::INFINITY;
        assert!(ctl.step(0.01, &st, None, &mut out).is_err());
        assert_eq!(out.commands[2], RobotCommand::zero(), "an error: all zero");
    }

    #[test]
    fn retune_changes_the_gains_and_keeps_the_rest() {
        let cfg = fleet();
        let mut ctl = Controller::new(cfg).unwrap();
        let mut c2 = cfg;
        c2.gains.k1 = [0.9; crate::config::MAX_ZETA];
        c2.robots[0].height = 5.0; // geometry: not tunable, stays
        ctl.retune(&c2).unwrap();
        assert_eq!(ctl.config().gains.k1, c2.gains.k1);
        assert_eq!(ctl.config().robots[0].height, 0.3);
        assert_eq!(ctl.coordinator().config(), ctl.config());
        let mut bad = cfg;
        bad.control.platform_weight = -1.0;
        assert!(ctl.retune(&bad).is_err());
        assert_eq!(ctl.config().gains.k1, c2.gains.k1, "unchanged on error");
        assert_eq!(ctl.formation().m, 2);
    }

    #[test]
    fn a_retuned_speed_limit_acts_as_in_a_new_controller() {
        let mut cfg = fleet();
        cfg.control.mode = ControlMode::Robust;
        let st = states(&cfg);
        let mut tuned = cfg;
        (tuned.control.max_speed, tuned.control.max_joint_rate) = (0.001, 0.002);
        let step = |ctl: &mut Controller<f64>| {
            let mut out = Output::zero();
            ctl.step(0.0, &st, None, &mut out).unwrap();
            out.commands
        };
        let mut ctl = Controller::new(cfg).unwrap();
        let free = step(&mut ctl.clone());
        ctl.retune(&tuned).unwrap();
        let limited = step(&mut ctl);
        assert_eq!(limited, step(&mut Controller::new(tuned).unwrap()));
        let fastest =
            |c: &RobotCommand<f64>| (c.u.abs(), c.dq[0].iter().fold(0.0, |m, q| q.abs().max(m)));
        let (u, dq) = fastest(&free[0]);
        assert!(u > 0.001 && dq > 0.002, "the limits must bind: {u} {dq}");
        let (u, dq) = fastest(&limited[0]);
        assert!(u <= 0.001 && dq <= 0.002, "{u} {dq}");
    }

    #[test]
    fn a_command_that_overflows_is_an_error_not_an_infinite_command() {
        // A car-like robot's ω = u tan δ / L from a finite solve: with a huge (valid) task
        // gain, δ near its bound and held there by the steering-rate limit, it overflows.
        let mut cfg = fleet().cast::<f32>();
        cfg.control.mode = ControlMode::Robust;
        let c = &mut cfg.control;
        (c.max_speed, c.max_yaw_rate, c.max_joint_rate) = (f32::MAX, f32::MAX, f32::MAX);
        cfg.gains.k3 = [1e36; 3];
        let car = &mut cfg.robots[0];
        (car.platform, car.wheelbase, car.max_steer) = (Platform::CarLike, 1e-3, 1.5);
        (car.max_steer_rate, car.max_accel) = (0.1, f32::INFINITY);
        let st = [
            RobotState::initial(&cfg.robots[0]),
            RobotState::initial(&cfg.robots[1]),
        ];
        let mut ctl = Controller::new(cfg).unwrap();
        let mut h = History::rest();
        h.commands[0].delta = 1.5;
        ctl.set_history(h);
        let mut out = Output::zero();
        assert_eq!(
            ctl.step(0.0, &st, None, &mut out),
            Err(Error::Singular { robot: 0 })
        );
        assert!(out.commands.iter().all(RobotCommand::is_finite));
    }

    #[test]
    fn external_reference_is_required_and_checked() {
        let mut cfg = fleet();
        cfg.trajectory = Trajectory::external();
        assert_eq!(cfg.trajectory.kind, TrajectoryKind::External);
        let st = states(&cfg);
        let mut ctl = Controller::new(cfg).unwrap();
        let mut out = Output::zero();
        assert_eq!(ctl.step(0.0, &st, None, &mut out), Err(Error::Reference));
        let mut r = Reference::zero();
        r.zeta_d[..6].copy_from_slice(&[1.0, 0.3, 0.6, 1.2, 1.5, 0.0]);
        ctl.step(0.0, &st, Some(&r), &mut out).unwrap();
        assert_eq!(out.zeta_d, r.zeta_d);
        r.zeta_d_dot[5] = f64::INFINITY;
        assert_eq!(
            ctl.step(0.0, &st, Some(&r), &mut out),
            Err(Error::NonFinite)
        );
    }
}
