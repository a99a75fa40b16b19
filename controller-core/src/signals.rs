//! The signal table (DESIGN §7): every measured state, command and output, with its
//! FMU name pattern, its role in the controller and plant FMUs, unit, dependencies
//! and description. [`expand_signals`] turns the rows into the concrete variables of
//! a fleet (`robot[2].arm[1].q[3]`) in the order the FMUs and CSV files list them.

use crate::config::{FleetConfig, ParamId, JOINTS};
use crate::kinds::{Platform, TrajectoryKind};
use crate::scalar::Real;
use crate::schema::{Unit, When};
use core::fmt;

/// How many instances a signal has and how its name is indexed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scope {
    /// One instance.
    Fleet,
    /// One per robot: `{i}`.
    Robot,
    /// One per joint of every arm: `{i}`, `{j}`, `{k}`.
    Joint,
    /// One per end-effector: `{e}`.
    Ee,
    /// One per ζ component: `{m}`.
    Zeta,
}

/// A signal's role in one model.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// Not part of the model.
    None,
    /// An input.
    Input,
    /// An output.
    Output,
    /// Relayed (the network FMU): an input `sent.<name>` and an output `<name>`.
    Relay,
}

/// What an output depends on (FMI ModelStructure).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Deps {
    /// No input (a function of time and of the model's own count), or not an output.
    None,
    /// Every input of the controller (direct feedthrough).
    Inputs,
    /// The measured states only (not the external reference, not the parameters).
    States,
    /// The pose of its robot and the joints of its arm.
    Arm,
    /// The external reference inputs only (none for a planned trajectory).
    Reference,
}

/// Base type of a signal.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// A real number.
    Real,
    /// An integer (bit flags).
    Integer,
}

/// Every signal, one row of [`SIGNALS`] each.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SignalId {
    /// Platform x.
    X,
    /// Platform y.
    Y,
    /// Platform heading ψ.
    Psi,
    /// Joint angle.
    Q,
    /// External desired formation.
    RefZetaD,
    /// External desired formation rate.
    RefZetaDDot,
    /// Forward speed command.
    U,
    /// Yaw-rate command.
    Omega,
    /// Lateral speed command (omnidirectional).
    ULat,
    /// Steering angle command (car-like).
    Delta,
    /// Joint-rate command.
    Dq,
    /// Status flags of one robot's command.
    RobotStatus,
    /// End-effector x.
    EeX,
    /// End-effector y.
    EeY,
    /// End-effector z.
    EeZ,
    /// Measured formation ζ.
    Zeta,
    /// Desired formation ζ_d.
    ZetaD,
    /// Formation error ζ̃.
    Error,
    /// Lyapunov function V.
    V,
    /// Status flags of the step.
    Status,
    /// Sequence number of a robot's formation reference (decentralized).
    RefSeq,
    /// Time a robot's formation reference holds for.
    RefT,
    /// Age of the reference a robot controller used.
    RefAge,
    /// End-effector x as its robot reports it.
    HX,
    /// End-effector y as its robot reports it.
    HY,
    /// End-effector z as its robot reports it.
    HZ,
    /// Desired end-effector x of the formation reference.
    HdX,
    /// Desired end-effector y of the formation reference.
    HdY,
    /// Desired end-effector z of the formation reference.
    HdZ,
    /// Reference end-effector velocity x.
    HdotX,
    /// Reference end-effector velocity y.
    HdotY,
    /// Reference end-effector velocity z.
    HdotZ,
}

/// One signal: one row of the signal table.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Signal {
    /// Its id.
    pub id: SignalId,
    /// Name pattern with `{i}`, `{j}`, `{k}`, `{e}`, `{m}` (1-based indices).
    pub name: &'static str,
    /// Instances.
    pub scope: Scope,
    /// When it exists (a platform, or the `external` trajectory).
    pub when: When,
    /// Role in the controller FMU.
    pub controller: Role,
    /// Role in the plant FMU.
    pub plant: Role,
    /// Role in the coordinator FMU (DESIGN §12.3).
    pub coordinator: Role,
    /// Role in a robot FMU (instances of that robot only).
    pub robot: Role,
    /// Role in the network FMU.
    pub network: Role,
    /// What a controller output depends on.
    pub deps: Deps,
    /// Plant outputs: the parameter holding the initial value (ModelStructure).
    pub initial: Option<ParamId>,
    /// Unit.
    pub unit: Unit,
    /// Base type.
    pub kind: Kind,
    /// Description pattern (same placeholders as `name`).
    pub desc: &'static str,
}

