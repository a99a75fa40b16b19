//! The models' variable tables, derived from the core's schema (DESIGN §7, §12.3):
//! the signal table gives the inputs and outputs, the parameter table the FMI
//! parameters (the controller's tunable rows, split between coordinator and robot
//! controllers; the plant's geometry and initial state). Names, units, descriptions, start values and ModelStructure
//! dependencies all come from the rows; each variable carries a [`Bind`] that says
//! what it is bound to.

use crate::model::{Causality, Ty, Var, Variability};
use crate::Kind;
use comanip_core::fields::FieldRef;
use comanip_core::schema::{Fmu, Shape};
use comanip_core::signals::{
    expand_signals, write_zeta_component, Deps, Kind as SigKind, Role, Scope, SignalAt,
};
use comanip_core::{At, FleetConfig, ParamId};
use comanip_fleet::Fleet;
use std::fmt::Write as _;

/// What a variable is bound to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Bind {
    /// A signal instance (state, command, output, external reference).
    Signal(SignalAt),
    /// A parameter component (`at.index`), or with `at.index == None` a parameter
    /// given as one number for all its components.
    Param(At),
    /// The plant's RK4 sub-steps per communication step.
    Substeps,
    /// The network's input `sent.<name>` of a relayed signal.
    Sent(SignalAt),
    /// A variable of the network model itself.
    Net(NetVar),
}

/// The network model's own variables (DESIGN §12.4).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NetVar {
    /// Delay of every message, s (parameter).
    Delay,
    /// Probability that a message is lost (parameter).
    Loss,
    /// Seed of the loss draws (Integer parameter).
    Seed,
    /// Messages sent so far (Integer output).
    Sent,
    /// Messages lost so far (Integer output).
    Lost,
}

/// A model's variables: the table (value reference = index) and the bindings.
pub struct Table {
    /// Variables, value reference = index.
    pub vars: Vec<Var>,
    /// What each variable is bound to (same index).
    pub binds: Vec<Bind>,
}

impl Table {
    fn push(&mut self, v: Var, b: Bind) -> usize {
        self.vars.push(v);
        self.binds.push(b);
        self.vars.len() - 1
    }
}

/// The role of a signal instance in a model (a robot FMU has only its robot's).
fn role(kind: Kind, cfg: &FleetConfig<f64>, s: &SignalAt) -> Role {
    match kind {
        Kind::Controller => s.signal.controller,
        Kind::Plant => s.signal.plant,
        Kind::Coordinator => s.signal.coordinator,
        Kind::Network => s.signal.network,
        Kind::Robot(i) => robot_role(i, cfg, s),
    }
}

/// [`role`] in robot `i`'s FMU. Not inlined: inlined, the optimiser may compare `i`
/// before it has checked that the kind is a robot, i.e. branch on the payload bytes
/// of another kind, which are never written (harmless, but valgrind reports a
/// conditional jump on uninitialised memory in the FMU misuse test).
#[inline(never)]
fn robot_role(i: usize, cfg: &FleetConfig<f64>, s: &SignalAt) -> Role {
    match s.signal.scope {
        Scope::Robot | Scope::Joint if s.robot == i => s.signal.robot,
        Scope::Ee if robot_of_ee(cfg, s.ee) == i => s.signal.robot,
        _ => Role::None,
    }
}

/// Whether model `kind` exposes parameter component `at`: the controller every
/// controller row, the coordinator the trajectory, formation and K1, K2; a robot
/// controller its own robot's and arms' rows, k3, k4 and `[control]`; the plant
/// the geometry and initial state.
fn exposes(kind: Kind, at: At) -> bool {
    use comanip_core::schema::Section as Sec;
    let row = at.param.row();
    match kind {
        Kind::Controller => row.fmu == Fmu::Controller,
        Kind::Plant => row.fmu == Fmu::Plant,
        Kind::Network => false,
        _ if row.fmu != Fmu::Controller => false,
        Kind::Coordinator => {
            matches!(row.section, Sec::Trajectory | Sec::Formation)
                || matches!(at.param, ParamId::K1 | ParamId::K2)
        }
        Kind::Robot(i) => robot_exposes(i, at),
    }
}

