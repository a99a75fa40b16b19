//! Shared input decoding and property checks of the comanip fuzz targets.
//!
//! Every target turns the fuzzer's bytes into a fleet configuration, robot states,
//! a time and (for trajectory `external`) a reference with [`Bytes`]: most numbers
//! are drawn inside a physically sensible range, but a tag byte lets the fuzzer
//! reach the edges (0, ±0, ±∞, NaN, huge, tiny, the raw bits of any `f64`) and the
//! discrete choices include invalid kinds and counts.
//!
//! The property ([`check_step`]): no panic, and every output is either finite and
//! within the documented bounds or an error with zeroed commands.
#![deny(missing_docs)]
#![allow(clippy::indexing_slicing, clippy::unwrap_used, clippy::panic)]

use comanip_core::formation::Vec3;
use comanip_core::robot::arm_reach;
use comanip_core::{
    ArmConfig, ControlMode, Controller, FleetConfig, Output, Platform, Real, Reference,
    RobotCommand, RobotConfig, RobotState, ThetaMode, Trajectory, Weighting, MAX_EE, MAX_ROBOTS,
    MAX_SHAPES, MAX_ZETA,
};

/// A reader over the fuzzer's bytes; past the end every read yields zeros.
pub struct Bytes<'a> {
    data: &'a [u8],
    pos: usize,
}

impl<'a> Bytes<'a> {
    /// A reader at the start of `data`.
    pub fn new(data: &'a [u8]) -> Self {
        Bytes { data, pos: 0 }
    }
    /// The next byte (0 past the end).
    pub fn u8(&mut self) -> u8 {
        let b = self.data.get(self.pos).copied().unwrap_or(0);
        self.pos += 1;
        b
    }
    /// The next two bytes, little endian.
    pub fn u16(&mut self) -> u16 {
        u16::from(self.u8()) | (u16::from(self.u8()) << 8)
    }
    /// The next eight bytes, little endian.
    pub fn u64(&mut self) -> u64 {
        (0..8).fold(0u64, |acc, i| acc | (u64::from(self.u8()) << (8 * i)))
    }
    /// A choice in `0..n`.
    pub fn pick(&mut self, n: u8) -> u8 {
        self.u8() % n.max(1)
    }
    /// A number: with tag byte < 232 uniform in `[lo, hi]` (16-bit resolution),
    /// otherwise an edge value (both ends, 0, −0, ±∞, NaN, ±1e300, 1e-300, the
    /// smallest positive subnormal, or arbitrary raw bits).
    pub fn num(&mut self, lo: f64, hi: f64) -> f64 {
        let tag = self.u8();
        if tag < 232 {
            let u = f64::from(self.u16()) / f64::from(u16::MAX);
            return lo + (hi - lo) * u;
        }
        match tag - 232 {
            0..=2 => lo,
            3..=5 => hi,
            6 => 0.0,
            7 => -0.0,
            8 => f64::INFINITY,
            9 => f64::NEG_INFINITY,
            10 => f64::NAN,
            11 => 1e300,
            12 => -1e300,
            13 => 1e-300,
            14 => f64::from_bits(1),
            15 => 0.5 * (lo + hi) + 1e-12,
            16 => hi * 1e6,
            17 => -hi * 1e6,
            _ => f64::from_bits(self.u64()),
        }
    }
    fn arr<const N: usize>(&mut self, lo: f64, hi: f64) -> [f64; N] {
        core::array::from_fn(|_| self.num(lo, hi))
    }
}

