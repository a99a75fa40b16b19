//! Robot layer as a simulated plant: RK4 integration of every platform's true
//! motion (DESIGN §2 motion table; car-like integrates `u`, `δ`) and of the joints,
//! with the commands held constant over the step (zero-order hold, DESIGN §4.7).

use crate::config::{ConfigError, FleetConfig, RobotConfig, MAX_EE, MAX_ROBOTS};
use crate::error::Error;
use crate::formation::Points;
use crate::robot::{fleet_kinematics, state_derivative, RobotCommand, RobotState};
use crate::scalar::Real;
use core::borrow::Borrow;
use core::mem::MaybeUninit;

/// The fleet's kinematic plant. It holds its configuration as `C`: by value (the
/// default), or borrowed (`&FleetConfig<T>`, e.g. a configuration in flash, so that
/// a firmware keeps no copy of it in RAM; see [`Plant::with_config`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plant<T, C = FleetConfig<T>> {
    cfg: C,
    states: [RobotState<T>; MAX_ROBOTS],
    substeps: usize,
}

impl<T: Real> Plant<T> {
    /// A plant at the fleet's initial poses and joints, integrating each step with
    /// `substeps` RK4 sub-steps (`0` is taken as 1).
    pub fn new(cfg: FleetConfig<T>, substeps: usize) -> Result<Self, ConfigError> {
        Self::with_config(cfg, substeps)
    }

    /// As [`Plant::new`], built in `slot` instead of returned (see
    /// [`crate::Controller::new_in`]). On error the slot is left as it was.
    pub fn new_in<'s>(
        slot: &'s mut MaybeUninit<Self>,
        cfg: &FleetConfig<T>,
        substeps: usize,
    ) -> Result<&'s mut Self, ConfigError> {
        cfg.validate()?;
        let p = slot.write(Plant {
            cfg: *cfg,
            states: [RobotState::zero(); MAX_ROBOTS],
            substeps: substeps.max(1),
        });
        for (s, r) in p.states.iter_mut().zip(cfg.robots()) {
            *s = RobotState::initial(r);
        }
        Ok(p)
    }
}

