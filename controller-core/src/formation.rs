//! Formation control layer: the virtual structure of DESIGN §3 (paper §2.2, §3) and
//! the formation law, paper eq. 7 (DESIGN §4.2).
//!
//! ζ = [P_{M−1}; S_1; …; S_{M−1}] ∈ R^{3M} with S_k = (d_k, θ_k, φ_k), built by the
//! chain C_1 = h_1, (C_k, h_{k+1}) → (P_k, S_k), C_{k+1} = P_k. Everything here is
//! O(M): the inverse Jacobian J_F⁻¹ is applied by running the inverse chain's
//! derivative backwards, never formed or inverted numerically.

use crate::config::{Gains, MAX_EE, MAX_ZETA};
use crate::error::Error;
use crate::kinds::Weighting;
use crate::scalar::{all_finite, Real};

/// A point or vector in the inertial frame, m.
pub type Vec3<T> = [T; 3];

/// Formation vector storage (only the first 3M entries are used).
pub type Zeta<T> = [T; MAX_ZETA];

/// End-effector positions storage (only the first M entries are used).
pub type Points<T> = [Vec3<T>; MAX_EE];

/// `d_k` (m) or `|cos φ_k|` below which the formation is reported near-singular.
pub const NEAR_SINGULAR: f64 = 1e-3;

fn add<T: Real>(a: Vec3<T>, b: Vec3<T>) -> Vec3<T> {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
fn sub<T: Real>(a: Vec3<T>, b: Vec3<T>) -> Vec3<T> {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn scale<T: Real>(s: T, a: Vec3<T>) -> Vec3<T> {
    [s * a[0], s * a[1], s * a[2]]
}

/// Pair transform of points A, B with weight α (DESIGN §3): returns `(P, S)` with
/// `P = (1−α)A + αB` and `S = (d, θ, φ)` of `Δ = B − A`.
/// Errors when `hypot(Δx, Δy)` vanishes (φ and θ undefined).
pub fn pair_forward<T: Real>(a: Vec3<T>, b: Vec3<T>, alpha: T) -> Option<(Vec3<T>, Vec3<T>)> {
    pair_forward_dir(a, b, alpha).map(|(p, s, _)| (p, s))
}

/// A pair's direction as (sin θ, cos θ, sin φ, cos φ).
pub type Direction<T> = [T; 4];

/// [`pair_forward`], with the direction of `Δ` from its components: sin θ = Δy/ρ,
/// cos θ = Δx/ρ, sin φ = Δz/d, cos φ = ρ/d (ρ = hypot(Δx, Δy), m), the sines and
/// cosines of the returned angles up to rounding, without evaluating them.
fn pair_forward_dir<T: Real>(
    a: Vec3<T>,
    b: Vec3<T>,
    alpha: T,
) -> Option<(Vec3<T>, Vec3<T>, Direction<T>)> {
    let p = add(scale(T::ONE - alpha, a), scale(alpha, b));
    let dl = sub(b, a);
    let rho = Real::hypot(dl[0], dl[1]);
    let d = Real::hypot(rho, dl[2]);
    if !(rho > T::EPSILON * (T::ONE + d)) {
        return None;
    }
    let theta = Real::atan2(dl[1], dl[0]);
    let phi = Real::atan2(dl[2], rho);
    let (per_rho, per_d) = (T::ONE / rho, T::ONE / d);
    let dir = [dl[1] * per_rho, dl[0] * per_rho, dl[2] * per_d, rho * per_d];
    Some((p, [d, theta, phi], dir))
}

/// The direction of a shape `S = (d, θ, φ)` from its angles.
fn direction<T: Real>(s: Vec3<T>) -> Direction<T> {
    let (st, ct) = Real::sin_cos(s[1]);
    let (sf, cf) = Real::sin_cos(s[2]);
    [st, ct, sf, cf]
}

/// `Δ/d = [cos φ cos θ, cos φ sin θ, sin φ]` and `D = ∂Δ/∂(d, θ, φ)` as three columns,
/// for length `d` (m) and direction `dir`.
fn shape_columns<T: Real>(d: T, dir: Direction<T>) -> [Vec3<T>; 3] {
    let [st, ct, sf, cf] = dir;
    let unit = [cf * ct, cf * st, sf];
    let dtheta = [-d * cf * st, d * cf * ct, T::ZERO];
    let dphi = [-d * sf * ct, -d * sf * st, d * cf];
    [unit, dtheta, dphi]
}

/// `Δ(S) = d [cos φ cos θ, cos φ sin θ, sin φ]` and `D = ∂Δ/∂(d, θ, φ)` as three columns.
pub fn shape_delta<T: Real>(s: Vec3<T>) -> (Vec3<T>, [Vec3<T>; 3]) {
    let cols = shape_columns(s[0], direction(s));
    (scale(s[0], cols[0]), cols)
}

/// Inverse pair transform (DESIGN §3): `A = P − αΔ`, `B = P + (1−α)Δ`.
pub fn pair_inverse<T: Real>(p: Vec3<T>, s: Vec3<T>, alpha: T) -> (Vec3<T>, Vec3<T>) {
    let (dl, _) = shape_delta(s);
    (sub(p, scale(alpha, dl)), add(p, scale(T::ONE - alpha, dl)))
}

fn get3<T: Real>(z: &[T], i: usize) -> Vec3<T> {
    match z.get(3 * i..3 * i + 3) {
        Some(&[a, b, c]) => [a, b, c],
        _ => [T::ZERO; 3],
    }
}
fn set3<T: Real>(z: &mut [T], i: usize, v: Vec3<T>) {
    if let Some(s) = z.get_mut(3 * i..3 * i + 3) {
        s.copy_from_slice(&v);
    }
}

/// The chain of M end-effectors with its weighting.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Formation {
    /// Number of end-effectors M (2..=[`MAX_EE`]).
    pub m: usize,
    /// Weighting of the chain.
    pub weighting: Weighting,
}

/// What the forward map found about the conditioning of the measured formation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Conditioning {
    /// Some `d_k` or `|cos φ_k|` is below [`NEAR_SINGULAR`]: J_F⁻¹ is near rank loss.
    pub near_singular: bool,
}

