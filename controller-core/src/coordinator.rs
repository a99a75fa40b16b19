//! The formation coordinator (DESIGN §4, §12): task planning and the formation law,
//! eq. 7, for the whole fleet. From the end-effector positions it receives it computes
//! each end-effector's reference `h_d`, `ḣ_ref`; in a decentralized deployment it
//! sends them to the robots' own controllers ([`crate::robot_controller`]), in the
//! centralized [`crate::Controller`] they go straight to the kinematic law.

use crate::config::{ConfigError, FleetConfig, MAX_ARMS};
use crate::error::Error;
use crate::formation::{formation_law, Formation, LawOutput, Points, Vec3};
use crate::kinds::TrajectoryKind;
use crate::output::{Output, Reference};
use crate::planning;
use crate::robot_controller::RobotReference;
use crate::scalar::Real;
use crate::status::Status;

/// Task planning and the formation law for a fleet.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coordinator<T> {
    cfg: FleetConfig<T>,
    formation: Formation,
}

impl<T: Real> Coordinator<T> {
    /// A coordinator for a validated configuration.
    pub fn new(cfg: FleetConfig<T>) -> Result<Self, ConfigError> {
        cfg.validate()?;
        Ok(Self::of_valid(&cfg))
    }

    /// A coordinator for a configuration [`FleetConfig::validate`] has accepted (the
    /// caller checks), copied from `cfg`. Inlined, so that a caller writing it into
    /// its destination copies the configuration once, straight there.
    #[inline(always)]
    pub(crate) fn of_valid(cfg: &FleetConfig<T>) -> Self {
        Coordinator {
            formation: Formation {
                m: cfg.n_ee(),
                weighting: cfg.formation.weighting,
            },
            cfg: *cfg,
        }
    }

    /// The configuration.
    pub fn config(&self) -> &FleetConfig<T> {
        &self.cfg
    }

    /// The formation chain.
    pub fn formation(&self) -> &Formation {
        &self.formation
    }

