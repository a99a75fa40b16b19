//! The robust mode's velocity limits (DESIGN §4.5): one common scale factor per
//! robot, so that the direction of its velocity vector is kept.

use crate::config::ControlConfig;
use crate::linalg::at;
use crate::scalar::Real;
use crate::status::Status;
use nalgebra::SVector;

/// Scales `v = [v_p; q̇]` (with `platform_inputs` platform inputs, ω last of them) by
/// the largest factor ≤ 1 that keeps |u|, |u_lat| ≤ max_speed, |ω| ≤ max_yaw_rate and
/// every |q̇| ≤ max_joint_rate; sets [`Status::LIMITED`] when it scaled.
pub fn scale_to_limits<T: Real, const C: usize>(
    control: &ControlConfig<T>,
    platform_inputs: usize,
    v: &mut SVector<T, C>,
    status: &mut Status,
) {
    let omega_idx = platform_inputs - 1;
    let mut s = T::ONE;
    for c in 0..C {
        let lim = if c == omega_idx {
            control.max_yaw_rate
        } else if c < platform_inputs {
            control.max_speed
        } else {
            control.max_joint_rate
        };
        let x = at(v, c, 0).abs();
        if x * s > lim {
            s = lim / x;
        }
    }
    if s < T::ONE {
        status.set(Status::LIMITED);
        *v *= s;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_factor_keeps_the_direction() {
        let c = ControlConfig::<f64>::default(); // 1.5 m/s, 3 rad/s, 3 rad/s
        let mut st = Status::default();
        let mut v = SVector::<f64, 6>::from_column_slice(&[3.0, 1.0, 0.5, 6.0, 0.0, -1.0]);
        let before = v;
        scale_to_limits(&c, 2, &mut v, &mut st);
        assert!(st.has(Status::LIMITED));
        // u = 3 needs 0.5, dq1 = 6 needs 0.5: the common factor is 0.5.
        assert!((v - before * 0.5).norm() < 1e-15);
        let mut st = Status::default();
        let mut w = SVector::<f64, 6>::from_column_slice(&[1.5, 3.0, 0.0, 3.0, 0.0, 0.0]);
        scale_to_limits(&c, 2, &mut w, &mut st);
        assert!(
            !st.has(Status::LIMITED),
            "at the limits exactly: no scaling"
        );
        // omni: index 2 is ω (limit 3), index 1 is u_lat (limit 1.5).
        let mut st = Status::default();
        let mut o = SVector::<f64, 7>::from_column_slice(&[0.0, 2.0, 2.0, 0.0, 0.0, 0.0, 0.0]);
        scale_to_limits(&c, 3, &mut o, &mut st);
        assert!((o[1] - 1.5).abs() < 1e-15 && (o[2] - 1.5).abs() < 1e-15);
    }
}