impl Formation {
    /// Weight α_k of pair k = 1..M−1.
    pub fn alpha<T: Real>(&self, k: usize) -> T {
        match self.weighting {
            Weighting::Midpoint => T::HALF,
            Weighting::Centroid => T::ONE / T::of_usize(k + 1),
        }
    }

    /// Forward map ζ = f(x): `h[..M]` → `zeta[..3M]`.
    pub fn forward<T: Real>(&self, h: &[Vec3<T>], zeta: &mut [T]) -> Result<Conditioning, Error> {
        self.forward_dirs(h, zeta, &mut [])
    }

    /// [`Self::forward`], also writing pair k's direction into `dirs[k]` (where
    /// `dirs` has room; an array of options needs only its tags cleared).
    fn forward_dirs<T: Real>(
        &self,
        h: &[Vec3<T>],
        zeta: &mut [T],
        dirs: &mut [Option<Direction<T>>],
    ) -> Result<Conditioning, Error> {
        let mut c = h.first().copied().unwrap_or([T::ZERO; 3]);
        let mut cond = Conditioning::default();
        let tiny = T::of(NEAR_SINGULAR);
        for k in 1..self.m {
            let hk = h.get(k).copied().unwrap_or([T::ZERO; 3]);
            let (p, s, dir) = pair_forward_dir(c, hk, self.alpha(k))
                .ok_or(Error::FormationUndefined { k: k - 1 })?;
            // dir[3] = cos φ
            if s[0] < tiny || dir[3] < tiny {
                cond.near_singular = true;
            }
            set3(zeta, k, s);
            if let Some(x) = dirs.get_mut(k) {
                *x = Some(dir);
            }
            c = p;
        }
        set3(zeta, 0, c);
        Ok(cond)
    }

