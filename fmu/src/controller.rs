//! The controller model (DESIGN §7): measured states in, commands and formation
//! signals out (direct feedthrough, computed lazily at `fmi2GetReal`), gains and
//! trajectory parameters tunable.

use crate::error::ModelError;
use crate::model::{pack, unpack, Causality as C, Model, Var, Variability as V};
use comanip_core::{
    Controller, FleetConfig, Output, Platform, Reference, RobotState, Trajectory, JOINTS,
};
use comanip_fleet::Fleet;

/// What a variable of the controller is bound to (0-based indices).
#[derive(Clone, Copy, Debug, PartialEq)]
enum B {
    Pose(usize, usize),
    Q(usize, usize, usize),
    RefZd(usize),
    RefZdd(usize),
    K1(Option<usize>),
    K2(Option<usize>),
    K3(Option<usize>),
    K4(Option<usize>),
    Radius,
    Period,
    Center(usize),
    Velocity(usize),
    U(usize),
    Omega(usize),
    ULat(usize),
    Delta(usize),
    Dq(usize, usize, usize),
    Ee(usize, usize),
    Zeta(usize),
    ZetaD(usize),
    Err(usize),
    Lyap,
}

/// Unit of formation component `m` (0-based): P in m, then (d m, θ rad, φ rad).
pub(crate) fn zeta_unit(m: usize) -> &'static str {
    if m < 3 || (m - 3) % 3 == 0 {
        "m"
    } else {
        "rad"
    }
}

pub(crate) fn zeta_what(m: usize) -> String {
    if m < 3 {
        format!("point of interest P, {}", ["x", "y", "z"][m])
    } else {
        let k = (m - 3) / 3 + 1;
        format!("shape {k}, {}", ["d", "theta", "phi"][(m - 3) % 3])
    }
}

const XYZ: [&str; 3] = ["x", "y", "z"];

/// The controller FMU's model.
pub struct ControllerModel {
    table: Vec<Var>,
    binds: Vec<B>,
    initial_cfg: FleetConfig<f64>,
    ctl: Controller<f64>,
    states: Vec<RobotState<f64>>,
    reference: Reference<f64>,
    initial_reference: Reference<f64>,
    out: Output<f64>,
    /// `Some((t, result))` while `out` is valid for the current inputs at time `t`.
    cache: Option<(f64, Result<(), ModelError>)>,
}

fn push(table: &mut Vec<Var>, binds: &mut Vec<B>, v: Var, b: B) -> usize {
    table.push(v);
    binds.push(b);
    table.len() - 1
}

