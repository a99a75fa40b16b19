//! The schema's derived defaults (DESIGN §6): the values a fleet file may omit that
//! depend on other values — an arm's `q_nominal` (= its initial `q`), its nominal
//! `reach` (the horizontal reach at `q_nominal`), the simulated `duration` (three laps
//! of a periodic path, at least a minute).

use crate::config::{ArmConfig, At, FleetConfig, ParamId, MAX_ZETA};
use crate::fields::FieldMut;
use crate::kinds::TrajectoryKind;
use crate::robot::arm_reach;
use crate::scalar::Real;
use crate::schema::DefaultRule;

impl<T: Real> ArmConfig<T> {
    /// An arm with its derived defaults: `q_nominal = q0` and `reach` = the
    /// horizontal reach at `q0`.
    pub fn new(mount: [T; 2], links: [T; 4], q0: [T; 4]) -> Self {
        ArmConfig {
            mount,
            links,
            q0,
            q_nominal: q0,
            reach: arm_reach(&links, &q0),
            ..Default::default()
        }
    }
}

impl<T: Real> FleetConfig<T> {
    /// Sets the parameter at `at` to its row's default, derived ones included (call
    /// them in row order: a derived default reads parameters of earlier rows).
    pub fn set_default(&mut self, at: At) {
        let row = at.param.row();
        let derived = match row.default {
            DefaultRule::Same(key) => {
                let source = ParamId::ALL
                    .iter()
                    .find(|id| id.row().section == row.section && id.row().key == key);
                let mut buf = [T::ZERO; MAX_ZETA];
                let n = source
                    .and_then(|&id| self.values(At { param: id, ..at }))
                    .map_or(0, |v| copy_prefix(&mut buf, v));
                Some((buf, n))
            }
            DefaultRule::Reach => self.reach_default(at).map(|r| ([r; MAX_ZETA], 1)),
            DefaultRule::Laps { laps, min } => {
                Some(([T::of(self.laps_default(laps, min)); MAX_ZETA], 1))
            }
            _ => None,
        };
        match (self.field_mut(at), derived) {
            (Some(FieldMut::Reals(dst)), Some((buf, n))) => {
                copy_prefix(dst, buf.get(..n).unwrap_or(&[]));
            }
            (Some(slot), None) => crate::schema::apply_default(row, slot),
            _ => {}
        }
    }

    fn reach_default(&self, at: At) -> Option<T> {
        let arm = self.robots.get(at.robot?)?.arms.get(at.arm?)?;
        Some(arm_reach(&arm.links, &arm.q_nominal))
    }

    fn laps_default(&self, laps: f64, min: f64) -> f64 {
        let t = &self.trajectory;
        match t.kind {
            TrajectoryKind::Circle | TrajectoryKind::FigureEight => {
                (laps * t.period.to_f64()).max(min)
            }
            _ => min,
        }
    }
}

/// Copies `src` into the start of `dst` as far as both go; returns the count.
fn copy_prefix<T: Copy>(dst: &mut [T], src: &[T]) -> usize {
    let n = dst.len().min(src.len());
    for (d, s) in dst.iter_mut().zip(src) {
        *d = *s;
    }
    n
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::RobotConfig;
    use crate::kinds::Platform;

    #[test]
    fn derived_defaults() {
        let mut c = FleetConfig::<f64>::empty();
        let arm = ArmConfig::new([0.2, 0.0], [0.1, 0.35, 0.3, 0.1], [0.0, 0.6, -0.9, 0.3]);
        assert_eq!(arm.q_nominal, arm.q0);
        // r = l2 cos q2 + l3 cos(q2+q3) + l4 cos(q2+q3+q4), written out independently.
        let r = 0.35 * 0.6f64.cos() + 0.3 * (-0.3f64).cos() + 0.1 * 0.0f64.cos();
        assert!((arm.reach - r).abs() < 1e-15);
        let _ = c.push_robot(RobotConfig::new(Platform::Unicycle, 0.3, [0.0; 3], arm));
        c.robots[0].arms[0].q_nominal = [0.0; 4];
        c.set_default(At::of(ParamId::QNominal, 0, 0));
        assert_eq!(c.robots[0].arms[0].q_nominal, arm.q0);
        c.robots[0].arms[0].q_nominal = [0.0, 0.0, 0.0, 0.0];
        c.set_default(At::of(ParamId::Reach, 0, 0));
        assert!(
            (c.robots[0].arms[0].reach - 0.75).abs() < 1e-15,
            "straight arm"
        );
        c.trajectory.kind = TrajectoryKind::Circle;
        c.trajectory.period = 50.0;
        c.set_default(At::fleet(ParamId::Duration));
        assert_eq!(c.simulation.duration, 150.0);
        c.trajectory.period = 10.0;
        c.set_default(At::fleet(ParamId::Duration));
        assert_eq!(c.simulation.duration, 60.0);
        c.trajectory.kind = TrajectoryKind::Line;
        c.set_default(At::fleet(ParamId::Duration));
        assert_eq!(c.simulation.duration, 60.0);
        c.control.max_speed = 9.0;
        c.set_default(At::fleet(ParamId::MaxSpeed));
        assert_eq!(c.control.max_speed, 1.5);
    }
}
