//! The controller model (DESIGN §7): measured states in, commands and formation
//! signals out (direct feedthrough, computed lazily at `fmi2GetReal`), the
//! schema's tunable parameters (gains, trajectory, shape, robust mode) tunable.

use crate::error::ModelError;
use crate::model::{pack, unpack, Causality as C, Model, Var};
use crate::table::{self, param_value, Bind, Table};
use crate::Kind;
use comanip_core::output::CommandSink;
use comanip_core::signals::{SignalAt, SignalId as S};
use comanip_core::{
    Controller, Error, FleetConfig, History, Output, Reference, RobotCommand, RobotState,
    TrajectoryKind, JOINTS, MAX_ARMS, MAX_ROBOTS,
};
use comanip_fleet::Fleet;
use std::{mem, slice};

/// The controller FMU's model.
pub struct ControllerModel {
    table: Table,
    /// Per value reference, the index in `values` of its number, or [`NO_SLOT`]
    /// (resolved once from `table.binds`): the per-value loops of `fmi2GetReal` and
    /// `fmi2SetReal` index with it instead of matching every value's signal.
    slots: Vec<u32>,
    initial_cfg: FleetConfig<f64>,
    ctl: Controller<f64>,
    /// The first `measured` numbers: the measured states, robot by robot,
    /// [`STATE_VALUES`] each (order of [`state_index`]), what `fmi2SetReal` writes;
    /// then the last step's commands, robot by robot, [`COMMAND_VALUES`] each (order
    /// of [`command_values`]), what `fmi2GetReal` reads.
    values: Vec<f64>,
    /// How many of `values` are measured states.
    measured: usize,
    /// The states a [`Model::set_reals_in_place`] overwrote, in the order of its
    /// references (`measured` of them: a longer call takes the checked path), put
    /// back when it refuses a value: `fmi2SetReal` stores all or nothing.
    undo: Vec<f64>,
    /// The last reference list [`Model::set_reals_in_place`] stored, resolved: an
    /// importer passes the same list at every communication point, which then skips
    /// the per-value lookups.
    set_plan: SetPlan,
    /// The same for [`Model::get_reals_in_place`]: its last list, resolved.
    get_plan: GetPlan,
    /// How many set and get calls took their plan (for the tests).
    #[cfg(test)]
    plan_hits: [usize; 2],
    reference: Reference<f64>,
    initial_reference: Reference<f64>,
    out: Output<f64>,
    /// `Some((t, result))` while `out` is valid for the current inputs at time `t`
    /// (the core's error: a step's [`ModelError::Controller`] is made from it).
    cache: Option<(f64, Result<(), Error>)>,
    /// The controller's memory at the start of the current communication step (the
    /// last step's commands): every evaluation at this point starts from it, `doStep`
    /// commits the evaluation it ends with.
    committed: History<f64>,
    /// The controller's memory is known to equal `committed` (no step since the
    /// last commit): the first evaluation of a point then need not copy it back.
    memory_committed: bool,
}

impl ControllerModel {
    /// Builds the table and the controller from a loaded fleet.
    pub fn new(fleet: &Fleet) -> Result<Self, ModelError> {
        let cfg = fleet.config;
        let ctl = Controller::new(cfg).map_err(ModelError::InvalidFleet)?;
        let table = table::build(Kind::Controller, fleet);
        let n_vars = table.vars.len();
        let measured = cfg.robots().len() * STATE_VALUES;
        let mut initial_reference = Reference::zero();
        for (v, b) in table.vars.iter().zip(&table.binds) {
            if let Bind::Signal(s) = b {
                if let (S::RefZetaD, Some(x)) = (s.signal.id, v.start) {
                    if let Some(z) = initial_reference.zeta_d.get_mut(s.index) {
                        *z = x;
                    }
                }
            }
        }
        Ok(ControllerModel {
            slots: table.binds.iter().map(|b| slot(b, measured)).collect(),
            table,
            initial_cfg: cfg,
            ctl,
            values: initial_values(&cfg),
            measured,
            undo: vec![0.0; measured],
            set_plan: SetPlan::with_capacity(measured),
            get_plan: GetPlan::with_capacity(n_vars),
            #[cfg(test)]
            plan_hits: [0; 2],
            reference: initial_reference,
            initial_reference,
            out: Output::zero(),
            cache: None,
            committed: History::rest(),
            memory_committed: true,
        })
    }

    /// The result of the step at communication time `t` (s) on the current inputs:
    /// the cached one, else [`Self::step_at`]'s. Inlined: the cache is usually hit.
    #[inline(always)]
    fn compute(&mut self, t: f64) -> Result<(), ModelError> {
        let r = match self.cache {
            Some((ct, r)) if ct == t => r,
            _ => self.step_at(t),
        };
        r.map_err(|error| ModelError::Controller { t, error })
    }

    /// Runs the step at `t` from the memory of this communication point, its commands
    /// written to `values`, and caches its result.
    fn step_at(&mut self, t: f64) -> Result<(), Error> {
        let reference = match self.ctl.config().trajectory.kind {
            TrajectoryKind::External => Some(&self.reference),
            _ => None,
        };
        if !self.memory_committed {
            self.ctl.set_history(self.committed);
        }
        self.memory_committed = false;
        let n = self.measured.min(self.values.len());
        let (measured, commands) = self.values.split_at_mut(n);
        // The states are read where `fmi2SetReal` wrote them, and the commands are
        // written where `fmi2GetReal` reads them (a failed step's as 0).
        let r = self
            .ctl
            .step_into(
                t,
                states_in_place(measured),
                reference,
                &mut self.out,
                &mut FlatCommands(commands),
            )
            .map(|_| ());
        self.cache = Some((t, r));
        r
    }

    /// Value of an input or parameter (no computation); `None` for outputs.
    fn stored(&self, b: Bind) -> Option<f64> {
        match b {
            Bind::Param(at) => Some(param_value(self.ctl.config(), at)),
            Bind::Signal(s) => self.input(&s),
            Bind::Substeps | Bind::Sent(_) | Bind::Net(_) => None,
        }
    }

    fn input(&self, s: &SignalAt) -> Option<f64> {
        match s.signal.id {
            S::X | S::Y | S::Psi | S::Q => state_index(s).and_then(|(r, k)| self.state(r, k)),
            S::RefZetaD => self.reference.zeta_d.get(s.index).copied(),
            S::RefZetaDDot => self.reference.zeta_d_dot.get(s.index).copied(),
            _ => None,
        }
    }

    fn input_mut(&mut self, s: &SignalAt) -> Option<&mut f64> {
        match s.signal.id {
            S::X | S::Y | S::Psi | S::Q => state_index(s).and_then(|(r, k)| self.state_mut(r, k)),
            S::RefZetaD => self.reference.zeta_d.get_mut(s.index),
            S::RefZetaDDot => self.reference.zeta_d_dot.get_mut(s.index),
            _ => None,
        }
    }