    /// Inverse map x = f⁻¹(ζ): `zeta[..3M]` → `h[..M]`, the chain run backwards.
    pub fn inverse<T: Real>(&self, zeta: &[T], h: &mut [Vec3<T>]) {
        let mut c = get3(zeta, 0);
        for k in (1..self.m).rev() {
            let (a, b) = pair_inverse(c, get3(zeta, k), self.alpha(k));
            if let Some(hk) = h.get_mut(k) {
                *hk = b;
            }
            c = a;
        }
        if let Some(h0) = h.first_mut() {
            *h0 = c;
        }
    }

    /// `ẋ = J_F⁻¹(ζ) ζ̇` in closed form (DESIGN §3): identity on the P columns and
    /// ∓α-weighted `D_k` on the S_k columns, applied in O(M).
    pub fn inverse_jacobian_apply<T: Real>(
        &self,
        zeta: &[T],
        zeta_dot: &[T],
        xdot: &mut [Vec3<T>],
    ) {
        self.inverse_jacobian_apply_dirs(
            zeta,
            |k| get3(zeta_dot, k),
            xdot,
            |k| direction(get3(zeta, k)),
        );
    }

    /// [`Self::inverse_jacobian_apply`] with pair k's direction `dir(k)` given (as the
    /// forward map found it) instead of evaluated from ζ's angles, and ζ̇'s triple k
    /// (P for k = 0, S_k after) given by `zeta_dot(k)`, called once per k: 0 first,
    /// then M − 1 down to 1.
    fn inverse_jacobian_apply_dirs<T: Real>(
        &self,
        zeta: &[T],
        mut zeta_dot: impl FnMut(usize) -> Vec3<T>,
        xdot: &mut [Vec3<T>],
        dir: impl Fn(usize) -> Direction<T>,
    ) {
        let mut cdot = zeta_dot(0);
        for k in (1..self.m).rev() {
            let dcols = shape_columns(get3(zeta, k)[0], dir(k));
            let sd = zeta_dot(k);
            let ddelta = add(
                add(scale(sd[0], dcols[0]), scale(sd[1], dcols[1])),
                scale(sd[2], dcols[2]),
            );
            let alpha: T = self.alpha(k);
            if let Some(hk) = xdot.get_mut(k) {
                *hk = add(cdot, scale(T::ONE - alpha, ddelta));
            }
            cdot = sub(cdot, scale(alpha, ddelta));
        }
        if let Some(h0) = xdot.first_mut() {
            *h0 = cdot;
        }
    }

    /// `ζ̇ = J_F(x) ẋ` (paper eq. 3), by forward differentiation of the chain.
    /// Used to check J_F⁻¹ J_F = I; errors where the forward map is undefined.
    pub fn jacobian_apply<T: Real>(
        &self,
        h: &[Vec3<T>],
        xdot: &[Vec3<T>],
        zeta_dot: &mut [T],
    ) -> Result<(), Error> {
        let zero = [T::ZERO; 3];
        let mut c = h.first().copied().unwrap_or(zero);
        let mut cdot = xdot.first().copied().unwrap_or(zero);
        for k in 1..self.m {
            let b = h.get(k).copied().unwrap_or(zero);
            let bdot = xdot.get(k).copied().unwrap_or(zero);
            let alpha: T = self.alpha(k);
            let (p, s) = pair_forward(c, b, alpha).ok_or(Error::FormationUndefined { k: k - 1 })?;
            let dl = sub(b, c);
            let rho = Real::hypot(dl[0], dl[1]);
            let dld = sub(bdot, cdot);
            let d = s[0];
            let ddot = (dl[0] * dld[0] + dl[1] * dld[1] + dl[2] * dld[2]) / d;
            let rhodot = (dl[0] * dld[0] + dl[1] * dld[1]) / rho;
            let thetadot = (dl[0] * dld[1] - dl[1] * dld[0]) / (rho * rho);
            let phidot = (rho * dld[2] - dl[2] * rhodot) / (d * d);
            set3(zeta_dot, k, [ddot, thetadot, phidot]);
            cdot = add(scale(T::ONE - alpha, cdot), scale(alpha, bdot));
            c = p;
        }
        set3(zeta_dot, 0, cdot);
        Ok(())
    }
}

