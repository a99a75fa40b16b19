//! The closed-loop robustness study, shared by `fleet/tests/robustness.rs`
//! (generous bounds) and `cargo xtask robustness` (the table in docs/ROBUSTNESS.md).
//!
//! One run = the native loop of `comanip_fleet::simulate` (controller at t_k, commands
//! held while the plant integrates RK4 over Δt) with one perturbation between them:
//!
//! | perturbation | what differs from the nominal loop |
//! |---|---|
//! | `model` | the controller's model: every link length and mount coordinate scaled by 1 ± 5 % (seeded random signs) |
//! | `noise` | measurements: Gaussian σ = 2 mm on x, y, σ = 0.2° on ψ and every joint (seeded) |
//! | `delay` | the controller sees the state of the previous step (one-step measurement delay) |
//! | `actuators` | commands rate-limited (1 m/s², 2 rad/s², steering 1 rad/s, joints 5 rad/s²) and saturated (0.3 m/s, 0.6 rad/s, joints 0.6 rad/s) |
//! | `disturbance` | a constant world-frame velocity (0.02, −0.01) m/s added to robot 1's motion |
//! | `all` | everything at once |
//!
//! The error is measured on the true state (not the noisy measurement): ζ̃ = ζ_d − f(h_true).
//! The steady error is the maximum of |ζ̃_i| over the last lap (the last 60 s), split
//! into lengths (P and d_k, m) and angles (θ_k, φ_k, rad).
#![allow(dead_code, clippy::indexing_slicing, clippy::unwrap_used)]

use comanip_core::{
    Controller, FleetConfig, Output, Plant, Platform, RobotCommand, RobotState, MAX_EE, MAX_ROBOTS,
};

/// The perturbations of the study, in table order.
pub const SCENARIOS: [&str; 7] = [
    "nominal",
    "model",
    "noise",
    "delay",
    "actuators",
    "disturbance",
    "all",
];

/// Deterministic xorshift64* generator with Gaussian samples.
pub struct Rng(u64);