/// [`exposes`] for robot `i`'s FMU (not inlined for the reason of [`robot_role`]).
#[inline(never)]
fn robot_exposes(i: usize, at: At) -> bool {
    use comanip_core::schema::Section as Sec;
    match at.param.row().section {
        Sec::Robot | Sec::Arm => at.robot == Some(i),
        Sec::Gains => matches!(at.param, ParamId::K3 | ParamId::K4),
        Sec::Control => true,
        _ => false,
    }
}

fn signal_var(causality: Causality, s: &SignalAt, start: Option<f64>) -> Var {
    let mut desc = String::new();
    let _ = comanip_core::signals::write_pattern(&mut desc, s.signal.desc, s);
    let mut v = Var::real(
        s.to_string(),
        causality,
        Variability::Continuous,
        if causality == Causality::Output {
            None
        } else {
            start
        },
        Some(s.unit()),
        desc,
    );
    if s.signal.kind == SigKind::Integer {
        v.ty = Ty::Integer;
        v.variability = Variability::Discrete;
        v.unit = None;
    }
    v
}

/// The FMU name of a parameter component: `gains.k1[3]`, `formation.shape[2,3]`,
/// `robot[1].x0`, `robot[2].arm[1].links[4]`; `None` for the whole (broadcast) row.
fn param_name(at: At) -> String {
    let p = at.param.row();
    let (key, parts): (&str, Vec<&str>) = match p.fmu_key {
        Some(k) if k.contains(',') => (p.key, k.split(',').collect()),
        Some(k) => (k, Vec::new()),
        None => (p.key, Vec::new()),
    };
    let mut s = match (at.robot, at.arm, p.section) {
        (Some(i), Some(j), comanip_core::schema::Section::Arm) => {
            format!("robot[{}].arm[{}].", i + 1, j + 1)
        }
        (Some(i), _, comanip_core::schema::Section::Robot) => format!("robot[{}].", i + 1),
        _ => format!("{}.", p.section.name()),
    };
    match (at.index, p.shape) {
        (Some(c), _) if !parts.is_empty() => s.push_str(parts.get(c).copied().unwrap_or(key)),
        (Some(c), Shape::Shapes) => {
            let _ = write!(s, "{key}[{},{}]", c / 3 + 1, c % 3 + 1);
        }
        (Some(c), _) if p.shape != Shape::Scalar => {
            let _ = write!(s, "{key}[{}]", c + 1);
        }
        _ => s.push_str(key),
    }
    s
}

fn param_desc(at: At) -> String {
    let p = at.param.row();
    let mut d = p.desc.to_string();
    if let Some(i) = at.robot {
        let _ = write!(d, "; robot {}", i + 1);
        if p.section == comanip_core::schema::Section::Arm {
            let _ = write!(d, ", arm {}", at.arm.unwrap_or(0) + 1);
        }
    }
    match (p.shape, at.index) {
        (Shape::PerZeta, Some(c)) => {
            d.push_str(" (");
            let _ = write_zeta_component(&mut d, c);
            d.push(')');
        }
        (Shape::PerZeta, None) => d.push_str(" (every zeta component)"),
        (Shape::PerAxis, Some(c)) => {
            let _ = write!(d, " ({})", ["x", "y", "z"].get(c).copied().unwrap_or(""));
        }
        (Shape::PerAxis, None) => d.push_str(" (x, y and z)"),
        (Shape::Shapes, Some(c)) => {
            let what = ["d", "theta", "phi"].get(c % 3).copied().unwrap_or("");
            let _ = write!(d, " (shape {}, {what})", c / 3 + 1);
        }
        _ => {}
    }
    d
}