impl ControllerModel {
    /// Builds the table and the controller from a loaded fleet.
    pub fn new(fleet: &Fleet) -> Result<Self, ModelError> {
        let cfg = fleet.config;
        let ctl = Controller::new(cfg).map_err(ModelError::InvalidFleet)?;
        let (mut t, mut b) = (Vec::new(), Vec::new());
        let mut robot_inputs: Vec<Vec<usize>> = Vec::new();
        let mut arm_inputs: Vec<Vec<usize>> = Vec::new(); // per end-effector: pose + its q
        for (i, r) in cfg.robots().iter().enumerate() {
            let n = i + 1;
            let rn = fleet.robot_names.get(i).cloned().unwrap_or_default();
            let mut ri = Vec::new();
            for (c, (nm, unit)) in [("x", "m"), ("y", "m"), ("psi", "rad")].iter().enumerate() {
                let d = format!("measured platform {nm} of robot {n} ({rn})");
                let v = Var::real(
                    format!("robot[{n}].{nm}"),
                    C::Input,
                    V::Continuous,
                    Some(r.pose0[c]),
                    Some(unit),
                    d,
                );
                ri.push(push(&mut t, &mut b, v, B::Pose(i, c)));
            }
            for (j, a) in r.arms().iter().enumerate() {
                let mut ai = ri.clone();
                for k in 0..JOINTS {
                    let v = Var::real(
                        format!("robot[{n}].arm[{}].q[{}]", j + 1, k + 1),
                        C::Input,
                        V::Continuous,
                        Some(a.q0[k]),
                        Some("rad"),
                        format!("measured joint q{} of arm {} of robot {n}", k + 1, j + 1),
                    );
                    let vr = push(&mut t, &mut b, v, B::Q(i, j, k));
                    ai.push(vr);
                }
                arm_inputs.push(ai);
            }
            robot_inputs.push(ri);
        }
        let nz = cfg.n_zeta();
        let external = matches!(cfg.trajectory, Trajectory::External);
        let mut initial_reference = Reference::zero();
        if external {
            // Start: P = 0 and the fleet's shapes (θ as given), zero rates.
            for (k, s) in cfg.formation.shape.iter().take(cfg.n_ee() - 1).enumerate() {
                initial_reference.zeta_d[3 + 3 * k..6 + 3 * k].copy_from_slice(s);
            }
            for m in 0..nz {
                let v = Var::real(
                    format!("ref.zeta_d[{}]", m + 1),
                    C::Input,
                    V::Continuous,
                    Some(initial_reference.zeta_d[m]),
                    Some(zeta_unit(m)),
                    format!("external desired formation: {}", zeta_what(m)),
                );
                push(&mut t, &mut b, v, B::RefZd(m));
            }
            for m in 0..nz {
                let unit = if zeta_unit(m) == "m" { "m/s" } else { "rad/s" };
                let v = Var::real(
                    format!("ref.zeta_d_dot[{}]", m + 1),
                    C::Input,
                    V::Continuous,
                    Some(0.0),
                    Some(unit),
                    format!("external desired formation rate: {}", zeta_what(m)),
                );
                push(&mut t, &mut b, v, B::RefZdd(m));
            }
        }
        let all_inputs: Vec<usize> = (0..t.len()).collect();
        let ref_inputs: Vec<usize> = (0..t.len())
            .filter(|&i| matches!(b[i], B::RefZd(_) | B::RefZdd(_)))
            .collect();
        // Tunable parameters.
        let p0 = t.len();
        let g = cfg.gains;
        let par = |name: String, start: f64, unit: Option<&'static str>, d: String| {
            Var::real(name, C::Parameter, V::Tunable, Some(start), unit, d)
        };
        for (gi, (list, what)) in [
            (
                fleet.gains_are_lists[0],
                "K1: cap of the corrective formation velocity",
            ),
            (
                fleet.gains_are_lists[1],
                "K2: slope of the formation correction",
            ),
        ]
        .iter()
        .enumerate()
        {
            let arr = if gi == 0 { &g.k1 } else { &g.k2 };
            let name = format!("gains.k{}", gi + 1);
            let unit_of = |m: usize| -> &'static str {
                match (gi, zeta_unit(m)) {
                    (0, "m") => "m/s",
                    (0, _) => "rad/s",
                    (_, "m") => "1/m",
                    _ => "1/rad",
                }
            };
            if *list {
                for m in 0..nz {
                    let v = par(
                        format!("{name}[{}]", m + 1),
                        arr[m],
                        Some(unit_of(m)),
                        format!("{what} ({})", zeta_what(m)),
                    );
                    let bb = if gi == 0 {
                        B::K1(Some(m))
                    } else {
                        B::K2(Some(m))
                    };
                    push(&mut t, &mut b, v, bb);
                }
            } else {
                let v = par(name, arr[0], None, format!("{what} (every ζ component)"));
                let bb = if gi == 0 { B::K1(None) } else { B::K2(None) };
                push(&mut t, &mut b, v, bb);
            }
        }
        for (gi, (list, what, unit)) in [
            (
                fleet.ee_gains_are_lists[0],
                "k3: end-effector correction cap",
                "m/s",
            ),
            (
                fleet.ee_gains_are_lists[1],
                "k4: end-effector correction slope",
                "1/m",
            ),
        ]
        .iter()
        .enumerate()
        {
            let arr = if gi == 0 { &g.k3 } else { &g.k4 };
            let name = format!("gains.k{}", gi + 3);
            if *list {
                for (c, ax) in XYZ.iter().enumerate() {
                    let v = par(
                        format!("{name}[{}]", c + 1),
                        arr[c],
                        Some(unit),
                        format!("{what} along {ax}"),
                    );
                    let bb = if gi == 0 {
                        B::K3(Some(c))
                    } else {
                        B::K4(Some(c))
                    };
                    push(&mut t, &mut b, v, bb);
                }
            } else {
                let v = par(name, arr[0], Some(unit), format!("{what} (x, y, z)"));
                let bb = if gi == 0 { B::K3(None) } else { B::K4(None) };
                push(&mut t, &mut b, v, bb);
            }
        }
        let (center, velocity, rp) = (
            cfg.trajectory.center(),
            cfg.trajectory.velocity(),
            cfg.trajectory.radius_period(),
        );
        if let Some(c) = center {
            for (k, ax) in XYZ.iter().enumerate() {
                let v = par(
                    format!("trajectory.center[{}]", k + 1),
                    c[k],
                    Some("m"),
                    format!("trajectory center, {ax}"),
                );
                push(&mut t, &mut b, v, B::Center(k));
            }
        }
        if let Some(vel) = velocity {
            for (k, ax) in XYZ.iter().enumerate() {
                let v = par(
                    format!("trajectory.velocity[{}]", k + 1),
                    vel[k],
                    Some("m/s"),
                    format!("line velocity, {ax}"),
                );
                push(&mut t, &mut b, v, B::Velocity(k));
            }
        }
        if let Some((r, p)) = rp {
            let v = par(
                "trajectory.radius".into(),
                r,
                Some("m"),
                "trajectory radius R".into(),
            );
            push(&mut t, &mut b, v, B::Radius);
            let v = par(
                "trajectory.period".into(),
                p,
                Some("s"),
                "seconds per lap".into(),
            );
            push(&mut t, &mut b, v, B::Period);
        }
        let params: Vec<usize> = (p0..t.len()).collect();
        let with_params = |d: &[usize]| {
            let mut v = d.to_vec();
            v.extend_from_slice(&params);
            v
        };
        // Outputs.
        let out = |t: &mut Vec<Var>,
                   b: &mut Vec<B>,
                   name: String,
                   unit: Option<&'static str>,
                   d: String,
                   deps: Vec<usize>,
                   init: Vec<usize>,
                   bb: B| {
            let mut v = Var::real(name, C::Output, V::Continuous, None, unit, d);
            v.deps = deps;
            v.init_deps = init;
            push(t, b, v, bb);
        };
        for (i, r) in cfg.robots().iter().enumerate() {
            let n = i + 1;
            let (dep, idep) = (all_inputs.clone(), with_params(&all_inputs));
            out(
                &mut t,
                &mut b,
                format!("robot[{n}].u"),
                Some("m/s"),
                format!("forward speed command of robot {n}"),
                dep.clone(),
                idep.clone(),
                B::U(i),
            );
            out(
                &mut t,
                &mut b,
                format!("robot[{n}].omega"),
                Some("rad/s"),
                format!("yaw-rate command of robot {n} (after any steering clamp)"),
                dep.clone(),
                idep.clone(),
                B::Omega(i),
            );
            if r.platform == Platform::Omnidirectional {
                out(
                    &mut t,
                    &mut b,
                    format!("robot[{n}].u_lat"),
                    Some("m/s"),
                    format!("lateral speed command of robot {n}"),
                    dep.clone(),
                    idep.clone(),
                    B::ULat(i),
                );
            }
            if r.platform == Platform::CarLike {
                out(
                    &mut t,
                    &mut b,
                    format!("robot[{n}].delta"),
                    Some("rad"),
                    format!("steering angle command of robot {n}"),
                    dep.clone(),
                    idep.clone(),
                    B::Delta(i),
                );
            }
            for j in 0..r.n_arms {
                for k in 0..JOINTS {
                    out(
                        &mut t,
                        &mut b,
                        format!("robot[{n}].arm[{}].dq[{}]", j + 1, k + 1),
                        Some("rad/s"),
                        format!(
                            "joint-rate command q{}' of arm {} of robot {n}",
                            k + 1,
                            j + 1
                        ),
                        dep.clone(),
                        idep.clone(),
                        B::Dq(i, j, k),
                    );
                }
            }
        }
        let _ = robot_inputs;
        for (e, ai) in arm_inputs.iter().enumerate() {
            for (c, ax) in XYZ.iter().enumerate() {
                out(
                    &mut t,
                    &mut b,
                    format!("ee[{}].{ax}", e + 1),
                    Some("m"),
                    format!(
                        "end-effector {} position {ax} (forward kinematics of the inputs)",
                        e + 1
                    ),
                    ai.clone(),
                    ai.clone(),
                    B::Ee(e, c),
                );
            }
        }
        for m in 0..nz {
            out(
                &mut t,
                &mut b,
                format!("formation.zeta[{}]", m + 1),
                Some(zeta_unit(m)),
                format!("measured formation: {}", zeta_what(m)),
                all_inputs.clone(),
                all_inputs.clone(),
                B::Zeta(m),
            );
        }
        for m in 0..nz {
            out(
                &mut t,
                &mut b,
                format!("formation.zeta_d[{}]", m + 1),
                Some(zeta_unit(m)),
                format!("desired formation: {}", zeta_what(m)),
                ref_inputs.clone(),
                with_params(&ref_inputs),
                B::ZetaD(m),
            );
        }
        for m in 0..nz {
            out(
                &mut t,
                &mut b,
                format!("formation.error[{}]", m + 1),
                Some(zeta_unit(m)),
                format!(
                    "formation error zeta_d - zeta (angles wrapped): {}",
                    zeta_what(m)
                ),
                all_inputs.clone(),
                with_params(&all_inputs),
                B::Err(m),
            );
        }
        out(
            &mut t,
            &mut b,
            "formation.V".into(),
            None,
            "Lyapunov function V = 1/2 |zeta_d - zeta|^2".into(),
            all_inputs.clone(),
            with_params(&all_inputs),
            B::Lyap,
        );
        let states = cfg.robots().iter().map(RobotState::initial).collect();
        Ok(ControllerModel {
            table: t,
            binds: b,
            initial_cfg: cfg,
            ctl,
            states,
            reference: initial_reference,
            initial_reference,
            out: Output::zero(),
            cache: None,
        })
    }

    fn compute(&mut self, t: f64) -> Result<(), ModelError> {
        if let Some((ct, r)) = self.cache {
            if ct == t {
                // Hot path (every output of a communication point): a copy.
                return r;
            }
        }
        let reference = match self.ctl.config().trajectory {
            Trajectory::External => Some(&self.reference),
            _ => None,
        };
        let r = self
            .ctl
            .step(t, &self.states, reference, &mut self.out)
            .map(|_| ())
            .map_err(|error| ModelError::Controller { t, error });
        self.cache = Some((t, r));
        r
    }

    /// Value of an input or parameter (no computation).
    fn stored(&self, b: B) -> Option<f64> {
        let cfg = self.ctl.config();
        let g = &cfg.gains;
        Some(match b {
            B::Pose(i, c) => self.states[i].pose[c],
            B::Q(i, j, k) => self.states[i].q[j][k],
            B::RefZd(m) => self.reference.zeta_d[m],
            B::RefZdd(m) => self.reference.zeta_d_dot[m],
            B::K1(m) => g.k1[m.unwrap_or(0)],
            B::K2(m) => g.k2[m.unwrap_or(0)],
            B::K3(c) => g.k3[c.unwrap_or(0)],
            B::K4(c) => g.k4[c.unwrap_or(0)],
            B::Center(k) => cfg.trajectory.center()?[k],
            B::Velocity(k) => cfg.trajectory.velocity()?[k],
            B::Radius => cfg.trajectory.radius_period()?.0,
            B::Period => cfg.trajectory.radius_period()?.1,
            _ => return None,
        })
    }

    fn store(&mut self, b: B, v: f64) -> Result<(), ModelError> {
        self.cache = None;
        match b {
            B::Pose(i, c) => self.states[i].pose[c] = v,
            B::Q(i, j, k) => self.states[i].q[j][k] = v,
            B::RefZd(m) => self.reference.zeta_d[m] = v,
            B::RefZdd(m) => self.reference.zeta_d_dot[m] = v,
            _ => {
                let nz = self.initial_cfg.n_zeta();
                let mut cfg = *self.ctl.config();
                let g = &mut cfg.gains;
                match b {
                    B::K1(Some(m)) => g.k1[m] = v,
                    B::K1(None) => g.k1[..nz].fill(v),
                    B::K2(Some(m)) => g.k2[m] = v,
                    B::K2(None) => g.k2[..nz].fill(v),
                    B::K3(Some(c)) => g.k3[c] = v,
                    B::K3(None) => g.k3 = [v; 3],
                    B::K4(Some(c)) => g.k4[c] = v,
                    B::K4(None) => g.k4 = [v; 3],
                    _ => {
                        let tr = &mut cfg.trajectory;
                        let slot = match b {
                            B::Center(k) => tr.center_mut().map(|c| &mut c[k]),
                            B::Velocity(k) => tr.velocity_mut().map(|c| &mut c[k]),
                            B::Radius => tr.radius_period_mut().map(|(r, _)| r),
                            B::Period => tr.radius_period_mut().map(|(_, p)| p),
                            _ => None,
                        };
                        *slot.ok_or(ModelError::NotTrajectoryParameter)? = v;
                    }
                }
                self.ctl
                    .retune(&cfg)
                    .map_err(|error| ModelError::Refused { value: v, error })?;
            }
        }
        Ok(())
    }

    fn stored_vrs(&self) -> impl Iterator<Item = usize> + '_ {
        self.table
            .iter()
            .enumerate()
            .filter(|(_, v)| v.causality != C::Output)
            .map(|(i, _)| i)
    }
}