/// A fleet configuration (f64) decoded from the bytes; it may be invalid.
pub fn fleet_config(b: &mut Bytes) -> FleetConfig<f64> {
    let mut cfg = FleetConfig::<f64>::empty();
    let n = match b.u8() {
        0..=249 => 1 + (b.pick(4) as usize),
        250..=252 => 0,
        253 => MAX_ROBOTS,
        _ => MAX_ROBOTS + 1,
    };
    cfg.n_robots = n.min(MAX_ROBOTS);
    for r in cfg.robots.iter_mut().take(cfg.n_robots) {
        *r = robot_config(b);
    }
    if n > MAX_ROBOTS {
        cfg.n_robots = n; // must be refused, never indexed
    }
    cfg.formation.weighting = if b.pick(2) == 0 {
        Weighting::Midpoint
    } else {
        Weighting::Centroid
    };
    cfg.formation.theta = if b.pick(2) == 0 {
        ThetaMode::Fixed
    } else {
        ThetaMode::Tangent
    };
    let per_shape = b.pick(2) == 0;
    let first = [b.num(0.0, 3.0), b.num(-4.0, 4.0), b.num(-1.6, 1.6)];
    for (k, s) in cfg.formation.shape.iter_mut().enumerate() {
        *s = if per_shape && k < MAX_SHAPES {
            if k == 0 {
                first
            } else {
                [b.num(0.0, 3.0), b.num(-4.0, 4.0), b.num(-1.6, 1.6)]
            }
        } else {
            first
        };
    }
    let list_gains = b.pick(4) == 0;
    let (k1, k2) = (b.num(0.0, 3.0), b.num(0.0, 5.0));
    for i in 0..MAX_ZETA {
        cfg.gains.k1[i] = if list_gains && i < 12 {
            b.num(0.0, 3.0)
        } else {
            k1
        };
        cfg.gains.k2[i] = if list_gains && i < 12 {
            b.num(0.0, 5.0)
        } else {
            k2
        };
    }
    cfg.gains.k3 = [b.num(0.0, 2.0); 3];
    cfg.gains.k4 = [b.num(0.0, 5.0); 3];
    if b.pick(4) == 0 {
        cfg.gains.k3 = b.arr(0.0, 2.0);
        cfg.gains.k4 = b.arr(0.0, 5.0);
    }
    cfg.control.mode = if b.pick(2) == 0 {
        ControlMode::Paper
    } else {
        ControlMode::Robust
    };
    let center = b.arr(-3.0, 3.0);
    cfg.trajectory = match b.pick(5) {
        0 => Trajectory::hold(center),
        1 => Trajectory::line(center, b.arr(-1.0, 1.0)),
        2 => Trajectory::circle(center, b.num(0.0, 5.0), b.num(0.0, 120.0)),
        3 => Trajectory::figure_eight(center, b.num(0.0, 5.0), b.num(0.0, 120.0)),
        _ => Trajectory::external(),
    };
    if b.pick(3) == 0 {
        let p = &mut cfg.control;
        p.platform_weight = b.num(0.0, 20.0);
        p.joint_weight = b.num(0.0, 20.0);
        p.damping_threshold = b.num(0.0, 0.5);
        p.damping_max = b.num(0.0, 0.5);
        p.posture_gain = b.num(0.0, 5.0);
        p.base_heading_gain = b.num(0.0, 5.0);
        p.base_reach_gain = b.num(0.0, 5.0);
        p.max_speed = b.num(0.0, 3.0);
        p.max_yaw_rate = b.num(0.0, 6.0);
        p.max_joint_rate = b.num(0.0, 6.0);
    }
    cfg
}

fn robot_config(b: &mut Bytes) -> RobotConfig<f64> {
    let platform = match b.pick(3) {
        0 => Platform::Unicycle,
        1 => Platform::CarLike,
        _ => Platform::Omnidirectional,
    };
    let mut arm = || {
        let links = b.arr(0.0, 0.6);
        let q0 = b.arr(-4.0, 4.0);
        let mut a = ArmConfig::new([b.num(-0.5, 0.5), b.num(-0.5, 0.5)], links, q0);
        if b.pick(4) == 0 {
            a.q_nominal = b.arr(-4.0, 4.0);
            a.reach = arm_reach(&a.links, &a.q_nominal);
        }
        if b.pick(8) == 0 {
            a.reach = b.num(-0.1, 1.0);
        }
        a
    };
    let a1 = arm();
    let a2 = arm();
    let mut r = RobotConfig::new(platform, 0.0, [0.0; 3], a1);
    r.arms[1] = a2;
    r.n_arms = match b.u8() {
        0..=159 => 1,
        160..=253 => 2,
        254 => 0,
        _ => 3,
    };
    r.height = b.num(0.0, 1.0);
    r.pose0 = [b.num(-3.0, 3.0), b.num(-3.0, 3.0), b.num(-4.0, 4.0)];
    r.wheelbase = b.num(0.0, 1.0);
    r.max_steer = b.num(0.0, 1.6);
    r
}