    /// Component `k` of robot `robot`'s measured state (order of [`state_index`]).
    fn state(&self, robot: usize, k: usize) -> Option<f64> {
        self.measured().get(flat(robot, k, STATE_VALUES)?).copied()
    }

    /// [`Self::state`], writable.
    fn state_mut(&mut self, robot: usize, k: usize) -> Option<&mut f64> {
        let i = flat(robot, k, STATE_VALUES)?;
        self.values.get_mut(..self.measured)?.get_mut(i)
    }

    /// The measured states (the first `measured` of `values`).
    fn measured(&self) -> &[f64] {
        self.values.get(..self.measured).unwrap_or(&[])
    }

    /// Component `k` of robot `robot`'s command in the last step's output (order of
    /// [`command_values`]).
    fn command(&self, robot: usize, k: usize) -> Option<f64> {
        let i = self.measured + flat(robot, k, COMMAND_VALUES)?;
        self.values.get(i).copied()
    }

    fn store(&mut self, b: Bind, v: f64) -> Result<(), ModelError> {
        self.cache = None;
        match b {
            Bind::Signal(s) => {
                *self.input_mut(&s).ok_or(ModelError::NotSettable)? = v;
                Ok(())
            }
            Bind::Param(at) => {
                let mut cfg = *self.ctl.config();
                table::write_param(&mut cfg, at, v);
                self.ctl
                    .retune(&cfg)
                    .map_err(|error| ModelError::Refused { value: v, error })
            }
            Bind::Substeps | Bind::Sent(_) | Bind::Net(_) => Err(ModelError::NotSettable),
        }
    }

    /// An output of the last step (`ok`: the step succeeded; after a failure only
    /// the zero commands are meaningful).
    fn output(&self, s: &SignalAt, ok: bool) -> f64 {
        let o = &self.out;
        let z = |v: &[f64]| v.get(s.index).copied();
        let x = match s.signal.id {
            S::U | S::Omega | S::ULat | S::Delta | S::Dq => {
                command_index(s).and_then(|(r, k)| self.command(r, k))
            }
            _ if !ok => None,
            S::EeX | S::EeY | S::EeZ => {
                let k = [S::EeX, S::EeY, S::EeZ]
                    .iter()
                    .position(|x| *x == s.signal.id);
                o.ee.get(s.ee).and_then(|h| h.get(k?).copied())
            }
            S::Zeta => z(&o.zeta),
            S::ZetaD => z(&o.zeta_d),
            S::Error => z(&o.error),
            S::V => Some(o.lyapunov),
            S::Status => Some(f64::from(o.status.0)),
            S::RobotStatus => o.robot_status.get(s.robot).map(|x| f64::from(x.0)),
            _ => None,
        };
        x.unwrap_or(0.0)
    }

    /// Runs the step of this communication point unless `step` already holds its
    /// result; true if it succeeded. Inlined: the command loop calls it per value.
    #[inline(always)]
    fn step_once(&mut self, step: &mut Option<Result<(), ModelError>>, t: f64) -> bool {
        match step {
            Some(r) => r.is_ok(),
            None => {
                let r = self.compute(t);
                *step = Some(r);
                r.is_ok()
            }
        }
    }

    /// The general fast set: one pass resolves and stores each value, keeping the old
    /// ones; a refused call puts them back (see [`Model::set_reals_in_place`]).
    fn set_resolving(&mut self, vrs: &[u32], vals: &[f64]) -> bool {
        // A slot below `measured` is a measured state, a Real input (`slot`). One pass
        // stores, keeping each overwritten value, and sums `v · 0` (±0 for finite `v`,
        // NaN for the rest); a refused call puts the old values back. A call longer
        // than `undo` (a reference more than once) stops there and is refused too.
        let slots = self.slots.as_slice();
        let Some(states) = self.values.get_mut(..self.measured) else {
            return false;
        };
        let undo = self.undo.as_mut_slice();
        let (mut stored, mut nan) = (0, 0.0);
        for ((&vr, &v), old) in vrs.iter().zip(vals).zip(undo.iter_mut()) {
            let Some(x) = slots
                .get(vr as usize)
                .and_then(|&i| states.get_mut(i as usize))
            else {
                break;
            };
            *old = *x;
            *x = v;
            nan += v * 0.0;
            stored += 1;
        }
        if stored == vrs.len() && nan == 0.0 {
            self.cache = None;
            return true;
        }
        // Last first: a reference given twice gets back the value before both.
        for (&vr, &old) in vrs.iter().zip(undo.iter()).take(stored).rev() {
            if let Some(x) = slots
                .get(vr as usize)
                .and_then(|&i| states.get_mut(i as usize))
            {
                *x = old;
            }
        }
        false
    }

    /// Reads the leading values of `vrs` that have a slot, into `out`: states, and
    /// commands too if `stepped` (the step of this point ran); one load each, with
    /// the arrays in registers. Returns how many it read.
    fn get_slots(&self, vrs: &[u32], out: &mut [f64], stepped: bool) -> usize {
        let slots = self.slots.as_slice();
        let readable = if stepped {
            self.values.as_slice()
        } else {
            self.measured()
        };
        let mut read = 0;
        for (&vr, o) in vrs.iter().zip(out) {
            let Some(&v) = slots
                .get(vr as usize)
                .and_then(|&i| readable.get(i as usize))
            else {
                break;
            };
            *o = v;
            read += 1;
        }
        read
    }

    /// Stores `vals` into the measured states of `vrs` as long as they are measured
    /// states (one store each, in registers); returns how many it stored.
    fn set_slots(&mut self, vrs: &[u32], vals: &[f64]) -> usize {
        let slots = self.slots.as_slice();
        let measured = self.values.get_mut(..self.measured).unwrap_or(&mut []);
        let mut stored = 0;
        for (&vr, &v) in vrs.iter().zip(vals) {
            let Some(x) = slots
                .get(vr as usize)
                .and_then(|&i| measured.get_mut(i as usize))
            else {
                break;
            };
            *x = v;
            stored += 1;
        }
        stored
    }

    /// The value of a variable that has no slot: a stored input or parameter,
    /// or an output of the step (run through `step` at most once per call).
    fn general_value(
        &mut self,
        vr: usize,
        step: &mut Option<Result<(), ModelError>>,
        t: f64,
    ) -> Option<f64> {
        let b = *self.table.binds.get(vr)?;
        if let Some(v) = self.stored(b) {
            return Some(v);
        }
        let ok = self.step_once(step, t);
        match b {
            Bind::Signal(s) => Some(self.output(&s, ok)),
            _ => None,
        }
    }