const SIG: Signal = Signal {
    id: SignalId::X,
    name: "",
    scope: Scope::Robot,
    when: When::Always,
    controller: Role::None,
    plant: Role::None,
    coordinator: Role::None,
    robot: Role::None,
    network: Role::None,
    deps: Deps::None,
    initial: None,
    unit: Unit::One("1"),
    kind: Kind::Real,
    desc: "",
};

/// State signals: controller and robot inputs, plant outputs.
const STATE: Signal = Signal {
    controller: Role::Input,
    plant: Role::Output,
    robot: Role::Input,
    ..SIG
};
/// Command signals: controller and robot outputs (direct feedthrough), plant inputs.
const COMMAND: Signal = Signal {
    controller: Role::Output,
    plant: Role::Input,
    robot: Role::Output,
    deps: Deps::Inputs,
    ..SIG
};
/// End-effector positions: forward kinematics, outputs of controller and plant.
const EE: Signal = Signal {
    scope: Scope::Ee,
    controller: Role::Output,
    plant: Role::Output,
    deps: Deps::Arm,
    unit: Unit::One("m"),
    ..SIG
};
/// A robot's report: its end-effector positions, coordinator inputs.
const REPORT: Signal = Signal {
    scope: Scope::Ee,
    robot: Role::Output,
    coordinator: Role::Input,
    deps: Deps::Arm,
    unit: Unit::One("m"),
    ..SIG
};
/// A formation reference (DESIGN §12): coordinator outputs, robot inputs, relayed
/// by the network.
const REFERENCE: Signal = Signal {
    coordinator: Role::Output,
    robot: Role::Input,
    network: Role::Relay,
    ..SIG
};
/// Formation outputs of the controller and the coordinator.
const FORMATION: Signal = Signal {
    scope: Scope::Zeta,
    controller: Role::Output,
    coordinator: Role::Output,
    deps: Deps::Inputs,
    unit: Unit::Zeta {
        length: "m",
        angle: "rad",
    },
    ..SIG
};
const EXTERNAL: When = When::Trajectory(&[TrajectoryKind::External]);