/// Robot states: each the initial state, perturbed, or arbitrary.
pub fn states(b: &mut Bytes, cfg: &FleetConfig<f64>) -> Vec<RobotState<f64>> {
    let n = cfg.n_robots.min(MAX_ROBOTS);
    let mut out = Vec::with_capacity(n);
    for r in cfg.robots.iter().take(n) {
        let mut s = RobotState::initial(r);
        match b.pick(3) {
            0 => {}
            1 => {
                for x in s.pose.iter_mut().chain(s.q.iter_mut().flatten()) {
                    *x += b.num(-0.5, 0.5);
                }
            }
            _ => {
                s.pose = [b.num(-5.0, 5.0), b.num(-5.0, 5.0), b.num(-10.0, 10.0)];
                for q in s.q.iter_mut().flatten() {
                    *q = b.num(-7.0, 7.0);
                }
            }
        }
        out.push(s);
    }
    if b.pick(16) == 0 {
        out.pop(); // too few states: must be an error
    }
    out
}

/// An external reference (first 3M entries meaningful).
pub fn reference(b: &mut Bytes, m: usize) -> Reference<f64> {
    let mut r = Reference::zero();
    for i in 0..(3 * m).min(MAX_ZETA) {
        r.zeta_d[i] = b.num(-3.0, 3.0);
        r.zeta_d_dot[i] = b.num(-2.0, 2.0);
    }
    r
}

/// Relative tolerance of the bound checks in type `T`.
pub fn tol<T: Real>() -> f64 {
    if T::EPSILON.to_f64() > 1e-10 {
        1e-4
    } else {
        1e-9
    }
}

/// Checks the formation layer's cap (DESIGN §4: K1 caps the corrective velocity):
/// each component of `ξ = ζ̇_d + K1 tanh(K2 ζ̃)` has `|ξ_i| ≤ |ζ̇_d,i| + K1_i`, so with
/// the column norms of J_F⁻¹ (1 on P, and 1, d|cos φ|, d on each S_k) every
/// `|ẋ_ref,e| ≤ |ξ_P| + Σ_k (|ξ_d| + d_k(|ξ_θ| + |ξ_φ|))`.
/// Returns a description of the violation, if any.
pub fn check_xdot_ref<T: Real>(
    cfg: &FleetConfig<T>,
    out: &Output<T>,
    xdot_ref: &[Vec3<T>],
) -> Result<(), String> {
    let m = cfg.n_ee();
    let cap = |i: usize| out.zeta_d_dot[i].to_f64().abs() + cfg.gains.k1[i].to_f64();
    let mut bound = (cap(0).powi(2) + cap(1).powi(2) + cap(2).powi(2)).sqrt();
    for k in 1..m {
        let d = out.zeta[3 * k].to_f64().abs();
        bound += cap(3 * k) + d * (cap(3 * k + 1) + cap(3 * k + 2));
    }
    if !bound.is_finite() {
        return Ok(()); // a cap beyond f64: nothing to check (finiteness is checked elsewhere)
    }
    for (e, x) in xdot_ref.iter().take(m).enumerate() {
        let [a, b, c] = x.map(|v| v.to_f64());
        let n = a.hypot(b).hypot(c);
        if !n.is_finite() || n > bound * (1.0 + tol::<T>()) + tol::<T>() {
            return Err(format!("|xdot_ref[{e}]| = {n} above the cap {bound}"));
        }
    }
    Ok(())
}

/// Checks one robot command against the documented bounds (DESIGN §2, §4).
pub fn check_command<T: Real>(
    cfg: &FleetConfig<T>,
    r: &RobotConfig<T>,
    c: &RobotCommand<T>,
) -> Result<(), String> {
    if !c.is_finite() {
        return Err(format!("non-finite command {c:?}"));
    }
    let tl = tol::<T>();
    let f = |x: T| x.to_f64();
    let within = |x: T, lim: T| f(x).abs() <= f(lim) * (1.0 + tl) + 1e-30;
    match r.platform {
        Platform::Unicycle => {
            if c.u_lat != T::ZERO || c.delta != T::ZERO {
                return Err(format!("unicycle with u_lat/delta: {c:?}"));
            }
        }
        Platform::Omnidirectional => {
            if c.delta != T::ZERO {
                return Err(format!("omnidirectional with delta: {c:?}"));
            }
        }
        Platform::CarLike => {
            if c.u_lat != T::ZERO {
                return Err(format!("car-like with u_lat: {c:?}"));
            }
            if !within(c.delta, r.max_steer) {
                return Err(format!(
                    "|delta| {} > max_steer {}",
                    f(c.delta),
                    f(r.max_steer)
                ));
            }
            let realised = f(c.u) * f(c.delta).tan() / f(r.wheelbase);
            // (subnormal angles lose the relation to rounding: skipped; the wheelbase is ≥ 1 mm)
            let normal = c.delta == T::ZERO || f(c.delta).abs() > 1e-30;
            if normal && (f(c.omega) - realised).abs() > tl * (1.0 + realised.abs()) {
                return Err(format!(
                    "car-like omega {} is not u tan(delta)/L = {realised} ({c:?}, L {}, max_steer {})",
                    f(c.omega),
                    f(r.wheelbase),
                    f(r.max_steer)
                ));
            }
        }
    }
    for dq in c.dq.iter().skip(r.n_arms) {
        if dq.iter().any(|x| *x != T::ZERO) {
            return Err(format!("joint rates for a missing arm: {c:?}"));
        }
    }
    if cfg.control.mode == ControlMode::Robust {
        let p = &cfg.control;
        let ok = within(c.u, p.max_speed)
            && within(c.u_lat, p.max_speed)
            && within(c.omega, p.max_yaw_rate)
            && c.dq.iter().flatten().all(|x| within(*x, p.max_joint_rate));
        if !ok {
            return Err(format!("robust limits exceeded: {c:?} limits {p:?}"));
        }
    }
    Ok(())
}

