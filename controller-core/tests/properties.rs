//! Property tests: random fleets, poses, times and references.
//!
//! - **step**: every controller step, f64 and f32, is either an error with zeroed
//!   commands or finite commands within the documented bounds — robust mode's
//!   per-robot limits, the car-like steering limit with ω = u tan δ / L, no input
//!   a platform does not have, and the formation layer's cap
//!   `|ẋ_ref,e| ≤ |ξ_P| + Σ_k (|ξ_d| + d_k(|ξ_θ| + |ξ_φ|))` with `|ξ_i| ≤ |ζ̇_d,i| + K1_i`.
//! - **round trip**: f(f⁻¹(ζ)) = ζ (angles modulo 2π) and f⁻¹(f(x)) = x.
//! - **limits**: random limits on random fleets, a closed loop from rest: no
//!   velocity, acceleration, steering-rate limit or joint range is ever exceeded.
//! - **Jacobian identities**: J_F(f⁻¹(ζ)) J_F⁻¹(ζ) ζ̇ = ζ̇, and J_F⁻¹ against central
//!   differences of f⁻¹.
//!
//! Case counts are moderate (the suite runs in release in well under a second per
//! property); `PROPTEST_CASES=N` overrides them and `PROPTEST_RNG_SEED=S` changes
//! the (otherwise fixed) seed.
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::indexing_slicing,
    clippy::panic,
    clippy::needless_range_loop
)] // test code
use comanip_core::formation::{Formation, Points};
use comanip_core::robot::arm_reach;
use comanip_core::*;
use proptest::prelude::*;

const PI: f64 = std::f64::consts::PI;