impl Model for ControllerModel {
    fn table(&self) -> &[Var] {
        &self.table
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
        for (&vr, o) in vrs.iter().zip(out.iter_mut()) {
            let b = self.binds[vr as usize];
            if let Some(v) = self.stored(b) {
                *o = v;
                continue;
            }
            let ok = step.get_or_insert_with(|| self.compute(t)).is_ok();
            let c = |i: usize| &self.out.commands[i];
            // After a failed step only the (zero) commands are meaningful.
            *o = match b {
                B::U(i) => c(i).u,
                B::Omega(i) => c(i).omega,
                B::ULat(i) => c(i).u_lat,
                B::Delta(i) => c(i).delta,
                B::Dq(i, j, k) => c(i).dq[j][k],
                _ if !ok => 0.0,
                B::Ee(e, k) => self.out.ee[e][k],
                B::Zeta(m) => self.out.zeta[m],
                B::ZetaD(m) => self.out.zeta_d[m],
                B::Err(m) => self.out.error[m],
                _ => self.out.lyapunov,
            };
        }
        step.unwrap_or(Ok(()))
    }

    fn set_real(&mut self, vr: usize, v: f64) -> Result<(), ModelError> {
        // Inputs (the hot path of every communication point) are stored here;
        // parameters go through `store`, which re-validates the configuration.
        match self.binds[vr] {
            B::Pose(i, c) => self.states[i].pose[c] = v,
            B::Q(i, j, k) => self.states[i].q[j][k] = v,
            b => return self.store(b, v),
        }
        self.cache = None;
        Ok(())
    }