/// The whole property for one step of one controller in type `T`: never a panic;
/// `Ok` → finite commands within bounds and a capped ẋ_ref; `Err` → zero commands.
/// Panics (so libFuzzer reports a crash) on a violation.
pub fn check_step<T: Real>(
    cfg64: &FleetConfig<f64>,
    states64: &[RobotState<f64>],
    t: f64,
    reference64: Option<&Reference<f64>>,
) {
    let cfg: FleetConfig<T> = cfg64.cast();
    let Ok(mut ctl) = Controller::new(cfg) else {
        return;
    };
    let cast_state = |s: &RobotState<f64>| RobotState {
        pose: s.pose.map(T::of),
        q: s.q.map(|q| q.map(T::of)),
    };
    let states: Vec<RobotState<T>> = states64.iter().map(cast_state).collect();
    let reference = reference64.map(|r| Reference {
        zeta_d: r.zeta_d.map(T::of),
        zeta_d_dot: r.zeta_d_dot.map(T::of),
    });
    let mut out = Output::<T>::zero();
    let mut garbage = RobotCommand::zero();
    garbage.u = T::of(7.0); // the step must overwrite the fleet's entries
    garbage.dq[1][3] = T::of(-7.0);
    out.commands = [garbage; MAX_ROBOTS];
    let tt = T::of(t);
    match ctl.step(tt, &states, reference.as_ref(), &mut out) {
        Err(e) => {
            assert!(
                out.commands.iter().all(|c| *c == RobotCommand::zero()),
                "error {e:?} with non-zero commands"
            );
        }
        Ok(status) => {
            assert_eq!(out.status, status);
            let cfg = ctl.config();
            for (i, (r, c)) in cfg.robots().iter().zip(out.commands.iter()).enumerate() {
                if let Err(msg) = check_command(cfg, r, c) {
                    panic!(
                        "robot {i} ({:?}, {:?}): {msg}",
                        r.platform, cfg.control.mode
                    );
                }
            }
            // `Output::commands`: a step leaves the entries past the fleet as they were
            for c in out.commands.iter().skip(cfg.n_robots) {
                assert_eq!(*c, garbage, "command past n_robots written");
            }
            assert!(
                out.lyapunov.to_f64().is_finite() && out.lyapunov >= T::ZERO,
                "V = {:?} (t = {t}, error {:?}, zeta {:?}, zeta_d {:?}, cfg {:?})",
                out.lyapunov,
                &out.error[..3 * cfg.n_ee()],
                &out.zeta[..3 * cfg.n_ee()],
                &out.zeta_d[..3 * cfg.n_ee()],
                cfg
            );
            // The formation layer alone, at the same measured end-effectors.
            let mut out2 = Output::<T>::zero();
            let mut xdot = [[T::ZERO; 3]; MAX_EE];
            let ee = out.ee;
            let r2 = ctl.formation_law(tt, &ee, reference.as_ref(), &mut out2, &mut xdot);
            assert!(r2.is_ok(), "formation law failed after a good step: {r2:?}");
            if let Err(msg) = check_xdot_ref(cfg, &out2, &xdot) {
                panic!("{msg}");
            }
        }
    }
}

/// Decodes one controller case and checks it in f64 and f32.
pub fn controller_case(data: &[u8]) {
    let mut b = Bytes::new(data);
    let cfg = fleet_config(&mut b);
    let st = states(&mut b, &cfg);
    let t = b.num(-100.0, 1000.0);
    let m = cfg.n_ee().min(MAX_EE);
    let with_ref = b.pick(8) != 0;
    let r = reference(&mut b, m);
    let r = if with_ref { Some(&r) } else { None };
    check_step::<f64>(&cfg, &st, t, r);
    check_step::<f32>(&cfg, &st, t, r);
}