/// The signal table (DESIGN §7), in the order of FMU variables and CSV columns.
pub const SIGNALS: &[Signal] = &[
    Signal { id: SignalId::X, name: "robot[{i}].x", unit: Unit::One("m"), initial: Some(ParamId::Pose0), desc: "platform position x of robot {i}", ..STATE },
    Signal { id: SignalId::Y, name: "robot[{i}].y", unit: Unit::One("m"), initial: Some(ParamId::Pose0), desc: "platform position y of robot {i}", ..STATE },
    Signal { id: SignalId::Psi, name: "robot[{i}].psi", unit: Unit::One("rad"), initial: Some(ParamId::Pose0), desc: "platform heading psi of robot {i} (counter-clockwise from X)", ..STATE },
    Signal { id: SignalId::Q, name: "robot[{i}].arm[{j}].q[{k}]", scope: Scope::Joint, unit: Unit::One("rad"), initial: Some(ParamId::Q0), desc: "joint q{k} of arm {j} of robot {i}", ..STATE },
    Signal { id: SignalId::RefZetaD, name: "ref.zeta_d[{m}]", scope: Scope::Zeta, when: EXTERNAL, controller: Role::Input, coordinator: Role::Input, unit: Unit::Zeta { length: "m", angle: "rad" }, desc: "external desired formation: {zeta}", ..SIG },
    Signal { id: SignalId::RefZetaDDot, name: "ref.zeta_d_dot[{m}]", scope: Scope::Zeta, when: EXTERNAL, controller: Role::Input, coordinator: Role::Input, unit: Unit::Zeta { length: "m/s", angle: "rad/s" }, desc: "external desired formation rate: {zeta}", ..SIG },
    Signal { id: SignalId::U, name: "robot[{i}].u", unit: Unit::One("m/s"), desc: "forward speed command of robot {i} (along its heading)", ..COMMAND },
    Signal { id: SignalId::Omega, name: "robot[{i}].omega", unit: Unit::One("rad/s"), desc: "yaw-rate command of robot {i} (counter-clockwise; car-like: the rate its steering realises, ignored by the plant)", ..COMMAND },
    Signal { id: SignalId::ULat, name: "robot[{i}].u_lat", when: When::Platform(Platform::Omnidirectional), unit: Unit::One("m/s"), desc: "lateral speed command of robot {i} (to its left)", ..COMMAND },
    Signal { id: SignalId::Delta, name: "robot[{i}].delta", when: When::Platform(Platform::CarLike), unit: Unit::One("rad"), desc: "steering angle command of robot {i} (positive turns left)", ..COMMAND },
    Signal { id: SignalId::Dq, name: "robot[{i}].arm[{j}].dq[{k}]", scope: Scope::Joint, unit: Unit::One("rad/s"), desc: "joint-rate command of q{k} of arm {j} of robot {i}", ..COMMAND },
    Signal { id: SignalId::RobotStatus, name: "robot[{i}].status", controller: Role::Output, robot: Role::Output, deps: Deps::Inputs, unit: Unit::One("1"), kind: Kind::Integer, desc: "status flags of robot {i}'s command: 1 damped, 2 steering clamped, 4 velocity-limited, 16 joint held at a range bound, 32 change limited (acceleration), 64 reference stale (robot FMU: stopping)", ..SIG },
    Signal { id: SignalId::RefSeq, name: "robot[{i}].ref.seq", unit: Unit::One("1"), kind: Kind::Integer, desc: "sequence number of robot {i}'s formation reference (increasing; 0: none yet)", ..REFERENCE },
    Signal { id: SignalId::RefT, name: "robot[{i}].ref.t", unit: Unit::One("s"), desc: "time robot {i}'s formation reference holds for", ..REFERENCE },
    Signal { id: SignalId::RefAge, name: "robot[{i}].ref.age", robot: Role::Output, deps: Deps::Inputs, unit: Unit::One("s"), desc: "age of the formation reference robot {i}'s controller used (inf: none yet)", ..SIG },
    Signal { id: SignalId::EeX, name: "ee[{e}].x", desc: "end-effector {e} position x (forward kinematics)", ..EE },
    Signal { id: SignalId::EeY, name: "ee[{e}].y", desc: "end-effector {e} position y (forward kinematics)", ..EE },
    Signal { id: SignalId::EeZ, name: "ee[{e}].z", desc: "end-effector {e} position z (forward kinematics)", ..EE },
    Signal { id: SignalId::HX, name: "ee[{e}].h.x", desc: "end-effector {e} position x as its robot measures and reports it", ..REPORT },
    Signal { id: SignalId::HY, name: "ee[{e}].h.y", desc: "end-effector {e} position y as its robot measures and reports it", ..REPORT },
    Signal { id: SignalId::HZ, name: "ee[{e}].h.z", desc: "end-effector {e} position z as its robot measures and reports it", ..REPORT },
    Signal { id: SignalId::HdX, name: "ee[{e}].h_d.x", scope: Scope::Ee, deps: Deps::Reference, unit: Unit::One("m"), desc: "formation reference: desired end-effector {e} position x", ..REFERENCE },
    Signal { id: SignalId::HdY, name: "ee[{e}].h_d.y", scope: Scope::Ee, deps: Deps::Reference, unit: Unit::One("m"), desc: "formation reference: desired end-effector {e} position y", ..REFERENCE },
    Signal { id: SignalId::HdZ, name: "ee[{e}].h_d.z", scope: Scope::Ee, deps: Deps::Reference, unit: Unit::One("m"), desc: "formation reference: desired end-effector {e} position z", ..REFERENCE },
    Signal { id: SignalId::HdotX, name: "ee[{e}].hdot_ref.x", scope: Scope::Ee, deps: Deps::Inputs, unit: Unit::One("m/s"), desc: "formation reference: end-effector {e} reference velocity x (eq. 7)", ..REFERENCE },
    Signal { id: SignalId::HdotY, name: "ee[{e}].hdot_ref.y", scope: Scope::Ee, deps: Deps::Inputs, unit: Unit::One("m/s"), desc: "formation reference: end-effector {e} reference velocity y (eq. 7)", ..REFERENCE },
    Signal { id: SignalId::HdotZ, name: "ee[{e}].hdot_ref.z", scope: Scope::Ee, deps: Deps::Inputs, unit: Unit::One("m/s"), desc: "formation reference: end-effector {e} reference velocity z (eq. 7)", ..REFERENCE },
    Signal { id: SignalId::Zeta, name: "formation.zeta[{m}]", deps: Deps::States, desc: "measured formation: {zeta}", ..FORMATION },
    Signal { id: SignalId::ZetaD, name: "formation.zeta_d[{m}]", deps: Deps::Reference, desc: "desired formation: {zeta}", ..FORMATION },
    Signal { id: SignalId::Error, name: "formation.error[{m}]", desc: "formation error zeta_d - zeta (angles wrapped): {zeta}", ..FORMATION },
    Signal { id: SignalId::V, name: "formation.V", scope: Scope::Fleet, unit: Unit::One("1"), desc: "Lyapunov function V = 1/2 |zeta_d - zeta|^2 (a sum of m^2 and rad^2 terms: no single unit)", ..FORMATION },
    Signal { id: SignalId::Status, name: "status", scope: Scope::Fleet, unit: Unit::One("1"), kind: Kind::Integer, desc: "status flags of the step (every robot's and the formation's): 1 damped, 2 steering clamped, 4 velocity-limited, 8 near-singular formation, 16 joint held at a range bound, 32 change limited (acceleration)", ..FORMATION },
];