/// Wraps the θ and φ components of a formation error to (−π, π] (DESIGN §4).
pub fn wrap_error<T: Real>(m: usize, err: &mut [T]) {
    for k in 1..m {
        for i in [3 * k + 1, 3 * k + 2] {
            if let Some(e) = err.get_mut(i) {
                *e = Real::wrap_angle(*e);
            }
        }
    }
}

/// Where the formation law writes its results (fields of the controller's output).
pub struct LawOutput<'a, T> {
    /// Measured formation ζ = f(h).
    pub zeta: &'a mut Zeta<T>,
    /// Formation error ζ̃ = ζ_d − ζ, angles wrapped to (−π, π].
    pub error: &'a mut Zeta<T>,
    /// V = ½ ζ̃ᵀζ̃ (paper eq. 6).
    pub lyapunov: &'a mut T,
    /// Desired end-effector positions h_d = f⁻¹(ζ_d), m.
    pub ee_d: &'a mut Points<T>,
    /// End-effector reference velocities ẋ_ref, m/s.
    pub xdot_ref: &'a mut Points<T>,
}

/// The formation law, paper eq. 7 (DESIGN §4.2), at measured end-effector positions
/// `h[..M]` and desired ζ_d, ζ̇_d: `ẋ_ref = J_F⁻¹(ζ) (ζ̇_d + K1 tanh(K2 ζ̃))`, with
/// ζ̃ = ζ_d − ζ (angles wrapped), V = ½ ζ̃ᵀζ̃ and h_d = f⁻¹(ζ_d).
///
/// Errors where the forward map is undefined, and with [`Error::NonFinite`] where
/// finite but absurd inputs overflow ζ̃, V, h_d or ẋ_ref (f32 first) rather than
/// report a non-finite output.
pub fn formation_law<T: Real>(
    f: &Formation,
    gains: &Gains<T>,
    h: &[Vec3<T>],
    zeta_d: &Zeta<T>,
    zeta_d_dot: &Zeta<T>,
    out: LawOutput<'_, T>,
) -> Result<Conditioning, Error> {
    let m = f.m;
    let mut dirs = [None; MAX_EE];
    let cond = f.forward_dirs(h, out.zeta, &mut dirs)?;
    let n = 3 * m;
    for ((e, zd), z) in out
        .error
        .iter_mut()
        .zip(zeta_d)
        .zip(out.zeta.iter())
        .take(n)
    {
        *e = *zd - *z;
    }
    wrap_error(m, out.error);
    let mut v = T::ZERO;
    for e in out.error.iter().take(n) {
        v += T::HALF * *e * *e;
    }
    *out.lyapunov = v;
    f.inverse(zeta_d, out.ee_d);
    // J_F⁻¹ at the measured ζ, with the forward map's sines and cosines, applied to
    // ξ = ζ̇_d + K1 tanh(K2 ζ̃), each triple evaluated where the chain reads it.
    let error = &*out.error;
    let xi = |k: usize| -> Vec3<T> {
        core::array::from_fn(|i| {
            let c = 3 * k + i;
            let g = |v: &Zeta<T>| v.get(c).copied().unwrap_or(T::ZERO);
            g(zeta_d_dot) + g(&gains.k1) * Real::tanh(g(&gains.k2) * g(error))
        })
    };
    f.inverse_jacobian_apply_dirs(out.zeta, xi, out.xdot_ref, |k| {
        dirs.get(k).copied().flatten().unwrap_or([T::ZERO; 4])
    });
    let finite = |p: &Points<T>| all_finite(p.get(..m).unwrap_or(p));
    if !Real::is_finite(v) || !finite(out.xdot_ref) || !finite(out.ee_d) {
        return Err(Error::NonFinite);
    }
    Ok(cond)
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::f64::consts::PI;

    #[test]
    fn wrap_error_wraps_only_the_angles_of_the_first_m_shapes() {
        let mut e = [4.0; MAX_ZETA];
        wrap_error(3, &mut e);
        let w = 4.0 - 2.0 * PI;
        // P (0..3) and d_k (3, 6) untouched; θ_k, φ_k wrapped; past 3m untouched
        assert_eq!(&e[..9], &[4.0, 4.0, 4.0, 4.0, w, w, 4.0, w, w]);
        assert!(e[9..].iter().all(|x| *x == 4.0));
        let mut e = [-3.5; MAX_ZETA];
        wrap_error(2, &mut e);
        assert_eq!(&e[3..6], &[-3.5, 2.0 * PI - 3.5, 2.0 * PI - 3.5]);
    }

    #[test]
    fn weights_of_the_chain() {
        let mid = Formation {
            m: 4,
            weighting: Weighting::Midpoint,
        };
        let cen = Formation {
            m: 4,
            weighting: Weighting::Centroid,
        };
        for k in 1..4 {
            assert_eq!(mid.alpha::<f64>(k), 0.5);
            assert_eq!(cen.alpha::<f64>(k), 1.0 / (k as f64 + 1.0));
        }
    }

    /// Three end-effectors, pair 1 pointing along −x (θ near ±π).
    fn three() -> [Vec3<f64>; 3] {
        [[1.0, 0.01, 0.5], [-0.2, -0.02, 0.6], [0.3, 0.9, 0.4]]
    }

    #[test]
    fn formation_law_has_3m_rows_and_wraps_the_error() {
        let f = Formation {
            m: 3,
            weighting: Weighting::Midpoint,
        };
        let h = three();
        let mut zeta = [0.0; MAX_ZETA];
        f.forward(&h, &mut zeta).unwrap();
        assert!(zeta[4] < -3.0, "θ_1 = {}", zeta[4]);
        // desired: θ_1 just below +π (raw error ≈ 2π), all other entries offset
        let mut zd = zeta;
        for (k, z) in zd.iter_mut().enumerate().take(9) {
            *z += 0.01 * (k as f64 + 1.0);
        }
        zd[4] = PI - 0.05;
        let mut zdd = [0.0; MAX_ZETA];
        zdd[8] = 0.3;
        let gains = Gains::uniform(0.5, 2.0, 0.5, 1.0);
        let (mut z, mut err, mut v) = ([0.0; MAX_ZETA], [9.0; MAX_ZETA], 0.0);
        let (mut hd, mut xr) = ([[0.0; 3]; MAX_EE], [[0.0; 3]; MAX_EE]);
        let out = LawOutput {
            zeta: &mut z,
            error: &mut err,
            lyapunov: &mut v,
            ee_d: &mut hd,
            xdot_ref: &mut xr,
        };
        formation_law(&f, &gains, &h, &zd, &zdd, out).unwrap();
        // ζ̃ = ζ_d − ζ wrapped, every one of the 9 entries
        let mut want = [0.0; 9];
        for k in 0..9 {
            want[k] = zd[k] - zeta[k];
        }
        want[4] -= 2.0 * PI;
        for k in 0..9 {
            assert!((err[k] - want[k]).abs() < 1e-12, "ζ̃[{k}] = {}", err[k]);
        }
        assert!(err[9..].iter().all(|x| *x == 9.0), "past 3m untouched");
        let v_want: f64 = want.iter().map(|e| 0.5 * e * e).sum();
        assert!((v - v_want).abs() < 1e-14, "V = {v}, want {v_want}");
        // h_d = f⁻¹(ζ_d): forward of h_d gives ζ_d back
        let mut back = [0.0; MAX_ZETA];
        f.forward(&hd, &mut back).unwrap();
        for k in 0..9 {
            let d = Real::wrap_angle(back[k] - zd[k]);
            assert!(d.abs() < 1e-12, "f(h_d)[{k}]");
        }
        // J_F ẋ_ref = ζ̇_d + K1 tanh(K2 ζ̃), every row
        let mut jx = [0.0; MAX_ZETA];
        f.jacobian_apply(&h, &xr, &mut jx).unwrap();
        for k in 0..9 {
            let xi = zdd[k] + 0.5 * f64::tanh(2.0 * want[k]);
            assert!((jx[k] - xi).abs() < 1e-12, "row {k}: {} vs {xi}", jx[k]);
        }
    }

    /// The forward map's directions are the sines and cosines of its angles.
    #[test]
    fn forward_directions_are_the_angles_sines_and_cosines() {
        let f = Formation {
            m: 4,
            weighting: Weighting::Centroid,
        };
        let h = [
            [1.0, 0.01, 0.5],
            [-0.2, -0.02, 0.6],
            [0.3, 0.9, -0.4],
            [-2.0, 0.5, 0.45],
        ];
        let mut zeta = [0.0; MAX_ZETA];
        let mut dirs = [None; MAX_EE];
        f.forward_dirs(&h, &mut zeta, &mut dirs).unwrap();
        for (k, dir) in dirs.iter().enumerate().take(4).skip(1) {
            let dir = dir.expect("pair k's direction");
            let want = direction(get3(&zeta, k));
            for (got, want) in dir.iter().zip(want) {
                assert!((got - want).abs() < 4e-16, "pair {k}: {dir:?} vs {want:?}");
            }
        }
        assert_eq!(dirs[0], None, "no pair 0");
        assert!(dirs[4..].iter().all(Option::is_none), "past M untouched");
    }

    fn law(h: &[Vec3<f64>], zd: &Zeta<f64>, zdd: &Zeta<f64>) -> Result<Conditioning, Error> {
        let f = Formation {
            m: 2,
            weighting: Weighting::Midpoint,
        };
        let (mut z, mut err, mut v) = ([0.0; MAX_ZETA], [0.0; MAX_ZETA], 0.0);
        let (mut hd, mut xr) = ([[0.0; 3]; MAX_EE], [[0.0; 3]; MAX_EE]);
        let out = LawOutput {
            zeta: &mut z,
            error: &mut err,
            lyapunov: &mut v,
            ee_d: &mut hd,
            xdot_ref: &mut xr,
        };
        formation_law(&f, &Gains::uniform(0.5, 1.0, 0.5, 1.0), h, zd, zdd, out)
    }

    #[test]
    fn formation_law_overflow_of_any_output_is_an_error() {
        let mut zd = [0.0; MAX_ZETA];
        zd[3..6].copy_from_slice(&[1.0, 0.0, 0.0]);
        let zdd = [0.0; MAX_ZETA];
        // V overflows (ζ̃ ~ 1e200), ẋ_ref and h_d finite
        let far = [[0.0; 3], [1e200, 1.0, 0.0]];
        assert_eq!(law(&far, &zd, &zdd), Err(Error::NonFinite));
        // ẋ_ref overflows (d = 1e300 turning at 1e10 rad/s), V and h_d finite
        let h = [[0.0; 3], [1e300, 0.0, 0.0]];
        let mut zd = [0.0; MAX_ZETA];
        zd[0] = 5e299;
        zd[3] = 1e300;
        let mut zdd = [0.0; MAX_ZETA];
        zdd[4] = 1e10;
        assert_eq!(law(&h, &zd, &zdd), Err(Error::NonFinite));
        // (h_d alone cannot overflow: h_d = f⁻¹(ζ_d) with ζ_d near ζ = f(h) stays near h)
        // and a sane one is fine
        assert!(law(&[[0.0; 3], [1.0, 0.0, 0.0]], &zd_of(1.0), &[0.0; MAX_ZETA]).is_ok());
    }

    fn zd_of(d: f64) -> Zeta<f64> {
        let mut zd = [0.0; MAX_ZETA];
        zd[3] = d;
        zd
    }

    #[test]
    fn near_singular_is_reported_at_short_pairs_and_steep_pairs_only() {
        let f = Formation {
            m: 2,
            weighting: Weighting::Midpoint,
        };
        let mut z = [0.0; MAX_ZETA];
        let cases = [
            ([1.0, 0.0, 0.0], false),
            ([0.9e-3, 0.0, 0.0], true),
            ([1.1e-3, 0.0, 0.0], false),
            ([0.0009, 0.0, 1.0], true),  // cos φ < 1e-3
            ([0.0011, 0.0, 1.0], false), // cos φ > 1e-3
        ];
        for (b, want) in cases {
            let c = f.forward(&[[0.0; 3], b], &mut z).unwrap();
            assert_eq!(c.near_singular, want, "{b:?}");
        }
        // nearly vertical: undefined below ε (1 + d) of horizontal distance, for any d
        assert!(pair_forward([0.0; 3], [1e-17, 0.0, 1e-3], 0.5).is_none());
        assert!(pair_forward([0.0; 3], [3e-16, 0.0, 1e-3], 0.5).is_some());
        assert!(pair_forward([0.0; 3], [1e-12, 0.0, 1e6], 0.5).is_none());
        assert!(pair_forward([0.0; 3], [1e-9, 0.0, 1e6], 0.5).is_some());
        // exactly vertical: undefined
        assert_eq!(
            f.forward(&[[0.0; 3], [0.0, 0.0, 1.0]], &mut z),
            Err(Error::FormationUndefined { k: 0 })
        );
    }

    #[test]
    fn tolerances_are_exclusive_and_errors_name_the_pair() {
        let f = Formation {
            m: 3,
            weighting: Weighting::Midpoint,
        };
        let mut z = [0.0; MAX_ZETA];
        // d exactly at NEAR_SINGULAR is not near-singular yet
        let c = f.forward(&[[0.0; 3], [1e-3, 0.0, 0.0], [1.0, 1.0, 0.0]], &mut z);
        assert!(!c.unwrap().near_singular);
        // nor is cos φ = ρ/d exactly at it: a pair with ρ = NEAR_SINGULAR · d to the bit
        let exact = |d: f64| {
            let rho = NEAR_SINGULAR * d;
            let mut up = (d * d - rho * rho).sqrt();
            for _ in 0..8 {
                match Real::hypot(rho, up) {
                    h if h < d => up = up.next_up(),
                    h if h > d => up = up.next_down(),
                    _ => return Some([rho, 0.0, up]),
                }
            }
            None
        };
        let b = (1..100).find_map(|k| exact(f64::from(k) * 0.25)).unwrap();
        let c = f.forward(&[[0.0; 3], b, [b[0] + 1.0, 1.0, b[2]]], &mut z);
        assert!(!c.unwrap().near_singular, "{b:?}");
        // horizontal distance exactly ε (1 + d) with d = 1: still undefined
        let eps = f64::EPSILON;
        assert_eq!(Real::hypot(2.0 * eps, 1.0), 1.0);
        assert!(pair_forward([0.0; 3], [2.0 * eps, 0.0, 1.0], 0.5).is_none());
        assert!(pair_forward([0.0; 3], [4.0 * eps, 0.0, 1.0], 0.5).is_some());
        // the error names the undefined pair, in the rate map as in the forward map
        let xdot = [[0.1, 0.2, 0.3]; 3];
        let vertical = [[0.0; 3], [1.0, 0.0, 0.0], [0.5, 0.0, 1.0]];
        for (h, k) in [([[0.0; 3], [0.0, 0.0, 1.0], [1.0; 3]], 0), (vertical, 1)] {
            let want = Err(Error::FormationUndefined { k });
            assert_eq!(f.jacobian_apply(&h, &xdot, &mut z), want);
            assert_eq!(f.forward(&h, &mut z).map(|_| ()), want);
        }
    }
}