/// The wire-format target.
pub mod wire;

/// The C API target.
pub mod capi {
    use super::*;
    use comanip_capi::*;

    /// Both scalar flavours of the C API, behind one interface.
    pub trait Flavour: Real {
        /// Controller storage.
        type Ctl;
        /// Fresh zeroed storage.
        fn storage() -> Box<Self::Ctl>;
        /// `comanip_init[_f]`.
        ///
        /// # Safety
        /// The C function's contract (`comanip.h`): valid or NULL pointers, lengths within the arrays.
        unsafe fn init(c: *mut Self::Ctl, f: *const comanip_fleet<Self>) -> comanip_status;
        /// `comanip_step[_f]`.
        ///
        /// # Safety
        /// The C function's contract (`comanip.h`): valid or NULL pointers, lengths within the arrays.
        unsafe fn step(
            c: *mut Self::Ctl,
            t: f64,
            m: *const comanip_measurement<Self>,
            nm: usize,
            cmd: *mut comanip_command<Self>,
            nc: usize,
        ) -> comanip_status;
        /// `comanip_step_external[_f]`.
        ///
        /// # Safety
        /// The C function's contract (`comanip.h`): valid or NULL pointers, lengths within the arrays.
        #[allow(clippy::too_many_arguments)]
        unsafe fn step_external(
            c: *mut Self::Ctl,
            t: f64,
            m: *const comanip_measurement<Self>,
            nm: usize,
            zd: *const Self,
            zdd: *const Self,
            nz: usize,
            cmd: *mut comanip_command<Self>,
            nc: usize,
        ) -> comanip_status;
        /// `comanip_rearm[_f]`.
        ///
        /// # Safety
        /// The C function's contract (`comanip.h`): valid or NULL pointers, lengths within the arrays.
        unsafe fn rearm(c: *mut Self::Ctl) -> comanip_status;
        /// `comanip_halt_reason[_f]`.
        ///
        /// # Safety
        /// The C function's contract (`comanip.h`): valid or NULL pointers, lengths within the arrays.
        unsafe fn halt_reason(c: *const Self::Ctl) -> comanip_status;
        /// `comanip_n_zeta[_f]`.
        ///
        /// # Safety
        /// The C function's contract (`comanip.h`): valid or NULL pointers, lengths within the arrays.
        unsafe fn n_zeta(c: *const Self::Ctl) -> usize;
        /// `comanip_get_zeta[_f]`.
        ///
        /// # Safety
        /// The C function's contract (`comanip.h`): valid or NULL pointers, lengths within the arrays.
        unsafe fn get_zeta(c: *const Self::Ctl, out: *mut Self, len: usize) -> comanip_status;
        /// `comanip_get_lyapunov[_f]`.
        ///
        /// # Safety
        /// The C function's contract (`comanip.h`): valid or NULL pointers, lengths within the arrays.
        unsafe fn get_lyapunov(c: *const Self::Ctl, v: *mut Self) -> comanip_status;
    }