/// One concrete signal of a fleet: the row and its indices (0-based).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SignalAt {
    /// The row.
    pub signal: &'static Signal,
    /// Robot (robot and joint scopes).
    pub robot: usize,
    /// Arm (joint scope).
    pub arm: usize,
    /// Joint (joint scope), end-effector (ee scope) or ζ component (zeta scope).
    pub index: usize,
    /// 0-based end-effector of the arm (joint scope) or `index` (ee scope).
    pub ee: usize,
}

impl SignalAt {
    /// Unit of this instance.
    pub fn unit(&self) -> &'static str {
        self.signal.unit.of(self.index)
    }
}

/// Writes a pattern with its placeholders replaced (1-based indices; `{zeta}` is the
/// name of ζ component `m`, e.g. `shape 2, theta`).
pub fn write_pattern(f: &mut impl fmt::Write, pattern: &str, at: &SignalAt) -> fmt::Result {
    let mut rest = pattern;
    while let Some(open) = rest.find('{') {
        let (head, tail) = rest.split_at(open);
        f.write_str(head)?;
        let close = tail.find('}').unwrap_or(tail.len());
        let name = tail.get(1..close).unwrap_or("");
        match name {
            "i" => write!(f, "{}", at.robot + 1)?,
            "j" => write!(f, "{}", at.arm + 1)?,
            "k" | "m" => write!(f, "{}", at.index + 1)?,
            "e" => write!(f, "{}", at.ee + 1)?,
            "zeta" => write_zeta_component(f, at.index)?,
            _ => {}
        }
        rest = tail.get(close + 1..).unwrap_or("");
    }
    f.write_str(rest)
}

/// Human name of ζ component `m` (0-based): `point of interest P, x` or `shape 2, theta`.
pub fn write_zeta_component(f: &mut impl fmt::Write, m: usize) -> fmt::Result {
    if m < 3 {
        let ax = ["x", "y", "z"].get(m).copied().unwrap_or("");
        write!(f, "point of interest P, {ax}")
    } else {
        let what = ["d", "theta", "phi"]
            .get((m - 3) % 3)
            .copied()
            .unwrap_or("");
        write!(f, "shape {}, {what}", (m - 3) / 3 + 1)
    }
}

/// The signal's name of this instance.
impl fmt::Display for SignalAt {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write_pattern(f, self.signal.name, self)
    }
}

