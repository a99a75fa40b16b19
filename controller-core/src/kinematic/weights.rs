//! The robust mode's weights W (DESIGN §4.5): one weight per platform input and one
//! per joint; the solve uses W⁻¹.

use crate::config::ControlConfig;
use crate::scalar::Real;
use nalgebra::SVector;

/// Diagonal of W⁻¹ for a robot with `platform_inputs` platform inputs and `C` inputs
/// in all: `1 / platform_weight` on the platform inputs, `1 / joint_weight` on the joints.
pub fn w_inv<T: Real, const C: usize>(
    platform_inputs: usize,
    control: &ControlConfig<T>,
) -> SVector<T, C> {
    let (platform, joint) = (
        T::ONE / control.platform_weight,
        T::ONE / control.joint_weight,
    );
    SVector::<T, C>::from_fn(|c, _| if c < platform_inputs { platform } else { joint })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn platform_inputs_first() {
        let c = ControlConfig::<f64> {
            platform_weight: 4.0,
            joint_weight: 2.0,
            ..Default::default()
        };
        let w = w_inv::<f64, 7>(3, &c);
        assert_eq!(w.as_slice(), &[0.25, 0.25, 0.25, 0.5, 0.5, 0.5, 0.5]);
        let w = w_inv::<f64, 6>(2, &c);
        assert_eq!(w.as_slice(), &[0.25, 0.25, 0.5, 0.5, 0.5, 0.5]);
    }
}