    macro_rules! flavour {
        ($t:ty, $ctl:ty, $init:ident, $step:ident, $ext:ident, $rearm:ident, $halt:ident,
         $nz:ident, $gz:ident, $gl:ident) => {
            impl Flavour for $t {
                type Ctl = $ctl;
                fn storage() -> Box<$ctl> {
                    // SAFETY: plain integer storage; all-zero is a valid (uninitialised) value.
                    Box::new(unsafe { core::mem::zeroed() })
                }
                unsafe fn init(c: *mut $ctl, f: *const comanip_fleet<$t>) -> comanip_status {
                    unsafe { $init(c, core::mem::size_of::<$ctl>(), f) }
                }
                unsafe fn step(
                    c: *mut $ctl,
                    t: f64,
                    m: *const comanip_measurement<$t>,
                    nm: usize,
                    cmd: *mut comanip_command<$t>,
                    nc: usize,
                ) -> comanip_status {
                    unsafe { $step(c, t, m, nm, cmd, nc) }
                }
                unsafe fn step_external(
                    c: *mut $ctl,
                    t: f64,
                    m: *const comanip_measurement<$t>,
                    nm: usize,
                    zd: *const $t,
                    zdd: *const $t,
                    nz: usize,
                    cmd: *mut comanip_command<$t>,
                    nc: usize,
                ) -> comanip_status {
                    unsafe { $ext(c, t, m, nm, zd, zdd, nz, cmd, nc) }
                }
                unsafe fn rearm(c: *mut $ctl) -> comanip_status {
                    unsafe { $rearm(c) }
                }
                unsafe fn halt_reason(c: *const $ctl) -> comanip_status {
                    unsafe { $halt(c) }
                }
                unsafe fn n_zeta(c: *const $ctl) -> usize {
                    unsafe { $nz(c) }
                }
                unsafe fn get_zeta(c: *const $ctl, out: *mut $t, len: usize) -> comanip_status {
                    unsafe { $gz(c, out, len) }
                }
                unsafe fn get_lyapunov(c: *const $ctl, v: *mut $t) -> comanip_status {
                    unsafe { $gl(c, v) }
                }
            }
        };
    }
    flavour!(
        f64,
        comanip_controller_t,
        comanip_init,
        comanip_step,
        comanip_step_external,
        comanip_rearm,
        comanip_halt_reason,
        comanip_n_zeta,
        comanip_get_zeta,
        comanip_get_lyapunov
    );
    flavour!(
        f32,
        comanip_controller_f_t,
        comanip_init_f,
        comanip_step_f,
        comanip_step_external_f,
        comanip_rearm_f,
        comanip_halt_reason_f,
        comanip_n_zeta_f,
        comanip_get_zeta_f,
        comanip_get_lyapunov_f
    );

    const OK: comanip_status = comanip_status::COMANIP_OK;

    /// Decodes one C API case and runs it in both flavours.
    pub fn case(data: &[u8]) {
        run::<f64>(data);
        run::<f32>(data);
    }

    /// One case in flavour `T`: init from a decoded (maybe corrupted) fleet, then
    /// 1–4 steps at drifting times.
    fn run<T: Flavour>(data: &[u8]) {
        let mut b = Bytes::new(data);
        let Some(mut case) = init::<T>(&mut b) else {
            return;
        };
        let c: *mut T::Ctl = &mut *case.ctl;
        // SAFETY: c is valid storage.
        assert_eq!(unsafe { T::n_zeta(c) }, 3 * case.m);
        let mut t = b.num(-10.0, 100.0);
        for _ in 0..1 + b.pick(4) {
            step_once(&mut b, &mut case, t);
            t += b.num(-0.05, 0.2);
        }
    }

    /// A controller after `comanip_init[_f]`, with what the step checks need.
    struct Case<T: Flavour> {
        /// The decoded configuration (f64), for decoding states.
        cfg64: FleetConfig<f64>,
        /// The configuration in `T`, as passed to init.
        cfg: FleetConfig<T>,
        /// The controller storage.
        ctl: Box<T::Ctl>,
        /// Whether init returned `COMANIP_OK`.
        initialised: bool,
        /// Number of robots decoded (at most `MAX_ROBOTS`).
        n: usize,
        /// Number of end-effectors M of the initialised controller (0 if not initialised).
        m: usize,
    }

    /// Decodes a fleet, maybe corrupts one kind or count or passes NULL, and
    /// initialises a controller; checks init's status against the core's
    /// validation. `None` when a corruption happened to be valid (nothing to check).
    fn init<T: Flavour>(b: &mut Bytes) -> Option<Case<T>> {
        let cfg64 = fleet_config(b);
        let mut cfg: FleetConfig<T> = cfg64.cast();
        cfg.control.max_measurement_age = T::of(b.num(0.0, 1.0));
        let mut fleet = from_config(&cfg);
        let mutated = mutate(b, &mut fleet);
        let mut ctl = T::storage();
        let c: *mut T::Ctl = &mut *ctl;
        // SAFETY: valid storage and fleet (or NULL, which must be refused).
        let null_fleet = b.pick(32) == 0;
        let s = unsafe {
            if null_fleet {
                T::init(c, core::ptr::null())
            } else {
                T::init(c, &fleet)
            }
        };
        assert_ne!(s, comanip_status::COMANIP_PANIC, "init panicked");
        let initialised = s == OK;
        if null_fleet {
            assert_eq!(s, comanip_status::COMANIP_NULL_POINTER);
        }
        if mutated || null_fleet {
            if initialised {
                return None; // a mutated kind or count that happened to be valid
            }
        } else {
            assert_eq!(
                initialised,
                Controller::new(cfg).is_ok() && fleet.control.max_measurement_age > T::ZERO,
                "init {s:?} disagrees with the core's validation"
            );
        }
        Some(Case {
            cfg64,
            cfg,
            ctl,
            initialised,
            n: cfg.n_robots.min(MAX_ROBOTS),
            m: if initialised { cfg.n_ee() } else { 0 },
        })
    }