    fn stored_vrs(&self) -> impl Iterator<Item = usize> + '_ {
        self.table
            .vars
            .iter()
            .enumerate()
            .filter(|(_, v)| v.causality != C::Output)
            .map(|(i, _)| i)
    }
}

/// Numbers in a saved command: u, u_lat, ω, δ and the joint rates.
pub(crate) const COMMAND_VALUES: usize = 4 + MAX_ARMS * JOINTS;

/// Numbers in a saved [`History`]: every robot's command, then the time (NaN: none).
const HISTORY_VALUES: usize = MAX_ROBOTS * COMMAND_VALUES + 1;

/// Numbers in a measured state: x, y, ψ and the joints arm by arm.
const STATE_VALUES: usize = 3 + MAX_ARMS * JOINTS;

/// Index of component `k` of robot `robot` in a robot-by-robot array of `width`
/// numbers per robot (`None` if `k` is not one of them).
fn flat(robot: usize, k: usize, width: usize) -> Option<usize> {
    (k < width).then(|| robot * width + k)
}

/// The model's `values` at the start: the fleet's initial states
/// ([`RobotState::initial`]), [`STATE_VALUES`] numbers per robot, then zero
/// commands.
fn initial_values(cfg: &FleetConfig<f64>) -> Vec<f64> {
    let n = cfg.robots().len();
    let mut m = Vec::with_capacity(n * (STATE_VALUES + COMMAND_VALUES));
    for s in cfg.robots().iter().map(RobotState::initial) {
        m.extend_from_slice(&s.pose);
        m.extend_from_slice(s.q.as_flattened());
    }
    m.resize(n * (STATE_VALUES + COMMAND_VALUES), 0.0);
    m
}

/// The robot states that `flat` holds, [`STATE_VALUES`] numbers each in the order
/// of [`state_index`] (a partial last state is left out), viewed in place.
fn states_in_place(flat: &[f64]) -> &[RobotState<f64>] {
    const _: () = assert!(
        mem::size_of::<RobotState<f64>>() == STATE_VALUES * mem::size_of::<f64>()
            && mem::align_of::<RobotState<f64>>() == mem::align_of::<f64>()
            && mem::offset_of!(RobotState<f64>, pose) == 0
            && mem::offset_of!(RobotState<f64>, q) == 3 * mem::size_of::<f64>()
    );
    let n = flat.len() / STATE_VALUES;
    // SAFETY: `RobotState<f64>` is `#[repr(C)]` with two arrays of f64, the pose then
    // the joints arm by arm: STATE_VALUES f64 without padding, aligned as f64
    // (asserted above), and every bit pattern is a valid f64. `flat` holds
    // n · STATE_VALUES initialised f64 in that order, and the view borrows it.
    unsafe { slice::from_raw_parts(flat.as_ptr().cast::<RobotState<f64>>(), n) }
}

/// A resolved `fmi2SetReal` reference list: the list, and the runs of consecutive
/// state slots its values fill, in call order (a reference given twice is a later run
/// and overwrites the earlier one, as the call's order says).
struct SetPlan {
    vrs: Vec<u32>,
    /// `(first slot, length)`; the lengths sum to `vrs.len()`.
    runs: Vec<(usize, usize)>,
}

impl SetPlan {
    /// An empty plan for lists of up to `capacity` references (allocated here: the
    /// plan never grows).
    fn with_capacity(capacity: usize) -> Self {
        SetPlan {
            vrs: Vec::with_capacity(capacity),
            runs: Vec::with_capacity(capacity),
        }
    }

    /// The plan is for this list (a plan is never empty).
    fn covers(&self, vrs: &[u32]) -> bool {
        !self.vrs.is_empty() && self.vrs.as_slice() == vrs
    }

    /// Stores `vals` (one per reference of the plan) into `states` if every one is
    /// finite; stores nothing otherwise.
    fn store(&self, vals: &[f64], states: &mut [f64]) -> bool {
        if !all_finite(vals) {
            return false;
        }
        let mut rest = vals;
        for &(slot, len) in &self.runs {
            let (Some(head), Some(to)) = (rest.get(..len), states.get_mut(slot..slot + len)) else {
                return false; // not reached: the runs were resolved against `states`
            };
            to.copy_from_slice(head);
            rest = rest.get(len..).unwrap_or(&[]);
        }
        true
    }

    /// Resolves `vrs`, a list just stored through `slots` into the first `measured`
    /// numbers, into the plan; a list longer than the capacity leaves no plan.
    fn record(&mut self, vrs: &[u32], slots: &[u32], measured: usize) {
        self.vrs.clear();
        self.runs.clear();
        if vrs.len() > self.vrs.capacity() {
            return;
        }
        for &vr in vrs {
            let slot = slots.get(vr as usize).map_or(usize::MAX, |&i| i as usize);
            if slot >= measured {
                self.runs.clear();
                return;
            }
            match self.runs.last_mut() {
                Some((first, len)) if *first + *len == slot => *len += 1,
                _ => self.runs.push((slot, 1)),
            }
        }
        self.vrs.extend_from_slice(vrs);
    }
}

/// A resolved `fmi2GetReal` reference list: the list, the index in
/// [`ControllerModel::values`] of each of its numbers, and whether one is a command
/// (the step of the point runs first).
struct GetPlan {
    vrs: Vec<u32>,
    slots: Vec<u32>,
    commands: bool,
}

impl GetPlan {
    /// An empty plan for lists of up to `capacity` references (allocated here: the
    /// plan never grows).
    fn with_capacity(capacity: usize) -> Self {
        GetPlan {
            vrs: Vec::with_capacity(capacity),
            slots: Vec::with_capacity(capacity),
            commands: false,
        }
    }

    /// The plan is for this list (a plan is never empty).
    fn covers(&self, vrs: &[u32]) -> bool {
        !self.vrs.is_empty() && self.vrs.as_slice() == vrs
    }

    /// Reads the plan's numbers from `values` into `out`.
    fn read(&self, values: &[f64], out: &mut [f64]) {
        for (o, &i) in out.iter_mut().zip(&self.slots) {
            if let Some(&v) = values.get(i as usize) {
                *o = v;
            }
        }
    }

    /// Resolves `vrs`, a list just read in full through `slots` (with a command
    /// among its numbers if `commands`), into the plan; a list longer than the
    /// capacity leaves no plan.
    fn record(&mut self, vrs: &[u32], slots: &[u32], commands: bool) {
        self.vrs.clear();
        self.slots.clear();
        if vrs.len() > self.vrs.capacity() {
            return;
        }
        for &vr in vrs {
            match slots.get(vr as usize) {
                Some(&i) if i != NO_SLOT => self.slots.push(i),
                _ => {
                    self.slots.clear();
                    return;
                }
            }
        }
        self.vrs.extend_from_slice(vrs);
        self.commands = commands;
    }
}