/// The parameters model `kind` exposes, in row order, with their bindings.
fn exposed_params(kind: Kind, fleet: &Fleet, table: &mut Table) -> Vec<usize> {
    let cfg = &fleet.config;
    let mut vrs = Vec::new();
    for &id in ParamId::ALL {
        let row = id.row();
        let _ = cfg.for_each_place(id, |at| {
            if !cfg.uses(at) || !exposes(kind, at) {
                return Ok::<(), ()>(());
            }
            let n = cfg.len(id);
            let comps: Vec<Option<usize>> = if fleet.is_broadcast(id) || row.shape == Shape::Scalar
            {
                vec![None]
            } else {
                (0..n).map(Some).collect()
            };
            for index in comps {
                let at = At { index, ..at };
                let variability = match (kind, row.tunable) {
                    (Kind::Plant, _) | (_, false) => Variability::Fixed,
                    _ => Variability::Tunable,
                };
                let mut v = Var::real(
                    param_name(at),
                    Causality::Parameter,
                    variability,
                    Some(param_value(cfg, at)),
                    Some(row.unit.of(index.unwrap_or(0))),
                    param_desc(at),
                );
                (v.min, v.max) = bounds(row.rule().range_of(index.unwrap_or(0)));
                vrs.push(table.push(v, Bind::Param(at)));
            }
            Ok(())
        });
    }
    vrs
}

/// FMI `min`/`max` of a range (FMI bounds are inclusive: an open bound is given as
/// its limit, and the FMU still refuses the limit itself).
fn bounds(r: &comanip_core::schema::Range) -> (Option<f64>, Option<f64>) {
    use comanip_core::schema::Bound;
    let b = |x: Bound| match x {
        Bound::None => None,
        Bound::Closed(v) | Bound::Open(v) => Some(v),
    };
    (b(r.min), b(r.max))
}

/// The value of a parameter component (component 0 for a broadcast row).
pub fn param_value(cfg: &FleetConfig<f64>, at: At) -> f64 {
    match cfg.field(at) {
        Some(FieldRef::Reals(v)) => v.get(at.index.unwrap_or(0)).copied().unwrap_or(0.0),
        Some(FieldRef::Choice(i)) => i as f64,
        None => 0.0,
    }
}

/// The end-effector positions of the fleet's initial state, m.
pub fn initial_ee(cfg: &FleetConfig<f64>) -> comanip_core::formation::Points<f64> {
    let states: Vec<_> = cfg
        .robots()
        .iter()
        .map(comanip_core::RobotState::initial)
        .collect();
    let mut kin = [None; comanip_core::MAX_EE];
    comanip_core::robot::fleet_kinematics(cfg, &states, &mut kin);
    let mut h = [[0.0; 3]; comanip_core::MAX_EE];
    for (p, k) in h.iter_mut().zip(kin) {
        if let Some(k) = k {
            *p = k.h;
        }
    }
    h
}

/// Start value of an input signal: the fleet's initial pose and joints (and the
/// end-effector positions they give), the external reference's start (P = 0 and
/// the fleet's shapes), 0 otherwise.
fn input_start(cfg: &FleetConfig<f64>, s: &SignalAt) -> f64 {
    use comanip_core::signals::SignalId as S;
    let r = cfg.robots.get(s.robot);
    match s.signal.id {
        S::X | S::Y | S::Psi => {
            let c = [S::X, S::Y, S::Psi]
                .iter()
                .position(|x| *x == s.signal.id)
                .unwrap_or(0);
            r.map_or(0.0, |r| r.pose0[c])
        }
        S::Q => r
            .and_then(|r| r.arms.get(s.arm))
            .and_then(|a| a.q0.get(s.index))
            .copied()
            .unwrap_or(0.0),
        S::HX | S::HY | S::HZ => {
            let c = [S::HX, S::HY, S::HZ]
                .iter()
                .position(|x| *x == s.signal.id)
                .unwrap_or(0);
            initial_ee(cfg).get(s.ee).map_or(0.0, |h| h[c])
        }
        S::RefZetaD if s.index >= 3 => cfg
            .formation
            .shape
            .as_flattened()
            .get(s.index - 3)
            .copied()
            .unwrap_or(0.0),
        _ => 0.0,
    }
}