    /// With probability 6/16 overwrites one kind or count of `fleet` with an
    /// arbitrary value; returns whether it did.
    fn mutate<T: Real>(b: &mut Bytes, fleet: &mut comanip_fleet<T>) -> bool {
        let mutation = b.pick(16);
        match mutation {
            0 => fleet.robots[0].platform = u32::from(b.u8()),
            1 => fleet.trajectory.kind = u32::from(b.u8()),
            2 => fleet.control.mode = u32::from(b.u8()),
            3 => fleet.formation.weighting = u32::from(b.u8()),
            4 => fleet.robots[0].n_arms = u32::from(b.u8()),
            5 => fleet.n_robots = b.u64() as u32,
            _ => {}
        }
        mutation <= 5
    }

    /// The arguments of one step call, decoded from the bytes.
    struct StepArgs<T> {
        /// Measurements (`MAX_ROBOTS` entries; the first `n_meas` are passed).
        meas: Vec<comanip_measurement<T>>,
        /// Number of measurements passed.
        n_meas: usize,
        /// Command buffer (`MAX_ROBOTS` entries, pre-filled with garbage).
        cmd: Vec<comanip_command<T>>,
        /// Number of commands passed.
        n_cmd: usize,
        /// External ζ_d (`MAX_ZETA` entries).
        zd: Vec<T>,
        /// External ζ̇_d (`MAX_ZETA` entries).
        zdd: Vec<T>,
        /// Length of ζ_d and ζ̇_d passed.
        n_zeta: usize,
        /// Which pointer is NULL: 1 measurements, 2 commands, 3 controller,
        /// 4 ζ_d (external steps only); anything else none.
        null: u8,
    }

    /// Decodes the measurements (states at timestamps up to 0.3 s before `t`),
    /// lengths, external reference and NULL choice of one step.
    fn step_args<T: Flavour>(b: &mut Bytes, case: &Case<T>, t: f64) -> StepArgs<T> {
        let st = states(b, &case.cfg64);
        let mut meas: Vec<comanip_measurement<T>> = st
            .iter()
            .map(|s| comanip_measurement {
                timestamp: t - b.num(0.0, 0.3),
                pose: s.pose.map(T::of),
                q: s.q.map(|q| q.map(T::of)),
            })
            .collect();
        meas.resize(
            MAX_ROBOTS,
            comanip_measurement {
                timestamp: 0.0,
                pose: [T::ZERO; 3],
                q: [[T::ZERO; 4]; 2],
            },
        );
        let n_meas = if b.pick(16) == 0 {
            b.pick(MAX_ROBOTS as u8 + 1) as usize
        } else {
            st.len()
        };
        let n_cmd = if b.pick(16) == 0 {
            b.pick(MAX_ROBOTS as u8 + 1) as usize
        } else {
            case.n
        };
        let garbage = comanip_command {
            u: T::of(9.0),
            u_lat: T::of(9.0),
            omega: T::of(9.0),
            delta: T::of(9.0),
            dq: [[T::of(9.0); 4]; 2],
        };
        let r = reference(b, case.m.max(1));
        let n_zeta = if b.pick(16) == 0 {
            b.pick(49) as usize
        } else {
            3 * case.m
        };
        StepArgs {
            meas,
            n_meas,
            cmd: vec![garbage; MAX_ROBOTS],
            n_cmd,
            zd: r.zeta_d.iter().map(|x| T::of(*x)).collect(),
            zdd: r.zeta_d_dot.iter().map(|x| T::of(*x)).collect(),
            n_zeta,
            null: b.pick(24),
        }
    }

    /// One decoded step (plain or external) and the checks of its outcome.
    fn step_once<T: Flavour>(b: &mut Bytes, case: &mut Case<T>, t: f64) {
        let mut a = step_args(b, case, t);
        let c: *mut T::Ctl = &mut *case.ctl;
        let halted_before = case.initialised && unsafe { T::halt_reason(c) } != OK;
        let external = b.pick(2) == 0;
        let s = call_step(c, t, &mut a, external);
        assert_ne!(s, comanip_status::COMANIP_PANIC, "step panicked");
        if s == OK {
            assert!(case.initialised && !halted_before);
            check_accepted(&case.cfg, c, &a.cmd, case.m);
        } else {
            check_refused(b, s, c, case.initialised, &a);
        }
    }