    fn get_integer(&mut self, _vr: usize) -> Result<i32, ModelError> {
        Err(ModelError::NoIntegerVariable)
    }

    fn set_integer(&mut self, _vr: usize, _v: i32) -> Result<(), ModelError> {
        Err(ModelError::NoIntegerVariable)
    }

    fn exit_initialization(&mut self, _t: f64) -> Result<(), ModelError> {
        self.cache = None;
        Ok(())
    }

    fn do_step(&mut self, _t: f64, _h: f64) -> Result<(), ModelError> {
        // Stateless between steps: the outputs at the next point are computed
        // from the inputs set there.
        self.cache = None;
        Ok(())
    }

    fn reset(&mut self) {
        // The initial configuration was valid when the instance was created.
        if let Ok(c) = Controller::new(self.initial_cfg) {
            self.ctl = c;
        }
        self.states = self
            .initial_cfg
            .robots()
            .iter()
            .map(RobotState::initial)
            .collect();
        self.reference = self.initial_reference;
        self.cache = None;
    }

    fn save(&self) -> Vec<u8> {
        let vals: Vec<f64> = self
            .stored_vrs()
            .map(|vr| self.stored(self.binds[vr]).unwrap_or(0.0))
            .collect();
        pack(&vals)
    }

    fn restore(&mut self, bytes: &[u8]) -> Result<(), ModelError> {
        let vrs: Vec<usize> = self.stored_vrs().collect();
        let vals = unpack(bytes, vrs.len()).ok_or(ModelError::StateSize)?;
        let backup = (self.ctl, self.states.clone(), self.reference);
        for (vr, v) in vrs.into_iter().zip(vals) {
            if let Err(e) = self.store(self.binds[vr], v) {
                (self.ctl, self.states, self.reference) = backup;
                return Err(e);
            }
        }
        self.cache = None;
        Ok(())
    }
}