/// Every number is finite: the exponent field of none is all ones (one integer
/// `or` per number, which the compiler vectorises).
fn all_finite(vals: &[f64]) -> bool {
    const EXPONENT: u64 = 0x7ff0_0000_0000_0000;
    // A full exponent field plus one in its lowest bit carries into the sign bit.
    let carry = vals.iter().fold(0, |acc, v| {
        acc | (v.to_bits() & EXPONENT).wrapping_add(1 << 52)
    });
    carry >> 63 == 0
}

/// The step's commands written into flat numbers: robot `i`'s [`COMMAND_VALUES`] at
/// `i · COMMAND_VALUES` (order of [`put_command`]).
struct FlatCommands<'a>(&'a mut [f64]);

impl FlatCommands<'_> {
    fn robot(&mut self, i: usize) -> Option<&mut [f64; COMMAND_VALUES]> {
        let flat = self
            .0
            .get_mut(i * COMMAND_VALUES..(i + 1) * COMMAND_VALUES)?;
        flat.try_into().ok()
    }
}

impl CommandSink<f64> for FlatCommands<'_> {
    fn put(&mut self, _out: &mut Output<f64>, i: usize, cmd: RobotCommand<f64>) {
        if let Some(flat) = self.robot(i) {
            put_command(flat, &cmd);
        }
    }

    fn stop(&mut self, _out: &mut Output<f64>, n: usize) {
        for i in 0..n {
            if let Some(flat) = self.robot(i) {
                *flat = [0.0; COMMAND_VALUES];
            }
        }
    }
}

/// Writes a command as numbers into `flat`: u, u_lat, ω, δ, then the joint rates
/// arm by arm.
fn put_command(flat: &mut [f64; COMMAND_VALUES], c: &RobotCommand<f64>) {
    let (head, dq) = flat.split_at_mut(4);
    head.copy_from_slice(&[c.u, c.u_lat, c.omega, c.delta]);
    dq.copy_from_slice(c.dq.as_flattened());
}

/// A command as [`COMMAND_VALUES`] numbers (order of [`put_command`]).
pub(crate) fn command_values(c: &RobotCommand<f64>) -> [f64; COMMAND_VALUES] {
    let mut v = [0.0; COMMAND_VALUES];
    put_command(&mut v, c);
    v
}

/// Inverse of [`command_values`], reading [`COMMAND_VALUES`] numbers from `it`
/// (missing numbers are 0).
pub(crate) fn command_of(it: &mut impl Iterator<Item = f64>) -> RobotCommand<f64> {
    let mut v = [0.0; COMMAND_VALUES];
    v.iter_mut().zip(it).for_each(|(x, n)| *x = n);
    let mut c = RobotCommand::zero();
    let (head, dq) = v.split_at(4);
    [c.u, c.u_lat, c.omega, c.delta] = [head[0], head[1], head[2], head[3]];
    c.dq.as_flattened_mut().copy_from_slice(dq);
    c
}

/// The robot and component ([`ControllerModel::state`]) of a state signal: x, y, ψ,
/// then the joints arm by arm.
fn state_index(s: &SignalAt) -> Option<(usize, usize)> {
    let k = match s.signal.id {
        S::X => 0,
        S::Y => 1,
        S::Psi => 2,
        S::Q => 3 + s.arm * JOINTS + s.index,
        _ => return None,
    };
    Some((s.robot, k))
}

/// The robot and component ([`command_values`]) of a command signal.
fn command_index(s: &SignalAt) -> Option<(usize, usize)> {
    let k = match s.signal.id {
        S::U => 0,
        S::ULat => 1,
        S::Omega => 2,
        S::Delta => 3,
        S::Dq => 4 + s.arm * JOINTS + s.index,
        _ => return None,
    };
    Some((s.robot, k))
}

/// The slot of a variable without a number in `values`: its binding's general path.
const NO_SLOT: u32 = u32::MAX;

/// Where a variable's number lives in `values` ([`ControllerModel::values`], whose
/// first `measured` numbers are the states): a state's component, a command's
/// component past them, else [`NO_SLOT`].
fn slot(b: &Bind, measured: usize) -> u32 {
    let Bind::Signal(s) = b else {
        return NO_SLOT;
    };
    let state = state_index(s).and_then(|(r, k)| flat(r, k, STATE_VALUES));
    let command = command_index(s).and_then(|(r, k)| flat(r, k, COMMAND_VALUES));
    let i = state.or(command.map(|i| measured + i));
    i.and_then(|i| u32::try_from(i).ok()).unwrap_or(NO_SLOT)
}

fn history_values(h: &History<f64>) -> Vec<f64> {
    let mut v: Vec<f64> = h.commands.iter().flat_map(command_values).collect();
    v.push(h.t.unwrap_or(f64::NAN));
    v
}

fn history_of(v: &[f64]) -> History<f64> {
    let mut h = History::rest();
    let mut it = v.iter().copied();
    for c in h.commands.iter_mut() {
        *c = command_of(&mut it);
    }
    h.t = it.next().filter(|t| !t.is_nan());
    h
}

impl Model for ControllerModel {
    fn table(&self) -> &[Var] {
        &self.table.vars
    }

    fn get_real(&mut self, vr: usize, t: f64) -> Result<f64, ModelError> {
        let mut v = [0.0];
        let vr = u32::try_from(vr).map_err(|_| ModelError::InvalidValueReference(vr))?;
        self.get_reals(&[vr], &mut v, t).map(|_| v[0])
    }

    fn get_reals(&mut self, vrs: &[u32], out: &mut [f64], t: f64) -> Result<(), ModelError> {
        // Inputs and parameters are stored values; outputs come from the step at
        // this communication point, computed (or taken from the cache) once per call.
        let mut step: Option<Result<(), ModelError>> = None;
        let mut done = 0;
        let n = vrs.len().min(out.len());
        while done < n {
            done += self.get_slots(&vrs[done..n], &mut out[done..n], step.is_some());
            let (Some(&vr), Some(o)) = (vrs.get(done), out.get_mut(done)) else {
                break;
            };
            // A command before the step ran, or a value without a slot.
            let vr = vr as usize;
            *o = match self.slots.get(vr).map(|&i| i as usize) {
                Some(i) if i < self.values.len() => {
                    self.step_once(&mut step, t);
                    self.values.get(i).copied()
                }
                _ => self.general_value(vr, &mut step, t),
            }
            .unwrap_or(0.0);
            done += 1;
        }
        step.unwrap_or(Ok(()))
    }