fn cases(n: u32) -> ProptestConfig {
    let n = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(n);
    // A fixed seed keeps CI deterministic; PROPTEST_RNG_SEED=<u64> explores others.
    let seed = std::env::var("PROPTEST_RNG_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(0x00c0_3a41_7000_0007);
    ProptestConfig {
        cases: n,
        failure_persistence: None,
        rng_seed: proptest::test_runner::RngSeed::Fixed(seed),
        ..ProptestConfig::default()
    }
}

// ---- strategies ----

fn platform() -> impl Strategy<Value = Platform> {
    prop_oneof![
        Just(Platform::Unicycle),
        Just(Platform::CarLike),
        Just(Platform::Omnidirectional)
    ]
}

fn arm() -> impl Strategy<Value = ArmConfig<f64>> {
    (
        prop::array::uniform2(-0.4..0.4f64),
        (0.0..0.4f64, 0.05..0.5f64, 0.0..0.5f64, 0.0..0.3f64),
        prop::array::uniform4(-PI..PI),
        prop::option::of(prop::array::uniform4(-PI..PI)),
    )
        .prop_map(|(mount, (l1, l2, l3, l4), q0, qn)| {
            let mut a = ArmConfig::new(mount, [l1, l2, l3, l4], q0);
            if let Some(qn) = qn {
                a.q_nominal = qn;
                a.reach = arm_reach(&a.links, &qn).max(0.0);
            }
            a.reach = a.reach.max(0.0);
            a
        })
}

fn robot() -> impl Strategy<Value = RobotConfig<f64>> {
    (
        platform(),
        1..=2usize,
        arm(),
        arm(),
        0.0..1.0f64,
        (-3.0..3.0f64, -3.0..3.0f64, -PI..PI),
        0.2..1.0f64,
        0.1..1.4f64,
    )
        .prop_map(|(p, n_arms, a1, a2, h, (x, y, psi), l, dmax)| {
            let mut r = RobotConfig::new(p, h, [x, y, psi], a1);
            r.n_arms = n_arms;
            r.arms[1] = a2;
            r.wheelbase = l;
            r.max_steer = dmax;
            r
        })
}

fn trajectory() -> impl Strategy<Value = Trajectory<f64>> {
    let c = prop::array::uniform3(-2.0..2.0f64);
    prop_oneof![
        c.clone().prop_map(Trajectory::hold),
        (c.clone(), prop::array::uniform3(-0.5..0.5f64))
            .prop_map(|(center, velocity)| Trajectory::line(center, velocity)),
        (c.clone(), 0.0..3.0f64, 5.0..120.0f64)
            .prop_map(|(center, radius, period)| { Trajectory::circle(center, radius, period) }),
        (c, 0.0..3.0f64, 5.0..120.0f64).prop_map(|(center, radius, period)| {
            Trajectory::figure_eight(center, radius, period)
        }),
        Just(Trajectory::external()),
    ]
}

/// A valid fleet (1–4 robots, M ≥ 2) with random shapes, gains and mode.
fn fleet() -> impl Strategy<Value = FleetConfig<f64>> {
    (
        prop::collection::vec(robot(), 1..=4),
        prop::collection::vec((0.05..2.5f64, -PI..PI, -1.4..1.4f64), MAX_SHAPES),
        (0.0..2.0f64, 0.0..5.0f64, 0.0..1.5f64, 0.0..5.0f64),
        any::<bool>(),
        any::<bool>(),
        any::<bool>(),
        trajectory(),
        (
            0.1..10.0f64,
            0.1..10.0f64,
            0.001..0.3f64,
            prop_oneof![Just(0.0), 0.0..0.3f64],
        ),
        (0.2..3.0f64, 0.2..6.0f64, 0.2..6.0f64),
    )
        .prop_filter_map(
            "needs M >= 2",
            |(robots, shapes, (k1, k2, k3, k4), paper, centroid, fixed, traj, w, lim)| {
                let mut cfg = FleetConfig::empty();
                for r in robots {
                    cfg.push_robot(r).unwrap();
                }
                if cfg.n_ee() < 2 {
                    return None;
                }
                for (s, (d, th, ph)) in cfg.formation.shape.iter_mut().zip(shapes) {
                    *s = [d, th, ph];
                }
                cfg.gains = Gains::uniform(k1, k2, k3, k4);
                cfg.control.mode = if paper {
                    ControlMode::Paper
                } else {
                    ControlMode::Robust
                };
                cfg.formation.weighting = if centroid {
                    Weighting::Centroid
                } else {
                    Weighting::Midpoint
                };
                cfg.formation.theta = if fixed {
                    ThetaMode::Fixed
                } else {
                    ThetaMode::Tangent
                };
                cfg.trajectory = traj;
                let p = &mut cfg.control;
                (
                    p.platform_weight,
                    p.joint_weight,
                    p.damping_threshold,
                    p.damping_max,
                ) = w;
                (p.max_speed, p.max_yaw_rate, p.max_joint_rate) = lim;
                Some(cfg)
            },
        )
}

/// Robot states: the configured initial states perturbed by up to ±`spread`.
fn perturbed_states(cfg: &FleetConfig<f64>, noise: &[f64], spread: f64) -> Vec<RobotState<f64>> {
    let mut it = noise.iter().cycle();
    cfg.robots()
        .iter()
        .map(|r| {
            let mut s = RobotState::initial(r);
            for x in s.pose.iter_mut().chain(s.q.iter_mut().flatten()) {
                *x += spread * it.next().copied().unwrap_or(0.0);
            }
            s
        })
        .collect()
}

// ---- the bounds property (shared with fuzz/src/lib.rs in spirit) ----

fn tol<T: Real>() -> f64 {
    if T::EPSILON.to_f64() > 1e-10 {
        1e-4
    } else {
        1e-9
    }
}

fn check_command<T: Real>(
    cfg: &FleetConfig<T>,
    r: &RobotConfig<T>,
    c: &RobotCommand<T>,
) -> Result<(), String> {
    let f = |x: T| x.to_f64();
    let tl = tol::<T>();
    let within = |x: T, lim: T| f(x).abs() <= f(lim) * (1.0 + tl);
    if !c.is_finite() {
        return Err(format!("non-finite {c:?}"));
    }
    match r.platform {
        Platform::Unicycle if c.u_lat != T::ZERO || c.delta != T::ZERO => {
            return Err(format!("unicycle u_lat/delta {c:?}"))
        }
        Platform::Omnidirectional if c.delta != T::ZERO => return Err(format!("omni delta {c:?}")),
        Platform::CarLike => {
            if c.u_lat != T::ZERO || !within(c.delta, r.max_steer) {
                return Err(format!("car-like delta beyond {}: {c:?}", f(r.max_steer)));
            }
            let w = f(c.u) * f(c.delta).tan() / f(r.wheelbase);
            if (f(c.omega) - w).abs() > 10.0 * tl * (1.0 + w.abs()) {
                return Err(format!(
                    "car-like omega {} != u tan(delta)/L {w}",
                    f(c.omega)
                ));
            }
        }
        _ => {}
    }
    if c.dq.iter().skip(r.n_arms).flatten().any(|x| *x != T::ZERO) {
        return Err(format!("rates for a missing arm {c:?}"));
    }
    if cfg.control.mode == ControlMode::Robust {
        let p = &cfg.control;
        if !(within(c.u, p.max_speed)
            && within(c.u_lat, p.max_speed)
            && within(c.omega, p.max_yaw_rate)
            && c.dq.iter().flatten().all(|x| within(*x, p.max_joint_rate)))
        {
            return Err(format!("robust limits exceeded {c:?}"));
        }
    }
    Ok(())
}

fn check_cap<T: Real>(
    cfg: &FleetConfig<T>,
    out: &Output<T>,
    xdot: &Points<T>,
) -> Result<(), String> {
    let m = cfg.n_ee();
    let cap = |i: usize| out.zeta_d_dot[i].to_f64().abs() + cfg.gains.k1[i].to_f64();
    let mut bound = cap(0).hypot(cap(1)).hypot(cap(2));
    for k in 1..m {
        bound += cap(3 * k) + out.zeta[3 * k].to_f64().abs() * (cap(3 * k + 1) + cap(3 * k + 2));
    }
    for (e, x) in xdot.iter().take(m).enumerate() {
        let [a, b, c] = x.map(|v| v.to_f64());
        let n = a.hypot(b).hypot(c);
        if !(n <= bound * (1.0 + tol::<T>()) + tol::<T>()) {
            return Err(format!("|xdot_ref[{e}]| = {n} > cap {bound}"));
        }
    }
    Ok(())
}

fn check_step<T: Real>(
    cfg64: &FleetConfig<f64>,
    st64: &[RobotState<f64>],
    t: f64,
    r64: &Reference<f64>,
) -> Result<(), TestCaseError> {
    let cfg: FleetConfig<T> = cfg64.cast();
    let mut ctl = Controller::new(cfg).map_err(|e| TestCaseError::fail(format!("{e:?}")))?;
    let st: Vec<RobotState<T>> = st64
        .iter()
        .map(|s| RobotState {
            pose: s.pose.map(T::of),
            q: s.q.map(|q| q.map(T::of)),
        })
        .collect();
    let r = Reference {
        zeta_d: r64.zeta_d.map(T::of),
        zeta_d_dot: r64.zeta_d_dot.map(T::of),
    };
    let mut out = Output::zero();
    out.commands[0].u = T::of(5.0);
    match ctl.step(T::of(t), &st, Some(&r), &mut out) {
        Err(e) => {
            prop_assert!(
                out.commands.iter().all(|c| *c == RobotCommand::zero()),
                "{e:?} with commands"
            );
            // Only the documented error kinds can occur for valid finite inputs.
            prop_assert!(
                matches!(e, Error::FormationUndefined { .. } | Error::Singular { .. }),
                "unexpected {e:?}"
            );
            if let Error::Singular { .. } = e {
                prop_assert_eq!(
                    cfg.control.mode,
                    ControlMode::Paper,
                    "robust mode must not be singular"
                );
            }
        }
        Ok(_) => {
            for (i, (rc, c)) in cfg.robots().iter().zip(&out.commands).enumerate() {
                check_command(&cfg, rc, c)
                    .map_err(|m| TestCaseError::fail(format!("robot {i}: {m}")))?;
            }
            prop_assert!(out.lyapunov.to_f64().is_finite());
            let mut o2 = Output::zero();
            let mut xdot = [[T::ZERO; 3]; MAX_EE];
            let ee = out.ee;
            ctl.formation_law(T::of(t), &ee, Some(&r), &mut o2, &mut xdot)
                .map_err(|e| TestCaseError::fail(format!("{e:?}")))?;
            check_cap(&cfg, &o2, &xdot).map_err(TestCaseError::fail)?;
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(cases(192))]

    /// The step property at random fleets, states (near and far from the initial
    /// ones), times and external references, f64 and f32.
    #[test]
    fn step_is_bounded_or_a_clean_error(
        cfg in fleet(),
        noise in prop::collection::vec(-1.0..1.0f64, 40),
        spread in prop_oneof![Just(0.0), 0.0..0.3f64, 0.3..3.0f64],
        t in -10.0..500.0f64,
        zd in prop::collection::vec(-2.0..2.0f64, MAX_ZETA),
        zdd in prop::collection::vec(-1.0..1.0f64, MAX_ZETA),
    ) {
        let st = perturbed_states(&cfg, &noise, spread);
        let mut r = Reference::zero();
        r.zeta_d.copy_from_slice(&zd);
        r.zeta_d_dot.copy_from_slice(&zdd);
        for k in 1..cfg.n_ee() {
            r.zeta_d[3 * k] = r.zeta_d[3 * k].abs() + 0.05; // a feasible desired d
        }
        check_step::<f64>(&cfg, &st, t, &r)?;
        check_step::<f32>(&cfg, &st, t, &r)?;
    }
}

// ---- formation maps ----

fn formation() -> impl Strategy<Value = Formation> {
    (2..=MAX_EE, any::<bool>()).prop_map(|(m, c)| Formation {
        m,
        weighting: if c {
            Weighting::Centroid
        } else {
            Weighting::Midpoint
        },
    })
}

fn zeta_for(m: usize, raw: &[(f64, f64, f64)], p: [f64; 3]) -> [f64; MAX_ZETA] {
    let mut z = [0.0; MAX_ZETA];
    z[..3].copy_from_slice(&p);
    for k in 1..m {
        let (d, th, ph) = raw[k - 1];
        z[3 * k] = d;
        z[3 * k + 1] = th;
        z[3 * k + 2] = ph;
    }
    z
}

fn shapes() -> impl Strategy<Value = Vec<(f64, f64, f64)>> {
    prop::collection::vec((0.01..3.0f64, -PI..PI, -1.5..1.5f64), MAX_SHAPES)
}

proptest! {
    #![proptest_config(cases(256))]

    /// f(f⁻¹(ζ)) = ζ, angles wrapped, and f⁻¹(f(x)) = x.
    #[test]
    fn forward_inverse_round_trip(
        f in formation(),
        raw in shapes(),
        p in prop::array::uniform3(-5.0..5.0f64),
    ) {
        let z = zeta_for(f.m, &raw, p);
        let mut h: Points<f64> = [[0.0; 3]; MAX_EE];
        f.inverse(&z, &mut h);
        let mut z2 = [0.0; MAX_ZETA];
        f.forward(&h, &mut z2).map_err(|e| TestCaseError::fail(format!("{e:?}")))?;
        // the errors grow with the chain's lever arms: a scale for the tolerance
        let scale = 1.0 + raw.iter().take(f.m - 1).map(|s| s.0).sum::<f64>() + p.iter().map(|x| x.abs()).sum::<f64>();
        for i in 0..3 * f.m {
            let mut d = z2[i] - z[i];
            if i >= 3 && i % 3 != 0 {
                d = Real::wrap_angle(d);
            }
            // angles of short or steep pairs are ill-conditioned: scale by 1/(d cos φ)
            let k = i / 3;
            let cond = if k >= 1 { 1.0 / (z[3 * k] * z[3 * k + 2].cos()) } else { 1.0 };
            prop_assert!(d.abs() < 1e-12 * scale * cond.max(1.0), "{:?} component {}: {} vs {}", f, i, z[i], z2[i]);
        }
        let mut h2: Points<f64> = [[0.0; 3]; MAX_EE];
        f.inverse(&z2, &mut h2);
        for e in 0..f.m {
            for ax in 0..3 {
                prop_assert!((h[e][ax] - h2[e][ax]).abs() < 1e-12 * scale);
            }
        }
    }

    /// J_F(f⁻¹(ζ)) · J_F⁻¹(ζ) ζ̇ = ζ̇ and J_F⁻¹ ζ̇ = central difference of f⁻¹ along ζ̇.
    #[test]
    fn jacobian_identities(
        f in formation(),
        raw in prop::collection::vec((0.1..3.0f64, -PI..PI, -1.3..1.3f64), MAX_SHAPES),
        p in prop::array::uniform3(-5.0..5.0f64),
        zdot in prop::collection::vec(-1.0..1.0f64, MAX_ZETA),
    ) {
        let z = zeta_for(f.m, &raw, p);
        let mut zd = [0.0; MAX_ZETA];
        zd[..3 * f.m].copy_from_slice(&zdot[..3 * f.m]);
        let mut h: Points<f64> = [[0.0; 3]; MAX_EE];
        f.inverse(&z, &mut h);
        let mut xdot: Points<f64> = [[0.0; 3]; MAX_EE];
        f.inverse_jacobian_apply(&z, &zd, &mut xdot);
        let mut zd2 = [0.0; MAX_ZETA];
        f.jacobian_apply(&h, &xdot, &mut zd2).map_err(|e| TestCaseError::fail(format!("{e:?}")))?;
        for i in 0..3 * f.m {
            prop_assert!((zd2[i] - zd[i]).abs() < 1e-9, "J_F J_F^-1 != I at {}: {} vs {}", i, zd2[i], zd[i]);
        }
        let eps = 1e-6;
        let (mut zp, mut zm) = (z, z);
        for i in 0..3 * f.m {
            zp[i] += eps * zd[i];
            zm[i] -= eps * zd[i];
        }
        let (mut hp, mut hm): (Points<f64>, Points<f64>) = ([[0.0; 3]; MAX_EE], [[0.0; 3]; MAX_EE]);
        f.inverse(&zp, &mut hp);
        f.inverse(&zm, &mut hm);
        for e in 0..f.m {
            for ax in 0..3 {
                let fd = (hp[e][ax] - hm[e][ax]) / (2.0 * eps);
                prop_assert!((fd - xdot[e][ax]).abs() < 1e-6 * (1.0 + xdot[e][ax].abs()), "J_F^-1 vs FD at ee {} axis {}", e, ax);
            }
        }
    }
}

// ---- limits ----

/// Random limits on a robust-mode fleet: joint ranges around the initial joints
/// (`margin` each side), joint rate and acceleration limits, platform speed,
/// yaw-rate, acceleration and steering-rate limits (each maybe off).
fn with_limits(mut cfg: FleetConfig<f64>, v: &[f64]) -> FleetConfig<f64> {
    let mut it = v.iter().copied().cycle();
    let mut next = || it.next().unwrap_or(0.5);
    cfg.control.mode = ControlMode::Robust;
    for r in cfg.robots.iter_mut() {
        r.max_speed = 0.05 + next();
        r.max_yaw_rate = 0.1 + next();
        r.max_accel = if next() < 0.2 {
            f64::INFINITY
        } else {
            0.05 + 2.0 * next()
        };
        r.max_yaw_accel = 0.1 + 3.0 * next();
        r.max_steer_rate = 0.1 + 2.0 * next();
        let n_arms = r.n_arms;
        for a in r.arms.iter_mut().take(n_arms) {
            for k in 0..JOINTS {
                let margin = 0.01 + 0.4 * next();
                a.q_min[k] = a.q0[k] - margin * next();
                a.q_max[k] = a.q0[k] + margin * next();
                a.dq_max[k] = 0.05 + next();
                a.ddq_max[k] = 0.2 + 5.0 * next();
            }
        }
    }
    cfg
}

/// A short closed loop from rest with an exact plant; every step's commands and the
/// plant's joints are checked against the limits, independently of the core's code:
/// velocity limits, change per period ≤ limit × period, joints within their ranges,
/// car-like steering within its limit and rate. Stops at the first controller error.
fn check_limits_loop(cfg: &FleetConfig<f64>, steps: usize) -> Result<(), TestCaseError> {
    let dt = cfg.simulation.step;
    let mut ctl = Controller::new(*cfg).map_err(|e| TestCaseError::reject(format!("{e}")))?;
    let mut plant = Plant::new(*cfg, 1).unwrap();
    let mut out = Output::zero();
    let mut prev = [RobotCommand::zero(); MAX_ROBOTS];
    let ok = |x: f64, lo: f64, hi: f64| {
        x >= lo - 1e-9 * (1.0 + x.abs()) && x <= hi + 1e-9 * (1.0 + x.abs())
    };
    for k in 0..steps {
        if ctl
            .step(k as f64 * dt, plant.states(), None, &mut out)
            .is_err()
        {
            return Ok(());
        }
        for (i, r) in cfg.robots().iter().enumerate() {
            let (c, p) = (&out.commands[i], &prev[i]);
            let s = r.max_speed;
            let a = r.max_accel * dt;
            prop_assert!(
                ok(c.u, -s, s) && ok(c.u - p.u, -a, a),
                "robot {i} u {} prev {} (step {k})",
                c.u,
                p.u
            );
            prop_assert!(
                ok(c.u_lat, -s, s) && ok(c.u_lat - p.u_lat, -a, a),
                "robot {i} u_lat"
            );
            if r.platform == Platform::CarLike {
                let d = r.max_steer_rate * dt;
                prop_assert!(
                    ok(c.delta, -r.max_steer, r.max_steer) && ok(c.delta - p.delta, -d, d),
                    "robot {i} delta"
                );
            } else {
                let (w, wa) = (r.max_yaw_rate, r.max_yaw_accel * dt);
                prop_assert!(
                    ok(c.omega, -w, w) && ok(c.omega - p.omega, -wa, wa),
                    "robot {i} omega {} prev {}",
                    c.omega,
                    p.omega
                );
            }
            for (j, arm) in r.arms().iter().enumerate() {
                for q in 0..JOINTS {
                    let (x, px) = (c.dq[j][q], p.dq[j][q]);
                    let aa = arm.ddq_max[q] * dt;
                    prop_assert!(
                        ok(x, -arm.dq_max[q], arm.dq_max[q]) && ok(x - px, -aa, aa),
                        "robot {i} arm {j} dq{q}: {x} prev {px}"
                    );
                    let qv = plant.states()[i].q[j][q];
                    prop_assert!(
                        ok(qv, arm.q_min[q], arm.q_max[q]),
                        "robot {i} arm {j} q{q} = {qv} outside [{}, {}] (step {k})",
                        arm.q_min[q],
                        arm.q_max[q]
                    );
                }
            }
        }
        prev = out.commands;
        plant.step(&out.commands, dt).unwrap();
    }
    for (i, r) in cfg.robots().iter().enumerate() {
        for (j, arm) in r.arms().iter().enumerate() {
            for q in 0..JOINTS {
                let qv = plant.states()[i].q[j][q];
                prop_assert!(
                    ok(qv, arm.q_min[q], arm.q_max[q]),
                    "final robot {i} arm {j} q{q}"
                );
            }
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(cases(64))]

    /// Random fleets with random limits: over 200 periods from rest, no limit is
    /// ever exceeded, whatever the formation asks for.
    #[test]
    fn limits_are_never_exceeded(cfg in fleet(), v in prop::collection::vec(0.0..1.0f64, 64)) {
        let cfg = with_limits(cfg, &v);
        prop_assume!(cfg.validate().is_ok());
        check_limits_loop(&cfg, 200)?;
    }
}