/// Calls `visit` for every signal instance of a fleet, in table order, with
/// consecutive robot- and joint-scoped rows grouped robot by robot (`robot[1].x`,
/// `robot[1].y`, …, `robot[1].arm[1].q[4]`, `robot[2].x`, …) and consecutive
/// end-effector rows grouped by end-effector (`ee[1].x`, `ee[1].y`, `ee[1].z`, `ee[2].x`, …).
pub fn expand_signals<T: Real>(cfg: &FleetConfig<T>, mut visit: impl FnMut(SignalAt)) {
    let per_robot = |s: &Signal| matches!(s.scope, Scope::Robot | Scope::Joint);
    let per_ee = |s: &Signal| s.scope == Scope::Ee;
    let mut rows = SIGNALS;
    while let Some(first) = rows.first() {
        let n = if per_robot(first) {
            rows.iter().take_while(|s| per_robot(s)).count()
        } else if per_ee(first) {
            rows.iter().take_while(|s| per_ee(s)).count()
        } else {
            1
        };
        let (group, rest) = rows.split_at(n.max(1));
        if per_robot(first) {
            expand_robot_group(cfg, group, &mut visit);
        } else if per_ee(first) {
            for e in 0..cfg.n_ee() {
                for s in group {
                    visit(SignalAt {
                        signal: s,
                        robot: 0,
                        arm: 0,
                        index: e,
                        ee: e,
                    });
                }
            }
        } else {
            expand_fleet_row(cfg, first, &mut visit);
        }
        rows = rest;
    }
}

fn expand_robot_group<T: Real>(
    cfg: &FleetConfig<T>,
    group: &'static [Signal],
    visit: &mut impl FnMut(SignalAt),
) {
    let mut ee = 0;
    for (i, r) in cfg.robots().iter().enumerate() {
        for s in group {
            if !signal_applies(s, cfg, Some(i)) {
                continue;
            }
            let at = SignalAt {
                signal: s,
                robot: i,
                arm: 0,
                index: 0,
                ee,
            };
            if s.scope == Scope::Joint {
                for arm in 0..r.n_arms {
                    for index in 0..JOINTS {
                        visit(SignalAt {
                            arm,
                            index,
                            ee: ee + arm,
                            ..at
                        });
                    }
                }
            } else {
                visit(at);
            }
        }
        ee += r.n_arms;
    }
}

fn expand_fleet_row<T: Real>(
    cfg: &FleetConfig<T>,
    s: &'static Signal,
    visit: &mut impl FnMut(SignalAt),
) {
    if !signal_applies(s, cfg, None) {
        return;
    }
    let n = match s.scope {
        Scope::Ee => cfg.n_ee(),
        Scope::Zeta => cfg.n_zeta(),
        _ => 1,
    };
    for index in 0..n {
        visit(SignalAt {
            signal: s,
            robot: 0,
            arm: 0,
            index,
            ee: index,
        });
    }
}

fn signal_applies<T: Real>(s: &Signal, cfg: &FleetConfig<T>, robot: Option<usize>) -> bool {
    let platform = robot.and_then(|i| cfg.robots().get(i)).map(|r| r.platform);
    s.when.holds(platform, cfg.trajectory.kind)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{ArmConfig, RobotConfig};
    use std::string::{String, ToString};
    use std::vec::Vec;

    #[test]
    fn names_in_fmu_order() {
        let mut cfg = FleetConfig::<f64>::empty();
        let arm = ArmConfig::new([0.0; 2], [0.1, 0.3, 0.3, 0.1], [0.0; 4]);
        let _ = cfg.push_robot(RobotConfig::new(
            Platform::Omnidirectional,
            0.0,
            [0.0; 3],
            arm,
        ));
        let _ = cfg.push_robot(RobotConfig::new(Platform::CarLike, 0.0, [0.0; 3], arm));
        let mut names: Vec<String> = Vec::new();
        expand_signals(&cfg, |s| names.push(s.to_string()));
        let pos = |n: &str| names.iter().position(|x| x == n).unwrap();
        assert_eq!(
            names.len(),
            names
                .iter()
                .collect::<std::collections::BTreeSet<_>>()
                .len()
        );
        assert!(pos("robot[1].arm[1].q[4]") < pos("robot[2].x"));
        assert!(pos("robot[1].u_lat") < pos("robot[2].u"));
        assert!(names
            .iter()
            .all(|n| n != "robot[1].delta" && n != "robot[2].u_lat"));
        assert_eq!(pos("ee[1].x") + 1, pos("ee[1].y"));
        assert_eq!(pos("ee[1].y") + 1, pos("ee[1].z"));
        assert_eq!(
            pos("ee[1].hdot_ref.z") + 1,
            pos("ee[2].x"),
            "every row of end-effector 1, then end-effector 2"
        );
        assert_eq!(pos("formation.zeta[6]") + 1, pos("formation.zeta_d[1]"));
        assert!(
            !names.iter().any(|n| n.starts_with("ref.")),
            "no external reference"
        );
        assert_eq!(names.last().map(String::as_str), Some("status"));
    }
}