    fn set_reals(&mut self, vrs: &[u32], vals: &[f64]) -> Result<(), (usize, ModelError)> {
        // Measured states through their slots; anything else on the general path.
        self.cache = None;
        let mut done = 0;
        let n = vrs.len().min(vals.len());
        while done < n {
            done += self.set_slots(&vrs[done..n], &vals[done..n]);
            let (Some(&vr), Some(&v)) = (vrs.get(done), vals.get(done)) else {
                break;
            };
            self.set_real(vr as usize, v).map_err(|e| (done, e))?;
            done += 1;
        }
        Ok(())
    }

    fn set_reals_in_place(&mut self, vrs: &[u32], vals: &[f64]) -> bool {
        if vrs.len() == vals.len() && self.set_plan.covers(vrs) {
            let Some(states) = self.values.get_mut(..self.measured) else {
                return false;
            };
            if !self.set_plan.store(vals, states) {
                return false;
            }
            #[cfg(test)]
            {
                self.plan_hits[0] += 1;
            }
            self.cache = None;
            return true;
        }
        if !self.set_resolving(vrs, vals) {
            return false;
        }
        self.set_plan.record(vrs, &self.slots, self.measured);
        true
    }

    fn get_reals_in_place(
        &mut self,
        vrs: &[u32],
        out: &mut [f64],
        t: f64,
    ) -> Option<Result<(), ModelError>> {
        // Every value with a slot is a state or a command (`slot`): the states are
        // read as they are, the commands after the step of this point.
        let n = vrs.len();
        let out = out.get_mut(..n)?;
        if self.get_plan.covers(vrs) {
            let r = match self.get_plan.commands {
                true => self.compute(t),
                false => Ok(()),
            };
            self.get_plan.read(&self.values, out);
            #[cfg(test)]
            {
                self.plan_hits[1] += 1;
            }
            return Some(r);
        }
        let done = self.get_slots(vrs, out, false);
        if done == n {
            self.get_plan.record(vrs, &self.slots, false);
            return Some(Ok(()));
        }
        let next = vrs.get(done).and_then(|&vr| self.slots.get(vr as usize))?;
        if *next as usize >= self.values.len() {
            return None; // no slot
        }
        let r = self.compute(t);
        let rest = self.get_slots(vrs.get(done..)?, out.get_mut(done..)?, true);
        if done + rest != n {
            return None;
        }
        self.get_plan.record(vrs, &self.slots, true);
        Some(r)
    }

    fn set_real(&mut self, vr: usize, v: f64) -> Result<(), ModelError> {
        let b = *self
            .table
            .binds
            .get(vr)
            .ok_or(ModelError::InvalidValueReference(vr))?;
        self.store(b, v)
    }

    fn get_integer(&mut self, vr: usize, t: f64) -> Result<i32, ModelError> {
        match self.table.binds[vr] {
            Bind::Signal(s) if matches!(s.signal.id, S::Status | S::RobotStatus) => {
                self.compute(t)?;
                Ok(self.output(&s, true) as i32)
            }
            _ => Err(ModelError::NotInteger),
        }
    }

    fn set_integer(&mut self, _vr: usize, _v: i32) -> Result<(), ModelError> {
        Err(ModelError::NotSettable)
    }

    fn exit_initialization(&mut self, _t: f64) -> Result<(), ModelError> {
        self.cache = None;
        Ok(())
    }

    fn do_step(&mut self, t: f64, _h: f64) -> Result<(), ModelError> {
        // The commands of this communication point hold over the step: the next
        // point's limits act on their change (an error here already set them to 0).
        // Only the fleet's robots have commands: the rest of the memory stays as it
        // was (at rest), and copying the fleet's part spares a 1.5 KB copy per step.
        let _ = self.compute(t);
        let h = self.ctl.history();
        let n = self.ctl.config().n_robots;
        for (c, new) in self.committed.commands.iter_mut().zip(&h.commands).take(n) {
            *c = *new;
        }
        self.committed.t = h.t;
        self.memory_committed = true;
        self.cache = None;
        Ok(())
    }

    fn reset(&mut self) {
        // The initial configuration was valid when the instance was created.
        if let Ok(c) = Controller::new(self.initial_cfg) {
            self.ctl = c;
        }
        self.values = initial_values(&self.initial_cfg);
        self.reference = self.initial_reference;
        self.cache = None;
        self.committed = History::rest();
        self.memory_committed = false;
    }

    fn save(&self) -> Vec<u8> {
        let mut vals: Vec<f64> = self
            .stored_vrs()
            .map(|vr| self.stored(self.table.binds[vr]).unwrap_or(0.0))
            .collect();
        vals.extend(history_values(&self.committed));
        pack(&vals)
    }