/// Builds the variable table of model `kind` for a fleet.
pub fn build(kind: Kind, fleet: &Fleet) -> Table {
    let cfg = &fleet.config;
    let mut signals = Vec::new();
    expand_signals(cfg, |s| {
        if role(kind, cfg, &s) != Role::None {
            signals.push(s);
        }
    });
    let mut t = Table {
        vars: Vec::new(),
        binds: Vec::new(),
    };
    if matches!(kind, Kind::Network) {
        network_table(&signals, &mut t);
        return t;
    }
    let is = |s: &&SignalAt, r: Role| role(kind, cfg, s) == r;
    // The plant lists its parameters (initial state, geometry, sub-steps) first, the
    // other models after their inputs.
    let mut params = Vec::new();
    if matches!(kind, Kind::Plant) {
        params = exposed_params(kind, fleet, &mut t);
        let mut sub = Var::real(
            "substeps".into(),
            Causality::Parameter,
            Variability::Fixed,
            Some(1.0),
            None,
            "RK4 sub-steps per communication step (>= 1)".into(),
        );
        sub.ty = Ty::Integer;
        t.push(sub, Bind::Substeps);
    }
    let mut inputs = Vec::new();
    for s in signals.iter().filter(|s| is(s, Role::Input)) {
        let v = signal_var(Causality::Input, s, Some(input_start(cfg, s)));
        inputs.push(t.push(v, Bind::Signal(*s)));
    }
    if !matches!(kind, Kind::Plant) {
        params = exposed_params(kind, fleet, &mut t);
    }
    for s in signals.iter().filter(|s| is(s, Role::Output)) {
        let mut v = signal_var(Causality::Output, s, None);
        (v.deps, v.init_deps) = dependencies(kind, cfg, s, &t, &inputs, &params);
        t.push(v, Bind::Signal(*s));
    }
    t
}

/// The network's table (DESIGN §12.4): `sent.<name>` inputs of every relayed signal,
/// the delay, loss and seed parameters, the relayed outputs `<name>` and the
/// message counts.
fn network_table(signals: &[SignalAt], t: &mut Table) {
    let inputs: Vec<usize> = signals
        .iter()
        .map(|s| {
            let mut v = signal_var(Causality::Input, s, Some(0.0));
            v.name = format!("sent.{}", v.name);
            t.push(v, Bind::Sent(*s))
        })
        .collect();
    let param = |name: &str, start, unit, desc: &str, var: NetVar| {
        let mut v = Var::real(
            format!("network.{name}"),
            Causality::Parameter,
            Variability::Fixed,
            Some(start),
            unit,
            desc.into(),
        );
        v.min = Some(0.0);
        (v, Bind::Net(var))
    };
    let (mut loss, loss_b) = param(
        "loss",
        0.0,
        Some("1"),
        "probability that a message is lost (0..1; drawn per message from the seed)",
        NetVar::Loss,
    );
    loss.max = Some(1.0);
    let (mut seed, seed_b) = param("seed", 1.0, None, "seed of the loss draws", NetVar::Seed);
    (seed.ty, seed.min) = (Ty::Integer, None);
    let mut params = vec![t.push(
        param(
            "delay",
            0.0,
            Some("s"),
            "delay of every message, s (delivered at its time stamp + delay)",
            NetVar::Delay,
        )
        .0,
        Bind::Net(NetVar::Delay),
    )];
    params.push(t.push(loss, loss_b));
    params.push(t.push(seed, seed_b));
    let with_params: Vec<usize> = inputs.iter().chain(&params).copied().collect();
    for s in signals {
        let mut v = signal_var(Causality::Output, s, None);
        (v.deps, v.init_deps) = (inputs.clone(), with_params.clone());
        t.push(v, Bind::Signal(*s));
    }
    for (name, var, desc) in [
        ("sent", NetVar::Sent, "messages sent so far"),
        ("lost", NetVar::Lost, "messages lost so far"),
    ] {
        let mut v = Var::real(
            format!("network.{name}"),
            Causality::Output,
            Variability::Discrete,
            None,
            None,
            desc.into(),
        );
        v.ty = Ty::Integer;
        (v.deps, v.init_deps) = (inputs.clone(), with_params.clone());
        t.push(v, Bind::Net(var));
    }
}

