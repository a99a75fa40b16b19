//! Robot layer as a simulated plant: RK4 integration of every platform's true
//! motion (DESIGN §2 motion table; car-like integrates `u`, `δ`) and of the joints,
//! with the commands held constant over the step (zero-order hold, DESIGN §4.7).

use crate::config::{ConfigError, FleetConfig, RobotConfig, MAX_EE, MAX_ROBOTS};
use crate::error::Error;
use crate::formation::Points;
use crate::robot::{fleet_kinematics, state_derivative, RobotCommand, RobotState};
use crate::scalar::Real;

/// The fleet's kinematic plant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plant<T> {
    cfg: FleetConfig<T>,
    states: [RobotState<T>; MAX_ROBOTS],
    substeps: usize,
}

impl<T: Real> Plant<T> {
    /// A plant at the fleet's initial poses and joints, integrating each step with
    /// `substeps` RK4 sub-steps (`0` is taken as 1).
    pub fn new(cfg: FleetConfig<T>, substeps: usize) -> Result<Self, ConfigError> {
        cfg.validate()?;
        let mut states = [RobotState::zero(); MAX_ROBOTS];
        for (s, r) in states.iter_mut().zip(cfg.robots()) {
            *s = RobotState::initial(r);
        }
        Ok(Plant {
            cfg,
            states,
            substeps: substeps.max(1),
        })
    }

    /// The configuration.
    pub fn config(&self) -> &FleetConfig<T> {
        &self.cfg
    }

    /// RK4 sub-steps per call of [`Plant::step`].
    pub fn substeps(&self) -> usize {
        self.substeps
    }

    /// Current states (first `n_robots` entries meaningful).
    pub fn states(&self) -> &[RobotState<T>] {
        self.states.get(..self.cfg.n_robots).unwrap_or(&[])
    }

    /// Overwrites the state of robot `i`; errors on non-finite values or a bad index.
    pub fn set_state(&mut self, i: usize, s: RobotState<T>) -> Result<(), Error> {
        let n_arms = self
            .cfg
            .robots()
            .get(i)
            .ok_or(Error::NoSuchRobot { robot: i })?
            .n_arms;
        if !s.is_finite(n_arms) {
            return Err(Error::NonFinite);
        }
        if let Some(slot) = self.states.get_mut(i) {
            *slot = s;
        }
        Ok(())
    }

    /// End-effector positions of the current state; returns M.
    pub fn ee_positions(&self, out: &mut Points<T>) -> usize {
        let mut kin = [None; MAX_EE];
        let m = fleet_kinematics(&self.cfg, self.states(), &mut kin);
        for (h, k) in out.iter_mut().zip(kin.iter()) {
            if let Some(k) = k {
                *h = k.h;
            }
        }
        m
    }

    /// Advances every robot by `dt` seconds under `commands` (one per robot, held
    /// constant). Errors, leaving the state unchanged, on a non-positive or
    /// non-finite `dt`, missing or non-finite commands.
    pub fn step(&mut self, commands: &[RobotCommand<T>], dt: T) -> Result<(), Error> {
        if !(dt > T::ZERO) || !Real::is_finite(dt) {
            return Err(Error::StepSize);
        }
        let n = self.cfg.n_robots;
        if commands.len() < n {
            return Err(Error::Count {
                expected: n,
                given: commands.len(),
            });
        }
        if !commands.iter().take(n).all(|c| c.is_finite()) {
            return Err(Error::NonFinite);
        }
        let h = dt / T::of_usize(self.substeps);
        let mut next = self.states;
        for ((s, r), c) in next.iter_mut().zip(self.cfg.robots()).zip(commands) {
            for _ in 0..self.substeps {
                *s = rk4(r, s, c, h);
            }
        }
        if !next
            .iter()
            .zip(self.cfg.robots())
            .all(|(s, r)| s.is_finite(r.n_arms))
        {
            return Err(Error::NonFinite);
        }
        self.states = next;
        Ok(())
    }
}

fn axpy<T: Real>(s: &RobotState<T>, k: T, d: &RobotState<T>) -> RobotState<T> {
    let mut o = *s;
    for (x, dx) in o.pose.iter_mut().zip(d.pose.iter()) {
        *x += k * *dx;
    }
    for (q, dq) in o.q.iter_mut().flatten().zip(d.q.iter().flatten()) {
        *q += k * *dq;
    }
    o
}

/// One classical Runge–Kutta step of length `h` for one robot.
fn rk4<T: Real>(
    cfg: &RobotConfig<T>,
    s: &RobotState<T>,
    c: &RobotCommand<T>,
    h: T,
) -> RobotState<T> {
    let half = T::HALF * h;
    let k1 = state_derivative(cfg, s, c);
    let k2 = state_derivative(cfg, &axpy(s, half, &k1), c);
    let k3 = state_derivative(cfg, &axpy(s, half, &k2), c);
    let k4 = state_derivative(cfg, &axpy(s, h, &k3), c);
    let six = T::of(6.0);
    let mut o = *s;
    let comb = |a: T, b: T, cc: T, d: T| (a + T::TWO * b + T::TWO * cc + d) * h / six;
    for (i, x) in o.pose.iter_mut().enumerate() {
        let g = |k: &RobotState<T>| k.pose.get(i).copied().unwrap_or(T::ZERO);
        *x += comb(g(&k1), g(&k2), g(&k3), g(&k4));
    }
    for (a, qa) in o.q.iter_mut().enumerate() {
        for (j, q) in qa.iter_mut().enumerate() {
            let g = |k: &RobotState<T>| {
                k.q.get(a)
                    .and_then(|r| r.get(j))
                    .copied()
                    .unwrap_or(T::ZERO)
            };
            *q += comb(g(&k1), g(&k2), g(&k3), g(&k4));
        }
    }
    o
}
