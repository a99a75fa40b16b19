//! The native closed loop (DESIGN §4.7): controller and RK4 plant with a
//! zero-order hold, the reference for every other loop (FMU, C API, firmware).

use crate::Fleet;
use comanip_core::{ConfigError, Controller, Error, FleetConfig, Output, Plant, Real, RobotState};
use std::fmt;

/// One sample of a closed-loop run, at time `t` before the commands are applied.
#[derive(Clone, Debug)]
pub struct Sample {
    /// Time, s.
    pub t: f64,
    /// Measured states (one per robot).
    pub states: Vec<RobotState<f64>>,
    /// The controller's output at `t` (commands, ee, ζ, ζ_d, errors, V, status).
    pub output: Output<f64>,
}

/// Why a closed-loop run failed.
#[derive(Clone, Debug, PartialEq)]
pub enum SimError {
    /// The configuration was refused before the first step.
    Config(ConfigError),
    /// The step or duration is not a positive finite number (s).
    Timing {
        /// Control period given, s.
        step: f64,
        /// Duration given, s.
        duration: f64,
    },
    /// A controller or plant step failed at time `t` (s).
    Step {
        /// Time of the failing step, s.
        t: f64,
        /// The core's error.
        error: Error,
    },
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimError::Config(e) => write!(f, "invalid fleet: {e}"),
            SimError::Timing { step, duration } => write!(
                f,
                "step ({step} s) must be > 0 and duration ({duration} s) >= 0, both finite"
            ),
            SimError::Step { t, error } => write!(f, "t = {t:.3} s: {error}"),
        }
    }
}

impl std::error::Error for SimError {}

/// Runs the native closed loop: at `t_k = k·step` the controller reads the plant
/// state, its commands are held while the plant integrates RK4 over the step.
/// Returns samples at every `t_k` for `k = 0..=duration/step`.
pub fn simulate(fleet: &Fleet, step: f64, duration: f64) -> Result<Vec<Sample>, SimError> {
    simulate_config::<f64>(&fleet.config, step, duration).map(|v| {
        v.into_iter()
            .map(|(t, states, output)| Sample { t, states, output })
            .collect()
    })
}

/// The time of sample `k` of a closed loop with period `step` (s): `k · step` in
/// double. [`simulate_config`] gives the controller this time in its scalar type
/// (`T::of`); an embedded run that must reproduce its bits computes the same.
pub fn sample_time(k: usize, step: f64) -> f64 {
    k as f64 * step
}

/// One closed-loop sample in scalar type `T`: time (s), states, the controller's output.
pub type SampleOf<T> = (f64, Vec<RobotState<T>>, Output<T>);

/// The native closed loop in any scalar type; returns `(t, states, output)` per step.
pub fn simulate_config<T: Real>(
    cfg: &FleetConfig<f64>,
    step: f64,
    duration: f64,
) -> Result<Vec<SampleOf<T>>, SimError> {
    if !(step > 0.0 && step.is_finite() && duration >= 0.0 && duration.is_finite()) {
        return Err(SimError::Timing { step, duration });
    }
    let cfg_t: FleetConfig<T> = cfg.cast();
    let mut ctl = Controller::new(cfg_t).map_err(SimError::Config)?;
    let mut plant = Plant::new(cfg_t, 1).map_err(SimError::Config)?;
    let fail = |t: f64, error| SimError::Step { t, error };
    let n = (duration / step).round() as usize;
    let dt = T::of(step);
    let mut out = Output::zero();
    let mut samples = Vec::with_capacity(n + 1);
    for k in 0..=n {
        let tf = sample_time(k, step);
        ctl.step(T::of(tf), plant.states(), None, &mut out)
            .map_err(|e| fail(tf, e))?;
        samples.push((tf, plant.states().to_vec(), out));
        if k < n {
            plant.step(&out.commands, dt).map_err(|e| fail(tf, e))?;
        }
    }
    Ok(samples)
}