/// ModelStructure dependencies (value references) of output `s`: at communication
/// points and during initialisation.
fn dependencies(
    kind: Kind,
    cfg: &FleetConfig<f64>,
    s: &SignalAt,
    t: &Table,
    inputs: &[usize],
    params: &[usize],
) -> (Vec<usize>, Vec<usize>) {
    let with_params = |d: Vec<usize>| {
        let mut v = d.clone();
        v.extend_from_slice(params);
        (d, v)
    };
    if matches!(kind, Kind::Plant) {
        // Functions of the state only; initially of the parameters that set it.
        return (Vec::new(), plant_init_deps(cfg, s, t));
    }
    let of = |pred: &dyn Fn(&SignalAt) -> bool| -> Vec<usize> {
        inputs
            .iter()
            .copied()
            .filter(|&vr| matches!(t.binds.get(vr), Some(Bind::Signal(x)) if pred(x)))
            .collect()
    };
    // Measured inputs: robot states, and the end-effector positions robots report.
    let is_state = |x: &SignalAt| {
        use comanip_core::signals::SignalId as S;
        matches!(
            x.signal.id,
            S::X | S::Y | S::Psi | S::Q | S::HX | S::HY | S::HZ
        )
    };
    match s.signal.deps {
        Deps::Inputs => with_params(inputs.to_vec()),
        Deps::States => {
            let d = of(&is_state);
            (d.clone(), d)
        }
        Deps::Arm => {
            let d = of(&|x: &SignalAt| {
                is_state(x)
                    && x.robot == robot_of_ee(cfg, s.ee)
                    && (x.signal.scope != Scope::Joint || x.ee == s.ee)
            });
            (d.clone(), d)
        }
        Deps::Reference => with_params(of(&|x: &SignalAt| x.signal.scope == Scope::Zeta)),
        Deps::None => (Vec::new(), Vec::new()),
    }
}

/// The robot carrying end-effector `e`.
pub fn robot_of_ee(cfg: &FleetConfig<f64>, e: usize) -> usize {
    let mut first = 0;
    for (i, r) in cfg.robots().iter().enumerate() {
        if e < first + r.n_arms {
            return i;
        }
        first += r.n_arms;
    }
    0
}

/// The plant parameters an output's initial value depends on: a state's initial
/// value; for an end-effector its robot's pose, height and arm parameters.
fn plant_init_deps(cfg: &FleetConfig<f64>, s: &SignalAt, t: &Table) -> Vec<usize> {
    use comanip_core::signals::SignalId as S;
    let robot = match s.signal.scope {
        Scope::Ee => robot_of_ee(cfg, s.ee),
        _ => s.robot,
    };
    let first_ee: usize = cfg.robots().iter().take(robot).map(|r| r.n_arms).sum();
    let arm = s.ee.saturating_sub(first_ee);
    t.binds
        .iter()
        .enumerate()
        .filter(|(_, b)| match b {
            Bind::Param(at) if at.robot == Some(robot) => match s.signal.id {
                S::X | S::Y | S::Psi => {
                    let c = [S::X, S::Y, S::Psi].iter().position(|x| *x == s.signal.id);
                    at.param == ParamId::Pose0 && at.index == c
                }
                S::Q => {
                    at.param == ParamId::Q0 && at.arm == Some(s.arm) && at.index == Some(s.index)
                }
                _ => match at.param.row().section {
                    comanip_core::schema::Section::Arm => at.arm == Some(arm),
                    _ => true,
                },
            },
            _ => false,
        })
        .map(|(vr, _)| vr)
        .collect()
}

/// Writes a parameter component (every component for a broadcast row, `at.index ==
/// None`); a choice slot is left unchanged.
pub fn write_param(cfg: &mut FleetConfig<f64>, at: At, v: f64) {
    if let Some(comanip_core::fields::FieldMut::Reals(d)) = cfg.field_mut(at) {
        match at.index {
            Some(c) => {
                if let Some(x) = d.get_mut(c) {
                    *x = v;
                }
            }
            None => d.fill(v),
        }
    }
}