    /// Replaces the tunable parameters by those of `cfg` (see
    /// [`crate::Controller::retune`]); unchanged on error.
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
        match (self.cfg.trajectory.kind, reference) {
            (TrajectoryKind::External, Some(r)) => {
                // 3M, M cached at construction (a retune keeps the arms).
                let n = 3 * self.formation.m;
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

    /// Task planning and the formation law (eq. 7) at time `t` (s) and measured
    /// end-effector positions `h` (M entries, m): fills ζ, ζ_d, ζ̇_d, ζ̃, V and h_d = f⁻¹(ζ_d) in `out`, and writes
    /// `ẋ_ref = J_F⁻¹(ζ) (ζ̇_d + K1 tanh(K2 ζ̃))` into `xdot_ref[..M]`.
    #[inline(always)]
    pub fn step(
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

    /// The reference of robot `robot` from a coordinator step at time `t` (s): its
    /// end-effectors' `h_d` and `ḣ_ref` in `out.ee_d` and `xdot_ref`, stamped with `t`
    /// and sequence number `seq`. `None` for a robot the fleet does not have.
    pub fn reference(
        &self,
        robot: usize,
        t: T,
        seq: u32,
        out: &Output<T>,
        xdot_ref: &Points<T>,
    ) -> Option<RobotReference<T>> {
        let first: usize = self.cfg.robots().iter().take(robot).map(|r| r.n_arms).sum();
        let rc = self.cfg.robots().get(robot)?;
        let mut r = RobotReference::empty(robot, rc.n_arms);
        r.t = t;
        r.seq = seq;
        for a in 0..rc.n_arms.min(MAX_ARMS) {
            let e = first + a;
            if let (Some(hd), Some(xr), Some(d), Some(v)) = (
                out.ee_d.get(e),
                xdot_ref.get(e),
                r.h_d.get_mut(a),
                r.hdot_ref.get_mut(a),
            ) {
                *d = *hd;
                *v = *xr;
            }
        }
        Some(r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{ArmConfig, RobotConfig, MAX_EE};
    use crate::kinds::Platform;

    fn coordinator() -> Coordinator<f64> {
        let arm = ArmConfig::new([0.2, 0.0], [0.1, 0.35, 0.3, 0.1], [0.0, 0.6, -0.9, 0.3]);
        let mut cfg = FleetConfig::empty();
        for y in [-0.6, 0.6] {
            let r = RobotConfig::new(Platform::Unicycle, 0.3, [0.0, y, 1.5], arm);
            cfg.push_robot(r).unwrap();
        }
        cfg.formation.shape[0] = [1.2, 1.5, 0.0];
        Coordinator::new(cfg).unwrap()
    }

    #[test]
    fn bad_inputs_and_the_near_singular_flag() {
        let c = coordinator();
        let (mut out, mut xr) = (Output::zero(), [[0.0; 3]; MAX_EE]);
        let h = [[0.0, 0.0, 0.5], [0.1, 1.2, 0.5]];
        let s = c.step(0.0, &h, None, &mut out, &mut xr).unwrap();
        assert!(!s.has(Status::NEAR_SINGULAR));
        assert_eq!(
            c.step(f64::NAN, &h, None, &mut out, &mut xr),
            Err(Error::NonFinite)
        );
        assert_eq!(
            c.step(0.0, &h[..1], None, &mut out, &mut xr),
            Err(Error::NonFinite)
        );
        let mut bad = h;
        bad[1][2] = f64::INFINITY;
        assert_eq!(
            c.step(0.0, &bad, None, &mut out, &mut xr),
            Err(Error::NonFinite)
        );
        let close = [[0.0, 0.0, 0.5], [0.0005, 0.0, 0.5]];
        let s = c.step(0.0, &close, None, &mut out, &mut xr).unwrap();
        assert_eq!(s, Status(Status::NEAR_SINGULAR));
        // the reference of robot 1 is end-effector 1 (0-based) of the step
        let r = c.reference(1, 0.5, 9, &out, &xr).unwrap();
        assert_eq!((r.robot, r.n_arms, r.seq, r.t), (1, 1, 9, 0.5));
        assert_eq!((r.h_d[0], r.hdot_ref[0]), (out.ee_d[1], xr[1]));
        assert_eq!(c.formation().m, 2);
    }

    /// An external reference is required, and checked up to its last component 3M − 1
    /// (M = 2 here) before it is used; the entries past 3M are not the fleet's and may
    /// be anything.
    #[test]
    fn an_external_reference_is_checked_to_its_last_component() {
        let mut cfg = *coordinator().config();
        cfg.trajectory.kind = TrajectoryKind::External;
        let c = Coordinator::new(cfg).unwrap();
        let (mut out, mut xr) = (Output::zero(), [[0.0; 3]; MAX_EE]);
        let h = [[0.0, 0.0, 0.5], [0.1, 1.2, 0.5]];
        assert_eq!(
            c.step(0.0, &h, None, &mut out, &mut xr),
            Err(Error::Reference)
        );
        let mut r = Reference::zero();
        r.zeta_d[..6].copy_from_slice(&[0.05, 0.6, 0.5, 1.2, 1.5, 0.0]);
        r.zeta_d[6] = f64::NAN;
        r.zeta_d_dot[6] = f64::INFINITY;
        assert!(c.step(0.0, &h, Some(&r), &mut out, &mut xr).is_ok());
        assert_eq!(out.zeta_d[5], 0.0);
        for bad in [f64::NAN, f64::INFINITY] {
            let mut d = r;
            d.zeta_d[5] = bad;
            let mut dd = r;
            dd.zeta_d_dot[5] = bad;
            for x in [d, dd] {
                let before = (out.zeta_d, out.zeta_d_dot);
                assert_eq!(
                    c.step(0.0, &h, Some(&x), &mut out, &mut xr),
                    Err(Error::NonFinite)
                );
                // Refused before use: the last good reference stays in the output
                // (bit for bit: it holds the NaN past 3M).
                let same =
                    |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits());
                assert!(same(&out.zeta_d, &before.0) && same(&out.zeta_d_dot, &before.1));
            }
        }
    }
}