    /// `comanip_step[_external][_f]` on `c` with the arguments `a`, NULL where
    /// `a.null` says.
    fn call_step<T: Flavour>(
        c: *mut T::Ctl,
        t: f64,
        a: &mut StepArgs<T>,
        external: bool,
    ) -> comanip_status {
        let mp = if a.null == 1 {
            core::ptr::null()
        } else {
            a.meas.as_ptr()
        };
        let cp = if a.null == 2 {
            core::ptr::null_mut()
        } else {
            a.cmd.as_mut_ptr()
        };
        let cc = if a.null == 3 {
            core::ptr::null_mut()
        } else {
            c
        };
        // SAFETY: every array holds MAX_ROBOTS (or MAX_ZETA) entries ≥ the lengths passed.
        unsafe {
            if external {
                let zp = if a.null == 4 {
                    core::ptr::null()
                } else {
                    a.zd.as_ptr()
                };
                T::step_external(
                    cc,
                    t,
                    mp,
                    a.n_meas,
                    zp,
                    a.zdd.as_ptr(),
                    a.n_zeta,
                    cp,
                    a.n_cmd,
                )
            } else {
                T::step(cc, t, mp, a.n_meas, cp, a.n_cmd)
            }
        }
    }

    /// After an accepted step: every command within its bounds, ζ finite (and a
    /// buffer one short refused), V finite and ≥ 0.
    fn check_accepted<T: Flavour>(
        cfg: &FleetConfig<T>,
        c: *mut T::Ctl,
        cmd: &[comanip_command<T>],
        m: usize,
    ) {
        for (i, (rc, cm)) in cfg.robots().iter().zip(cmd.iter()).enumerate() {
            let rcmd = RobotCommand {
                u: cm.u,
                u_lat: cm.u_lat,
                omega: cm.omega,
                delta: cm.delta,
                dq: cm.dq,
            };
            if let Err(msg) = check_command(cfg, rc, &rcmd) {
                panic!("robot {i}: {msg}");
            }
        }
        let mut z = vec![T::ZERO; MAX_ZETA];
        // SAFETY: z holds MAX_ZETA ≥ 3M values.
        let g = unsafe { T::get_zeta(c, z.as_mut_ptr(), z.len()) };
        assert_eq!(g, OK);
        assert!(z.iter().take(3 * m).all(|x| Real::is_finite(*x)));
        if m > 0 {
            let g = unsafe { T::get_zeta(c, z.as_mut_ptr(), 3 * m - 1) };
            assert_eq!(g, comanip_status::COMANIP_BUFFER_TOO_SMALL);
        }
        let mut v = T::ZERO;
        assert_eq!(unsafe { T::get_lyapunov(c, &mut v) }, OK);
        assert!(Real::is_finite(v) && v >= T::ZERO);
    }

    /// After a refused step (status `s`): the first `n_cmd` commands zeroed and the
    /// rest untouched; on an initialised controller the error latches a halt (no
    /// Lyapunov value) until rearm, which the bytes may ask for.
    fn check_refused<T: Flavour>(
        b: &mut Bytes,
        s: comanip_status,
        c: *mut T::Ctl,
        initialised: bool,
        a: &StepArgs<T>,
    ) {
        if a.null != 2 {
            let k = a.n_cmd.min(MAX_ROBOTS);
            for (i, cm) in a.cmd.iter().enumerate() {
                let zero = cm.u == T::ZERO
                    && cm.u_lat == T::ZERO
                    && cm.omega == T::ZERO
                    && cm.delta == T::ZERO
                    && cm.dq.iter().flatten().all(|x| *x == T::ZERO);
                if i < k {
                    assert!(zero, "{s:?}: command {i} not zeroed");
                } else {
                    assert!(!zero, "{s:?}: command {i} past n_cmd written");
                }
            }
        }
        if initialised && a.null != 3 {
            // The error latches a halt: the next step is refused, until rearm.
            assert_ne!(unsafe { T::halt_reason(c) }, OK);
            let mut v = T::ZERO;
            assert_eq!(
                unsafe { T::get_lyapunov(c, &mut v) },
                comanip_status::COMANIP_NO_DATA
            );
            if b.pick(2) == 0 {
                assert_eq!(unsafe { T::rearm(c) }, OK);
                assert_eq!(unsafe { T::halt_reason(c) }, OK);
            }
        }
    }
}