impl Rng {
    /// A generator from a seed.
    pub fn new(seed: u64) -> Self {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    fn next(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.0 = x;
        x.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    /// Uniform in (0, 1].
    pub fn uniform(&mut self) -> f64 {
        ((self.next() >> 11) as f64 + 1.0) / (1u64 << 53) as f64
    }
    /// ±1 with equal probability.
    pub fn sign(&mut self) -> f64 {
        if self.next() & 1 == 0 {
            1.0
        } else {
            -1.0
        }
    }
    /// Standard normal (Box–Muller).
    pub fn gauss(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

/// What one perturbation does (all off = the nominal loop).
#[derive(Clone, Copy, Debug, Default)]
pub struct Perturbation {
    /// Relative error of the controller's link lengths and mounts (0.05 = ±5 %).
    pub model: f64,
    /// Measurement noise σ: (position m, angle rad).
    pub noise: (f64, f64),
    /// One-step measurement delay.
    pub delay: bool,
    /// Rate limits and saturation of the actuators.
    pub actuators: bool,
    /// Constant world-frame velocity added to robot 1, m/s.
    pub disturbance: [f64; 2],
}

impl Perturbation {
    /// The perturbation of a scenario name of [`SCENARIOS`].
    pub fn of(name: &str) -> Perturbation {
        let mut p = Perturbation::default();
        let all = name == "all";
        if all || name == "model" {
            p.model = 0.05;
        }
        if all || name == "noise" {
            p.noise = (0.002, 0.2f64.to_radians());
        }
        if all || name == "delay" {
            p.delay = true;
        }
        if all || name == "actuators" {
            p.actuators = true;
        }
        if all || name == "disturbance" {
            p.disturbance = [0.02, -0.01];
        }
        p
    }
}

/// Actuator model: rate limits (per second) and saturation of each command field.
const RATE: (f64, f64, f64, f64) = (1.0, 2.0, 1.0, 5.0); // u/u_lat, ω, δ, q̇
const SAT: (f64, f64, f64) = (0.3, 0.6, 0.6); // u/u_lat, ω, q̇

fn actuate(
    prev: &RobotCommand<f64>,
    want: &RobotCommand<f64>,
    dt: f64,
    max_steer: f64,
) -> RobotCommand<f64> {
    let step = |p: f64, w: f64, rate: f64, sat: f64| {
        let v = p + (w - p).clamp(-rate * dt, rate * dt);
        v.clamp(-sat, sat)
    };
    let mut c = *want;
    c.u = step(prev.u, want.u, RATE.0, SAT.0);
    c.u_lat = step(prev.u_lat, want.u_lat, RATE.0, SAT.0);
    c.omega = step(prev.omega, want.omega, RATE.1, SAT.1);
    c.delta = step(prev.delta, want.delta, RATE.2, max_steer.max(1e-9));
    for (q, (p, w)) in
        c.dq.iter_mut()
            .flatten()
            .zip(prev.dq.iter().flatten().zip(want.dq.iter().flatten()))
    {
        *q = step(*p, *w, RATE.3, SAT.2);
    }
    c
}

/// The controller's (wrong) model of the fleet: links and mounts scaled by 1 ± e.
pub fn perturbed_model(cfg: &FleetConfig<f64>, e: f64, rng: &mut Rng) -> FleetConfig<f64> {
    let mut c = *cfg;
    for r in c.robots.iter_mut().take(c.n_robots) {
        for a in r.arms.iter_mut().take(r.n_arms) {
            for l in a.links.iter_mut() {
                *l *= 1.0 + e * rng.sign();
            }
            for m in a.mount.iter_mut() {
                *m *= 1.0 + e * rng.sign();
            }
        }
    }
    c
}

/// Result of one run.
#[derive(Clone, Copy, Debug)]
pub struct RunResult {
    /// Steady error (last lap): max |ζ̃| of lengths, m.
    pub steady_len: f64,
    /// Steady error (last lap): max |ζ̃| of angles, rad.
    pub steady_ang: f64,
    /// Whole-run maximum of the length errors after the first 10 s, m.
    pub max_len: f64,
    /// Number of controller steps that returned an error (the fleet stopped for Δt).
    pub failed_steps: usize,
}

/// Runs `cfg` for `duration` s at `step` s under `p` (seeded by `seed`).
pub fn run(
    cfg: &FleetConfig<f64>,
    step: f64,
    duration: f64,
    p: &Perturbation,
    seed: u64,
) -> RunResult {
    let mut rng = Rng::new(seed);
    let model = if p.model > 0.0 {
        perturbed_model(cfg, p.model, &mut rng)
    } else {
        *cfg
    };
    let mut ctl = Controller::new(model).unwrap();
    let truth = Controller::new(*cfg).unwrap();
    let mut plant = Plant::new(*cfg, 1).unwrap();
    let n = (duration / step).round() as usize;
    let steady_from = duration - 60.0f64.min(duration / 2.0);
    let mut out = Output::zero();
    let mut truth_out = Output::zero();
    let mut xdot = [[0.0; 3]; MAX_EE];
    let mut applied = [RobotCommand::<f64>::zero(); MAX_ROBOTS];
    let mut prev_states: Vec<RobotState<f64>> = plant.states().to_vec();
    let m = cfg.n_ee();
    let mut res = RunResult {
        steady_len: 0.0,
        steady_ang: 0.0,
        max_len: 0.0,
        failed_steps: 0,
    };
    for k in 0..=n {
        let t = k as f64 * step;
        let true_states = plant.states().to_vec();
        // the true formation error
        let mut h = [[0.0; 3]; MAX_EE];
        plant.ee_positions(&mut h);
        if truth
            .formation_law(t, &h, None, &mut truth_out, &mut xdot)
            .is_ok()
        {
            let (mut el, mut ea) = (0.0f64, 0.0f64);
            for i in 0..3 * m {
                let e = truth_out.error[i].abs();
                if i < 3 || i % 3 == 0 {
                    el = el.max(e);
                } else {
                    ea = ea.max(e);
                }
            }
            if t >= steady_from {
                res.steady_len = res.steady_len.max(el);
                res.steady_ang = res.steady_ang.max(ea);
            }
            if t >= 10.0 {
                res.max_len = res.max_len.max(el);
            }
        } else {
            res.steady_len = f64::INFINITY;
        }
        if k == n {
            break;
        }
        // what the controller sees
        let mut seen = if p.delay {
            prev_states.clone()
        } else {
            true_states.clone()
        };
        if p.noise.0 > 0.0 || p.noise.1 > 0.0 {
            for (s, r) in seen.iter_mut().zip(cfg.robots()) {
                s.pose[0] += p.noise.0 * rng.gauss();
                s.pose[1] += p.noise.0 * rng.gauss();
                s.pose[2] += p.noise.1 * rng.gauss();
                for q in s.q.iter_mut().take(r.n_arms).flatten() {
                    *q += p.noise.1 * rng.gauss();
                }
            }
        }
        prev_states = true_states;
        let cmds = match ctl.step(t, &seen, None, &mut out) {
            Ok(_) => out.commands,
            Err(_) => {
                res.failed_steps += 1;
                [RobotCommand::zero(); MAX_ROBOTS]
            }
        };
        for (i, r) in cfg.robots().iter().enumerate() {
            applied[i] = if p.actuators {
                actuate(&applied[i], &cmds[i], step, r.max_steer)
            } else {
                cmds[i]
            };
            if r.platform == Platform::CarLike {
                // the plant takes u and δ; keep ω consistent for the record
                let c = &mut applied[i];
                c.omega = c.u * c.delta.tan() / r.wheelbase;
            }
        }
        if plant.step(&applied[..cfg.n_robots], step).is_err() {
            res.steady_len = f64::INFINITY;
            break;
        }
        if p.disturbance != [0.0, 0.0] {
            let mut s = plant.states()[0];
            s.pose[0] += p.disturbance[0] * step;
            s.pose[1] += p.disturbance[1] * step;
            plant.set_state(0, s).unwrap();
        }
    }
    res
}