impl<T: Real, C: Borrow<FleetConfig<T>>> Plant<T, C> {
    /// As [`Plant::new`], with the configuration held as `cfg` is given: owned, or a
    /// reference (`Plant<T, &FleetConfig<T>>`, which does not copy it).
    ///
    /// ```
    /// use comanip_core::{FleetConfig, Plant};
    /// let fleet = FleetConfig::<f32>::empty();
    /// // a borrowed configuration is validated as an owned one (no robots: refused)
    /// assert_eq!(Plant::with_config(&fleet, 1).err(), Plant::new(fleet, 1).err());
    /// ```
    pub fn with_config(cfg: C, substeps: usize) -> Result<Self, ConfigError> {
        let f = cfg.borrow();
        f.validate()?;
        let mut states = [RobotState::zero(); MAX_ROBOTS];
        for (s, r) in states.iter_mut().zip(f.robots()) {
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
        self.cfg.borrow()
    }

    /// RK4 sub-steps per call of [`Plant::step`].
    pub fn substeps(&self) -> usize {
        self.substeps
    }

    /// Current states (first `n_robots` entries meaningful).
    pub fn states(&self) -> &[RobotState<T>] {
        self.states.get(..self.config().n_robots).unwrap_or(&[])
    }

    /// Overwrites the state of robot `i`; errors on non-finite values or a bad index.
    pub fn set_state(&mut self, i: usize, s: RobotState<T>) -> Result<(), Error> {
        let n_arms = self
            .config()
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
        let m = fleet_kinematics(self.config(), self.states(), &mut kin);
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
        let n = self.config().n_robots;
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
        for ((s, r), c) in next.iter_mut().zip(self.config().robots()).zip(commands) {
            for _ in 0..self.substeps {
                *s = rk4(r, s, c, h);
            }
        }
        if !next
            .iter()
            .zip(self.config().robots())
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::ArmConfig;
    use crate::kinds::Platform;
    use crate::robot::arm_kinematics;

    fn fleet() -> FleetConfig<f64> {
        let arm = ArmConfig::new([0.2, 0.0], [0.1, 0.35, 0.3, 0.1], [0.0, 0.6, -0.9, 0.3]);
        let mut cfg = FleetConfig::empty();
        let mut a = RobotConfig::new(Platform::Unicycle, 0.3, [0.0, 0.0, 0.0], arm);
        a.n_arms = 2;
        a.arms[1] = arm;
        let mut b = RobotConfig::new(Platform::CarLike, 0.3, [1.0, 2.0, 0.5], arm);
        b.wheelbase = 0.5;
        b.max_steer = 0.6;
        cfg.push_robot(a).unwrap();
        cfg.push_robot(b).unwrap();
        cfg.formation.shape[0] = [1.0, 0.0, 0.0];
        cfg.formation.shape[1] = [1.0, 1.0, 0.0];
        cfg
    }

    #[test]
    fn built_in_a_slot_it_equals_the_returned_plant() {
        let cfg = fleet();
        let mut slot = MaybeUninit::uninit();
        let p = Plant::new_in(&mut slot, &cfg, 0).unwrap();
        assert_eq!(p, &Plant::new(cfg, 0).unwrap());
        assert_eq!(p.states()[1], RobotState::initial(&cfg.robots()[1]));
        let mut bad = cfg;
        bad.n_robots = 0;
        assert!(Plant::new_in(&mut MaybeUninit::uninit(), &bad, 1).is_err());
    }

    #[test]
    fn rk4_integrates_a_constant_turn_to_the_closed_form() {
        let cfg = fleet();
        let mut plant = Plant::new(cfg, 0).unwrap();
        assert_eq!(plant.substeps(), 1, "0 sub-steps are taken as 1");
        let mut cmds = [RobotCommand::zero(); 2];
        (cmds[0].u, cmds[0].omega) = (0.5, 0.25);
        cmds[0].dq = [[0.1, -0.2, 0.05, 0.0], [0.0, 0.0, 0.3, 0.0]];
        (cmds[1].u, cmds[1].delta) = (0.4, 0.3);
        for _ in 0..50 {
            plant.step(&cmds, 0.2).unwrap();
        }
        let t = 10.0;
        let s = plant.states()[0];
        // an arc of radius u/ω; RK4's error at h = 0.2 is O(h⁴)
        let rr = 0.5 / 0.25;
        assert!((s.pose[0] - rr * f64::sin(0.25 * t)).abs() < 1e-6, "{s:?}");
        assert!((s.pose[1] - rr * (1.0 - f64::cos(0.25 * t))).abs() < 1e-6);
        assert!((s.pose[2] - 0.25 * t).abs() < 1e-12);
        assert!((s.q[0][1] - (0.6 - 0.2 * t)).abs() < 1e-12);
        assert!((s.q[1][2] - (-0.9 + 0.3 * t)).abs() < 1e-12);
        // the car: ψ̇ = u tan δ / L, an arc of radius L / tan δ from (1, 2, 0.5)
        let c = plant.states()[1];
        let w = 0.4 * f64::tan(0.3) / 0.5;
        let r = 0.4 / w;
        let psi = 0.5 + w * t;
        assert!((c.pose[2] - psi).abs() < 1e-12);
        assert!((c.pose[0] - (1.0 + r * (psi.sin() - 0.5f64.sin()))).abs() < 1e-6);
        assert!((c.pose[1] - (2.0 - r * (psi.cos() - 0.5f64.cos()))).abs() < 1e-6);
        // more sub-steps: closer to the closed form
        let mut fine = Plant::new(cfg, 4).unwrap();
        assert_eq!(fine.substeps(), 4);
        for _ in 0..50 {
            fine.step(&cmds, 0.2).unwrap();
        }
        let f = fine.states()[0];
        let err = |p: &RobotState<f64>| (p.pose[0] - rr * f64::sin(0.25 * t)).abs();
        assert!(err(&f) < err(&s) / 100.0, "{} vs {}", err(&f), err(&s));
        // end-effectors: the forward kinematics of the state
        let mut h = [[0.0; 3]; MAX_EE];
        assert_eq!(plant.ee_positions(&mut h), 3);
        let k = arm_kinematics(0.3, &cfg.robots[1].arms[0], &c.pose, &c.q[0]);
        assert_eq!(h[2], k.h);
    }

    #[test]
    fn bad_steps_and_states_are_errors_that_change_nothing() {
        let cfg = fleet();
        let mut plant = Plant::new(cfg, 2).unwrap();
        let before = *plant.states().first().unwrap();
        let cmds = [RobotCommand::zero(); 2];
        for dt in [0.0, -0.1, f64::NAN, f64::INFINITY] {
            assert_eq!(plant.step(&cmds, dt), Err(Error::StepSize));
        }
        assert_eq!(
            plant.step(&cmds[..1], 0.1),
            Err(Error::Count {
                expected: 2,
                given: 1
            })
        );
        let mut nan = cmds;
        nan[1].dq[0][0] = f64::NAN;
        assert_eq!(plant.step(&nan, 0.1), Err(Error::NonFinite));
        // a finite command whose integration overflows
        let mut huge = cmds;
        huge[0].u = 1e308;
        huge[0].omega = 1e-300;
        assert_eq!(plant.step(&huge, 1e10), Err(Error::NonFinite));
        assert_eq!(plant.states()[0], before);
        let mut s = before;
        s.q[1][0] = f64::NAN;
        assert_eq!(plant.set_state(0, s), Err(Error::NonFinite));
        assert_eq!(
            plant.set_state(2, before),
            Err(Error::NoSuchRobot { robot: 2 })
        );
        s.q[1][0] = 0.5;
        plant.set_state(0, s).unwrap();
        assert_eq!(plant.states()[0], s);
        assert_eq!(plant.states().len(), 2);
        assert_eq!(plant.config(), &cfg);
        let mut invalid = cfg;
        invalid.n_robots = 0;
        assert!(Plant::new(invalid, 1).is_err());
    }

    #[test]
    fn a_borrowed_configuration_steps_as_an_owned_one() {
        let cfg = fleet();
        let mut owned = Plant::new(cfg, 2).unwrap();
        let mut borrowed = Plant::with_config(&cfg, 2).unwrap();
        assert_eq!(borrowed.config(), owned.config());
        let mut c = [RobotCommand::zero(); 2];
        (c[0].u, c[0].omega, c[0].dq[1][2]) = (0.4, -0.3, 0.2);
        (c[1].u, c[1].delta, c[1].dq[0][0]) = (0.3, 0.2, -0.1);
        for _ in 0..5 {
            owned.step(&c, 0.05).unwrap();
            borrowed.step(&c, 0.05).unwrap();
        }
        assert_eq!(borrowed.states(), owned.states());
        assert!(borrowed.states()[1] != RobotState::initial(&cfg.robots[1]));
        let (mut a, mut b) = ([[0.0; 3]; MAX_EE], [[0.0; 3]; MAX_EE]);
        assert_eq!(borrowed.ee_positions(&mut a), owned.ee_positions(&mut b));
        assert_eq!(a, b);
        let mut invalid = cfg;
        invalid.n_robots = 0;
        assert!(Plant::with_config(&invalid, 1).is_err());
    }
}