    fn restore(&mut self, bytes: &[u8]) -> Result<(), ModelError> {
        let vrs: Vec<usize> = self.stored_vrs().collect();
        let vals = unpack(bytes, vrs.len() + HISTORY_VALUES).ok_or(ModelError::StateSize)?;
        let backup = (self.ctl, self.values.clone(), self.reference);
        for (vr, v) in vrs.iter().zip(&vals) {
            if let Err(e) = self.store(self.table.binds[*vr], *v) {
                (self.ctl, self.values, self.reference) = backup;
                return Err(e);
            }
        }
        self.committed = history_of(vals.get(vrs.len()..).unwrap_or(&[]));
        self.memory_committed = false;
        self.cache = None;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Ty;

    /// The number the controller's own step gives for an output signal, or the
    /// state it was given for an input one (read field by field, not through the
    /// model's slots).
    fn expected(s: &SignalAt, states: &[RobotState<f64>], out: &Output<f64>) -> Option<f64> {
        let c = out.commands.get(s.robot)?;
        let st = states.get(s.robot)?;
        Some(match s.signal.id {
            S::X => st.pose[0],
            S::Y => st.pose[1],
            S::Psi => st.pose[2],
            S::Q => st.q[s.arm][s.index],
            S::U => c.u,
            S::ULat => c.u_lat,
            S::Omega => c.omega,
            S::Delta => c.delta,
            S::Dq => c.dq[s.arm][s.index],
            _ => return None,
        })
    }

    /// The dual-arm fleet, its controller model, and states a little off the initial
    /// ones (distinct in every component).
    fn dual_arm() -> (Fleet, ControllerModel, Vec<RobotState<f64>>) {
        perturbed(include_str!("../../examples/fleets/dual-arm.toml"))
    }

    /// The fleet `text`, its controller model, and states a little off the initial
    /// ones (distinct in every component).
    fn perturbed(text: &str) -> (Fleet, ControllerModel, Vec<RobotState<f64>>) {
        let fleet = comanip_fleet::parse(text).unwrap();
        let m = ControllerModel::new(&fleet).unwrap();
        let states: Vec<RobotState<f64>> = fleet
            .config
            .robots()
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let mut s = RobotState::initial(r);
                s.pose[0] += 0.01 * (i as f64 + 1.0);
                s.q.as_flattened_mut()
                    .iter_mut()
                    .enumerate()
                    .for_each(|(k, q)| *q += 0.001 * k as f64);
                s
            })
            .collect();
        (fleet, m, states)
    }

    /// The value references of `m`'s signals that `f` indexes (states or commands),
    /// each with the value of `states` and `out` for it.
    fn signals(
        m: &ControllerModel,
        f: fn(&SignalAt) -> Option<(usize, usize)>,
        states: &[RobotState<f64>],
        out: &Output<f64>,
    ) -> (Vec<u32>, Vec<f64>) {
        (0..m.table.binds.len() as u32)
            .filter_map(|vr| match m.table.binds[vr as usize] {
                Bind::Signal(s) if f(&s).is_some() => Some((vr, expected(&s, states, out)?)),
                _ => None,
            })
            .unzip()
    }

    /// The value reference of `m`'s first parameter.
    fn first_param(m: &ControllerModel) -> usize {
        let param = |b: &Bind| matches!(b, Bind::Param(_));
        m.table.binds.iter().position(param).unwrap()
    }

    /// The fast paths' premise, for every reference fleet: a variable with a slot
    /// below `measured` is a Real input (settable in every state `fmi2SetReal` is
    /// allowed in), one with a slot past them a Real output; every state and command
    /// signal has a slot.
    #[test]
    fn slots_are_real_inputs_and_outputs() {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../examples/fleets");
        let mut fleets = 0;
        for e in std::fs::read_dir(dir).unwrap() {
            let path = e.unwrap().path();
            let text = std::fs::read_to_string(&path).unwrap();
            let fleet = comanip_fleet::parse(&text).unwrap_or_else(|e| panic!("{path:?}: {e}"));
            let m = ControllerModel::new(&fleet).unwrap();
            for (vr, (&slot, v)) in m.slots.iter().zip(&m.table.vars).enumerate() {
                let sig = match m.table.binds[vr] {
                    Bind::Signal(s) => Some(s),
                    _ => None,
                };
                let is = |f: fn(&SignalAt) -> Option<(usize, usize)>| {
                    sig.is_some_and(|s| f(&s).is_some())
                };
                let slot = slot as usize;
                if slot < m.measured {
                    assert!(v.ty == Ty::Real && v.causality == C::Input, "{}", v.name);
                } else if slot < m.values.len() {
                    assert!(v.ty == Ty::Real && v.causality == C::Output, "{}", v.name);
                } else {
                    assert_eq!(slot, NO_SLOT as usize, "{}", v.name);
                }
                assert_eq!(is(state_index), slot < m.measured, "{}", v.name);
                assert_eq!(
                    is(command_index),
                    (m.measured..m.values.len()).contains(&slot),
                    "{}",
                    v.name
                );
            }
            fleets += 1;
        }
        assert!(fleets >= 5, "{fleets} fleets");
    }

    /// `fmi2SetReal`'s fast path stores a call of finite states whole (in the
    /// controller's own step on them, `fmi2GetReal`'s fast path reads its commands;
    /// on one robot with two arms and on four of three platforms) and refuses any
    /// other call with every state as it was, bit for bit: a NaN or infinity after
    /// good values (one reference twice among them), a reference outside the table,
    /// a parameter, a command.
    #[test]
    fn in_place_calls_store_all_or_nothing() {
        let fleets = [
            include_str!("../../examples/fleets/dual-arm.toml"),
            include_str!("../../examples/fleets/paper-4.toml"),
        ];
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        for text in fleets {
            let (fleet, mut m, states) = perturbed(text);
            let (vrs, vals) = signals(&m, state_index, &states, &Output::zero());
            assert!(m.set_reals_in_place(&vrs, &vals));
            let t = 0.25;
            let mut ctl = Controller::new(fleet.config).unwrap();
            let mut out = Output::zero();
            ctl.step(t, &states, None, &mut out).unwrap();
            let (cmds, want) = signals(&m, command_index, &states, &out);
            let mut got = vec![f64::NAN; cmds.len()];
            assert_eq!(m.get_reals_in_place(&cmds, &mut got, t), Some(Ok(())));
            assert_eq!(bits(&got), bits(&want));
            assert!(want.iter().all(|&c| c != 0.0), "every command written");

            let param = first_param(&m);
            let before = m.values.clone();
            let (x, y) = (vrs[0], vrs[1]);
            for (bad_vrs, bad_vals) in [
                (vec![x, y, x, y], vec![1.0, 2.0, 3.0, f64::NAN]),
                (vec![x, x, y], vec![1.0, 2.0, f64::INFINITY]),
                (vec![y, x], vec![-f64::INFINITY, 1.0]),
                (vec![x, u32::MAX], vec![1.0, 2.0]),
                (vec![x, param as u32], vec![1.0, 0.5]),
                (vec![x, cmds[0]], vec![1.0, 2.0]),
            ] {
                assert!(!m.set_reals_in_place(&bad_vrs, &bad_vals), "{bad_vrs:?}");
                assert_eq!(bits(&m.values), bits(&before), "{bad_vrs:?} {bad_vals:?}");
            }
            // Longer than the states (every one twice): left to the checked path.
            let twice: Vec<u32> = vrs.iter().chain(&vrs).copied().collect();
            assert!(!m.set_reals_in_place(&twice, &vec![0.5; twice.len()]));
            assert_eq!(bits(&m.values), bits(&before));
            // One value alone is a call too.
            assert!(m.set_reals_in_place(&[y], &[0.75]));
            let mut one = [0.0];
            assert_eq!(m.get_reals_in_place(&[y], &mut one, t), Some(Ok(())));
            assert_eq!(one, [0.75]);
            let mut two = [0.0; 2];
            assert_eq!(m.get_reals_in_place(&[x, param as u32], &mut two, t), None);
            assert_eq!(m.get_reals_in_place(&[u32::MAX], &mut one, t), None);
        }
    }

    /// A list given again takes its plan (one run per robot: its pose and joints) and
    /// stores what the resolving pass stores; with a non-finite value anywhere it
    /// stores nothing and keeps the plan, as a refused new list does; a reference
    /// given twice is stored last on both paths; a new list replaces the plan.
    #[test]
    fn a_repeated_set_list_takes_its_plan() {
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        for text in [
            include_str!("../../examples/fleets/dual-arm.toml"),
            include_str!("../../examples/fleets/paper-4.toml"),
        ] {
            let (fleet, mut m, states) = perturbed(text);
            let (vrs, vals) = signals(&m, state_index, &states, &Output::zero());
            let read = |m: &mut ControllerModel, vrs: &[u32]| {
                let mut got = vec![f64::NAN; vrs.len()];
                assert_eq!(m.get_reals_in_place(vrs, &mut got, 0.0), Some(Ok(())));
                got
            };
            assert!(!m.set_plan.covers(&[]) && !m.set_plan.covers(&vrs));
            assert!(m.set_reals_in_place(&vrs, &vals));
            assert_eq!(m.set_plan.vrs, vrs);
            assert!(m.set_plan.covers(&vrs) && !m.set_plan.covers(&vrs[1..]));
            assert_eq!(m.plan_hits, [0, 0]);
            let runs: Vec<(usize, usize)> = (fleet.config.robots().iter().enumerate())
                .map(|(r, rc)| (r * STATE_VALUES, 3 + rc.n_arms * JOINTS))
                .collect();
            assert_eq!(m.set_plan.runs, runs);
            let other: Vec<f64> = vals.iter().map(|v| v * 1.5 + 0.125).collect();
            assert!(m.set_reals_in_place(&vrs, &other));
            assert_eq!(m.plan_hits[0], 1);
            assert_eq!(bits(&read(&mut m, &vrs)), bits(&other));

            let before = m.values.clone();
            for k in 0..vrs.len() {
                for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                    let mut v = vals.clone();
                    v[k] = bad;
                    assert!(!m.set_reals_in_place(&vrs, &v), "{k} {bad}");
                    assert_eq!(bits(&m.values), bits(&before), "{k} {bad}");
                }
            }
            assert!(!m.set_reals_in_place(&[vrs[0], u32::MAX], &[1.0, 2.0]));
            assert_eq!(m.set_plan.vrs, vrs);
            assert_eq!(bits(&m.values), bits(&before));

            let (x, y) = (vrs[0], vrs[1]);
            for _ in 0..2 {
                assert!(m.set_reals_in_place(&[x, y, x], &[1.0, 2.0, 3.0]));
                assert_eq!(read(&mut m, &[x, y]), [3.0, 2.0]);
            }
            assert_eq!(m.set_plan.runs, [(0, 2), (0, 1)]);
            assert!(m.set_reals_in_place(&vrs, &vals));
            assert_eq!(m.set_plan.vrs, vrs);
            assert_eq!(bits(&read(&mut m, &vrs)), bits(&vals));
        }
    }

    /// A get list given again takes its plan: commands of the step on the states
    /// set since (the step runs first), states alone without a step, a reference
    /// twice read twice; a list with a value that has no slot is declined and
    /// leaves the plan; a new list replaces it.
    #[test]
    fn a_repeated_get_list_takes_its_plan() {
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        let (fleet, mut m, states) = perturbed(include_str!("../../examples/fleets/paper-4.toml"));
        let (vrs, vals) = signals(&m, state_index, &states, &Output::zero());
        let (cmds, _) = signals(&m, command_index, &states, &Output::zero());
        let commands_at = |m: &ControllerModel, states: &[RobotState<f64>], t: f64| {
            let mut ctl = Controller::new(fleet.config).unwrap();
            let mut out = Output::zero();
            ctl.step(t, states, None, &mut out).unwrap();
            signals(m, command_index, states, &out).1
        };
        let t = 0.25;
        let mut got = vec![f64::NAN; cmds.len()];
        for later in [false, true] {
            let now: Vec<RobotState<f64>> = match later {
                false => states.clone(),
                true => states
                    .iter()
                    .map(|s| RobotState {
                        pose: s.pose.map(|p| p + 0.01),
                        ..*s
                    })
                    .collect(),
            };
            let vals: Vec<f64> = signals(&m, state_index, &now, &Output::zero()).1;
            assert!(m.set_reals_in_place(&vrs, &vals));
            assert_eq!(m.get_reals_in_place(&cmds, &mut got, t), Some(Ok(())));
            assert_eq!(m.get_plan.vrs, cmds);
            assert!(m.get_plan.commands);
            assert_eq!(bits(&got), bits(&commands_at(&m, &now, t)), "{later}");
            assert_eq!(m.plan_hits[1], usize::from(later));
        }
        // A list as long as the plan's capacity is kept, a longer one not.
        let capacity = m.get_plan.vrs.capacity();
        for (len, kept) in [(capacity, true), (capacity + 1, false)] {
            let long = vec![cmds[0]; len];
            let mut out = vec![f64::NAN; len];
            assert_eq!(m.get_reals_in_place(&long, &mut out, t), Some(Ok(())));
            assert_eq!(m.get_plan.covers(&long), kept, "{len}");
        }
        // States alone: no step (the cache stays empty after a set).
        assert!(m.set_reals_in_place(&vrs, &vals));
        let mut read = vec![f64::NAN; vrs.len()];
        for _ in 0..2 {
            assert_eq!(m.get_reals_in_place(&vrs, &mut read, t), Some(Ok(())));
            assert_eq!(bits(&read), bits(&vals));
            assert!(!m.get_plan.commands && m.cache.is_none());
        }
        // Twice the same reference, a command before a state.
        let twice = [cmds[0], vrs[1], cmds[0]];
        let mut three = [f64::NAN; 3];
        for _ in 0..2 {
            assert_eq!(m.get_reals_in_place(&twice, &mut three, t), Some(Ok(())));
            assert_eq!(three[1], vals[1]);
            assert_eq!(three[0].to_bits(), three[2].to_bits());
        }
        assert_eq!(m.get_plan.vrs, twice);
        let param = first_param(&m) as u32;
        assert_eq!(
            m.get_reals_in_place(&[cmds[0], param], &mut three[..2], t),
            None
        );
        assert_eq!(m.get_plan.vrs, twice);
    }

    /// Finite is every number whose exponent field is not all ones: zeros,
    /// subnormals and the extremes are, infinities and every NaN are not.
    #[test]
    fn all_finite_is_is_finite() {
        let finite = [
            0.0,
            -0.0,
            5e-324,
            -f64::MIN_POSITIVE,
            f64::MAX,
            f64::MIN,
            1.0,
        ];
        let not = [
            f64::NAN,
            -f64::NAN,
            f64::from_bits(0x7ff0_0000_0000_0001),
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        assert!(all_finite(&finite) && all_finite(&[]));
        // Two of them (one cannot cancel the other).
        for (x, y) in not.iter().zip(not.iter().rev()) {
            assert!(!all_finite(&[1.0, *x, 2.0, *y]), "{x} {y}");
        }
        for x in not {
            for k in 0..=finite.len() {
                let mut v = finite.to_vec();
                v.insert(k, x);
                assert!(!all_finite(&v), "{x} at {k}");
            }
        }
    }

    /// The view of flat numbers as robot states: whole states only, each component
    /// where [`state_index`] puts it.
    #[test]
    fn states_in_place_are_the_flat_numbers() {
        let flat: Vec<f64> = (0..2 * STATE_VALUES + 5).map(|k| k as f64).collect();
        let view = states_in_place(&flat);
        assert_eq!(view.len(), 2);
        for (r, s) in view.iter().enumerate() {
            let x = |k: usize| (r * STATE_VALUES + k) as f64;
            assert_eq!(s.pose, [x(0), x(1), x(2)]);
            for (a, arm) in s.q.iter().enumerate() {
                for (j, q) in arm.iter().enumerate() {
                    assert_eq!(*q, x(3 + a * JOINTS + j));
                }
            }
        }
        assert!(states_in_place(&flat[..STATE_VALUES - 1]).is_empty());
    }

    /// Two communication points are the controller's two steps, the second acting on
    /// the first's commands (the limits fleet's acceleration limits), each evaluated
    /// twice: `doStep` commits every robot's commands, and a second evaluation starts
    /// from them.
    #[test]
    fn two_points_are_two_steps_of_the_controller() {
        let (fleet, mut m, states) = perturbed(include_str!("../../examples/fleets/limits.toml"));
        let mut later = states.clone();
        later.iter_mut().for_each(|s| s.pose[1] += 0.02);
        let (t0, h) = (0.5, 0.01);
        let mut ctl = Controller::new(fleet.config).unwrap();
        let mut out = Output::zero();
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        for (k, s) in [&states, &later].into_iter().enumerate() {
            let t = t0 + k as f64 * h;
            let (vrs, vals) = signals(&m, state_index, s, &Output::zero());
            ctl.step(t, s, None, &mut out).unwrap();
            let (cmds, want) = signals(&m, command_index, s, &out);
            // Evaluated twice, the second time from the committed memory.
            for _ in 0..2 {
                assert!(m.set_reals_in_place(&vrs, &vals));
                let mut got = vec![f64::NAN; cmds.len()];
                assert_eq!(m.get_reals_in_place(&cmds, &mut got, t), Some(Ok(())));
                assert_eq!(bits(&got), bits(&want), "point {k}");
            }
            m.do_step(t, h).unwrap();
        }
        let mut fresh = Controller::new(fleet.config).unwrap();
        let mut alone = Output::zero();
        fresh.step(t0 + h, &later, None, &mut alone).unwrap();
        assert_ne!(
            alone.commands, out.commands,
            "the first point's commands matter"
        );
    }

    /// A failed step's commands read 0, and its error is the controller's.
    #[test]
    fn a_failed_steps_commands_read_zero() {
        let (_, mut m, states) = perturbed(include_str!("../../examples/fleets/paper-4.toml"));
        let t = 0.25;
        let (vrs, vals) = signals(&m, state_index, &states, &Output::zero());
        assert!(m.set_reals_in_place(&vrs, &vals));
        let (cmds, _) = signals(&m, command_index, &states, &Output::zero());
        let mut got = vec![f64::NAN; cmds.len()];
        assert_eq!(m.get_reals_in_place(&cmds, &mut got, t), Some(Ok(())));
        assert!(got.iter().any(|&c| c != 0.0));
        // Every robot where the first one is: the formation is singular.
        let same: Vec<RobotState<f64>> = states.iter().map(|_| states[0]).collect();
        let (vrs, vals) = signals(&m, state_index, &same, &Output::zero());
        assert!(m.set_reals_in_place(&vrs, &vals));
        let r = m.get_reals_in_place(&cmds, &mut got, t);
        assert!(
            matches!(r, Some(Err(ModelError::Controller { .. }))),
            "{r:?}"
        );
        assert!(got.iter().all(|&c| c == 0.0), "{got:?}");
    }

    /// One `set_reals` of every state in reverse order with a parameter among them,
    /// then one `get_reals` of every Real variable in the order `order` gives
    /// (commands, states, parameters and formation outputs interleaved): the states
    /// read back as set, the commands are those of the controller's own step on
    /// them, and every other value is what a call for it alone returns.
    fn check_batched(order: fn(&ControllerModel, Vec<u32>) -> Vec<u32>) {
        let (fleet, mut m, states) = dual_arm();
        let (mut vrs, mut vals) = signals(&m, state_index, &states, &Output::zero());
        vrs.reverse();
        vals.reverse();
        let param = first_param(&m);
        let param_value = m.get_real(param, 0.0).unwrap();
        vrs.insert(vrs.len() / 2, param as u32);
        vals.insert(vals.len() / 2, param_value);
        m.set_reals(&vrs, &vals).unwrap();

        let t = 0.25;
        let mut ctl = Controller::new(fleet.config).unwrap();
        let mut out = Output::zero();
        ctl.step(t, &states, None, &mut out).unwrap();
        let reals: Vec<u32> = (0..m.table.vars.len() as u32)
            .filter(|&vr| m.table.vars[vr as usize].ty == crate::model::Ty::Real)
            .collect();
        let all = order(&m, reals);
        let mut got = vec![f64::NAN; all.len()];
        m.get_reals(&all, &mut got, t).unwrap();
        for (&vr, &g) in all.iter().zip(&got) {
            let want = match m.table.binds[vr as usize] {
                Bind::Signal(s) => expected(&s, &states, &out),
                _ => None,
            };
            let alone = m.get_real(vr as usize, t).unwrap();
            let name = &m.table.vars[vr as usize].name;
            match want {
                Some(w) => assert_eq!(g.to_bits(), w.to_bits(), "{name}"),
                None => assert_eq!(g.to_bits(), alone.to_bits(), "{name}"),
            }
        }
        assert!(out.commands.iter().any(|c| c.u != 0.0 && c.dq[0][0] != 0.0));
    }

    /// [`check_batched`] with the variables in reverse order: formation outputs
    /// first, so the step runs before the first command.
    #[test]
    fn batched_values_in_reverse_order_are_the_controllers() {
        check_batched(|_, mut vrs| {
            vrs.reverse();
            vrs
        });
    }

    /// [`check_batched`] with a state, then the commands, then everything else: the
    /// first command comes before the step has run.
    #[test]
    fn batched_values_commands_first_are_the_controllers() {
        check_batched(|m, vrs| {
            let is = |vr: &u32, f: fn(&SignalAt) -> Option<(usize, usize)>| matches!(m.table.binds[*vr as usize], Bind::Signal(s) if f(&s).is_some());
            let state = vrs.iter().copied().filter(|vr| is(vr, state_index)).take(1);
            let commands = vrs.iter().copied().filter(|vr| is(vr, command_index));
            let rest = vrs.iter().copied().filter(|vr| !is(vr, command_index));
            state.chain(commands).chain(rest).collect()
        });
    }
}
