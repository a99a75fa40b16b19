//! The C API's configuration structs, enums and conversions, generated from the
//! schema's parameter table (`comanip_core::config`): `c-api/src/config.rs`, which
//! cbindgen then turns into the header's structs. One C struct per fleet-file
//! section, one field per row, named as the core's field; a C field path is the
//! fleet-file key path (`fleet.control.max_speed`, `fleet.robots[i].arms[j].links`).
//! Also the C assignments of a fleet file (`examples/c/paper3_fleet.h`).

use comanip_core::fields::{Choices, FieldRef};
use comanip_core::schema::{DefaultRule, Param, Section, Shape};
use comanip_core::{At, FleetConfig, ParamId};
use comanip_fleet::Fleet;
use std::fmt::Write as _;

/// Per section: the C struct, the core struct and what the C struct is for.
const SECTIONS: [(Section, &str, &str, &str); 7] = [
    (Section::Trajectory, "comanip_trajectory", "Trajectory", "Desired trajectory of the point of interest (`[trajectory]`)."),
    (Section::Formation, "comanip_formation", "FormationConfig", "Desired formation shape and chain weighting (`[formation]`)."),
    (Section::Gains, "comanip_gains", "Gains", "Gains of the formation law (k1, k2 per zeta component) and the kinematic law (k3, k4 per axis x, y, z); all >= 0 (`[gains]`)."),
    (Section::Control, "comanip_control", "ControlConfig", "Control mode, robust-mode parameters and the watchdog (`[control]`)."),
    (Section::Simulation, "comanip_simulation", "SimulationConfig", "Control period and duration of a simulated loop (`[simulation]`)."),
    (Section::Robot, "comanip_robot", "RobotConfig", "One mobile manipulator (`[[robot]]`)."),
    (Section::Arm, "comanip_arm", "ArmConfig", "One 4-DOF arm (`[[robot.arm]]`): q1 yaw, q2..q4 pitch."),
];

/// Per choice enum (by the core's type name): the C enum and its constants' prefix.
const ENUMS: [(&str, &str, &str); 5] = [
    ("Platform", "comanip_platform", "COMANIP_PLATFORM"),
    (
        "TrajectoryKind",
        "comanip_trajectory_kind",
        "COMANIP_TRAJECTORY",
    ),
    ("Weighting", "comanip_weighting", "COMANIP_WEIGHTING"),
    ("ThetaMode", "comanip_theta_mode", "COMANIP_THETA"),
    ("ControlMode", "comanip_mode", "COMANIP_MODE"),
];

fn rows(section: Section) -> impl Iterator<Item = &'static Param> {
    ParamId::ALL
        .iter()
        .map(|id| id.row())
        .filter(move |r| r.section == section)
}

fn c_enum(c: &Choices) -> (&'static str, &'static str) {
    ENUMS
        .iter()
        .find(|(t, _, _)| *t == c.type_name)
        .map(|(_, e, p)| (*e, *p))
        .unwrap_or(("u32", "COMANIP"))
}

/// The C constant of choice value `name`: `COMANIP_PLATFORM_CAR_LIKE`.
pub fn constant(prefix: &str, name: &str) -> String {
    format!("{prefix}_{}", name.to_uppercase().replace('-', "_"))
}

fn c_type(p: &Param) -> String {
    match p.shape {
        Shape::Scalar => "T".into(),
        Shape::Array(n) => format!("[T; {n}]"),
        Shape::PerZeta => "[T; COMANIP_MAX_ZETA]".into(),
        Shape::PerAxis => "[T; 3]".into(),
        Shape::Shapes => "[[T; 3]; COMANIP_MAX_SHAPES]".into(),
        Shape::Choice(_) => "u32".into(),
    }
}

fn doc(p: &Param) -> String {
    let mut d = format!("{}.", p.desc);
    if let Shape::Choice(c) = p.shape {
        let (e, _) = c_enum(c);
        let _ = write!(d, " A `{e}` value.");
    }
    let default = match p.default {
        DefaultRule::Required => "required".to_string(),
        DefaultRule::Num(x) => format!("{x}"),
        DefaultRule::Choice(i) => p.choices().get(i).copied().unwrap_or("").to_string(),
        DefaultRule::Same(k) => format!("= {k}"),
        DefaultRule::Reach => "the reach at q_nominal".into(),
        DefaultRule::Laps { laps, min } => format!("{laps} laps, at least {min} s"),
    };
    let _ = write!(
        d,
        " Fleet key `{}.{}`; default {default}.",
        p.section.name(),
        p.key
    );
    d
}

fn write_enums(s: &mut String) {
    let mut done = Vec::new();
    for p in ParamId::ALL.iter().map(|id| id.row()) {
        let Shape::Choice(c) = p.shape else { continue };
        if done.contains(&c.type_name) {
            continue;
        }
        done.push(c.type_name);
        let (e, prefix) = c_enum(c);
        let _ = writeln!(s, "/// {} (`{}` values).\n#[repr(u32)]\n#[derive(Clone, Copy, Debug, PartialEq, Eq)]\npub enum {e} {{", p.desc, p.key);
        for (i, (n, d)) in c.names.iter().zip(c.docs).enumerate() {
            let _ = writeln!(s, "    /// `{n}`:{d}\n    {} = {i},", constant(prefix, n));
        }
        let _ = writeln!(s, "}}\n");
    }
}

fn write_struct(s: &mut String, section: Section, c_name: &str, what: &str) {
    let _ = writeln!(s, "/// {what}\n#[repr(C)]\n#[derive(Clone, Copy, Debug, PartialEq)]\npub struct {c_name}<T> {{");
    if section == Section::Robot {
        let _ = writeln!(s, "    /// Number of arms, 1 or 2.\n    pub n_arms: u32,");
    }
    for p in rows(section) {
        let _ = writeln!(s, "    /// {}\n    pub {}: {},", doc(p), p.field, c_type(p));
    }
    if section == Section::Robot {
        let _ = writeln!(s, "    /// Arms; entries past `n_arms` are ignored.\n    pub arms: [comanip_arm<T>; COMANIP_MAX_ARMS],");
    }
    let _ = writeln!(s, "}}\n");
}

fn write_fleet_struct(s: &mut String) {
    let _ = writeln!(s, "/// The whole fleet configuration: start from `comanip_fleet_defaults`, then fill\n/// the robots and the scenario. Field paths are the fleet file's key paths.\n#[repr(C)]\n#[derive(Clone, Copy, Debug, PartialEq)]\npub struct comanip_fleet<T> {{\n    /// Number of robots, 1..`COMANIP_MAX_ROBOTS`.\n    pub n_robots: u32,\n    /// Robots; entries past `n_robots` are ignored.\n    pub robots: [comanip_robot<T>; COMANIP_MAX_ROBOTS],");
    for (section, c_name, _, what) in SECTIONS.iter().take(5) {
        let _ = writeln!(
            s,
            "    /// {what}\n    pub {}: {c_name}<T>,",
            section.name()
        );
    }
    let _ = writeln!(s, "}}\n");
    for (c_name, what) in SECTIONS
        .iter()
        .map(|(_, c, _, _)| (*c, c.trim_start_matches("comanip_")))
        .chain([("comanip_fleet", "fleet")])
    {
        let _ = writeln!(s, "/// `double` {what}.\npub type {c_name}_t = {c_name}<f64>;\n/// `float` {what}.\npub type {c_name}_f_t = {c_name}<f32>;");
    }
    s.push('\n');
}

fn write_conversions(s: &mut String) {
    for (section, c_name, core, _) in SECTIONS {
        let fname = section.name().replace('.', "_");
        let _ = writeln!(s, "/// `{c_name}` into the core's `{core}` (not validated).\npub(crate) fn {fname}_to_core<T: Real>(c: &{c_name}<T>, r: &mut {core}<T>) -> Result<(), comanip_status> {{");
        let mut back = String::new();
        for p in rows(section) {
            let f = p.field;
            if matches!(p.shape, Shape::Choice(_)) {
                let _ = writeln!(s, "    set_choice(&mut r.{f}, c.{f})?;");
                let _ = writeln!(back, "        {f}: r.{f} as u32,");
            } else {
                let _ = writeln!(s, "    r.{f} = c.{f};");
                let _ = writeln!(back, "        {f}: r.{f},");
            }
        }
        if section == Section::Robot {
            let _ = writeln!(s, "    r.n_arms = c.n_arms as usize;\n    for (ra, ca) in r.arms.iter_mut().zip(&c.arms) {{\n        robot_arm_to_core(ca, ra)?;\n    }}");
            let _ = writeln!(back, "        n_arms: r.n_arms as u32,\n        arms: r.arms.each_ref().map(robot_arm_from_core),");
        }
        let _ = writeln!(s, "    Ok(())\n}}\n");
        let _ = writeln!(s, "/// The core's `{core}` as `{c_name}`.\npub(crate) fn {fname}_from_core<T: Real>(r: &{core}<T>) -> {c_name}<T> {{\n    {c_name} {{\n{back}    }}\n}}\n");
    }
}

/// `c-api/src/config.rs`: the C configuration types and their conversions.
pub fn rust_source() -> String {
    let mut s = String::from(
        "//! The C API's configuration types, generated by `cargo xtask capi-header` from the\n\
         //! schema's parameter table (`comanip_core::config`); do not edit. One struct per\n\
         //! fleet-file section, one field per row; `cargo xtask test` fails when stale.\n\n\
         use crate::{comanip_status, COMANIP_MAX_ARMS, COMANIP_MAX_ROBOTS, COMANIP_MAX_SHAPES, COMANIP_MAX_ZETA};\n\
         use comanip_core::fields::ChoiceSlot;\n\
         use comanip_core::{ArmConfig, ControlConfig, FleetConfig, FormationConfig, Gains, Real, RobotConfig, SimulationConfig, Trajectory};\n\n",
    );
    write_enums(&mut s);
    for (section, c_name, _, what) in SECTIONS {
        write_struct(&mut s, section, c_name, what);
    }
    write_fleet_struct(&mut s);
    s.push_str(
        "/// Sets an enum from its C number; `COMANIP_BAD_KIND` when out of range.\n\
         fn set_choice(dst: &mut impl ChoiceSlot, v: u32) -> Result<(), comanip_status> {\n    \
         if dst.set_index(v as usize) {\n        Ok(())\n    } else {\n        Err(comanip_status::COMANIP_BAD_KIND)\n    }\n}\n\n",
    );
    write_conversions(&mut s);
    write_to_core(&mut s);
    write_from_core(&mut s);
    s
}

/// `to_core`: the whole fleet from its C description, section by section.
fn write_to_core(s: &mut String) {
    let sections: String = SECTIONS
        .iter()
        .take(5)
        .map(|(section, _, _, _)| {
            let n = section.name();
            format!("    {n}_to_core(&f.{n}, &mut cfg.{n})?;\n")
        })
        .collect();
    let _ = write!(
        s,
        "/// The core's configuration from the C description (not yet validated).\n\
         pub(crate) fn to_core<T: Real>(f: &comanip_fleet<T>) -> Result<FleetConfig<T>, comanip_status> {{\n    \
         let mut cfg = FleetConfig::<T>::empty();\n    to_core_in(f, &mut cfg)?;\n    Ok(cfg)\n}}\n\n\
         /// The C description written into `cfg` (which holds the defaults), without a\n\
         /// fleet-sized temporary: an MCU's init stack (not yet validated).\n\
         pub(crate) fn to_core_in<T: Real>(f: &comanip_fleet<T>, cfg: &mut FleetConfig<T>) -> Result<(), comanip_status> {{\n    \
         cfg.n_robots = f.n_robots as usize;\n    \
         for (r, c) in cfg.robots.iter_mut().zip(&f.robots) {{\n        robot_to_core(c, r)?;\n    }}\n\
         {sections}    Ok(())\n}}\n\n"
    );
}

/// `from_core`: the C description of a whole fleet.
fn write_from_core(s: &mut String) {
    let sections: String = SECTIONS
        .iter()
        .take(5)
        .map(|(section, _, _, _)| {
            let n = section.name();
            format!("        {n}: {n}_from_core(&cfg.{n}),\n")
        })
        .collect();
    let _ = write!(
        s,
        "/// The C description of a core configuration.\n\
         pub(crate) fn from_core<T: Real>(cfg: &FleetConfig<T>) -> comanip_fleet<T> {{\n    \
         comanip_fleet {{\n        n_robots: cfg.n_robots as u32,\n        \
         robots: cfg.robots.each_ref().map(robot_from_core),\n\
         {sections}    }}\n}}\n"
    );
}

/// [`rust_source`] formatted by rustfmt (as `cargo fmt` would leave it).
pub fn formatted_source() -> Result<String, String> {
    use std::io::Write as _;
    use std::process::{Command, Stdio};
    let mut child = Command::new("rustfmt")
        .args(["--edition", "2021", "--emit", "stdout"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .map_err(|e| format!("rustfmt: {e}"))?;
    child
        .stdin
        .take()
        .ok_or("rustfmt: no stdin")?
        .write_all(rust_source().as_bytes())
        .map_err(|e| format!("rustfmt: {e}"))?;
    let out = child
        .wait_with_output()
        .map_err(|e| format!("rustfmt: {e}"))?;
    if !out.status.success() {
        return Err(format!("rustfmt: {}", String::from_utf8_lossy(&out.stderr)));
    }
    String::from_utf8(out.stdout).map_err(|e| e.to_string())
}

/// C assignments filling a `comanip_fleet_t *f` with `fleet` (after
/// `comanip_fleet_defaults(f)`): every used parameter of every robot and arm.
pub fn fleet_assignments(fleet: &Fleet) -> String {
    let c = &fleet.config;
    let mut s = String::new();
    let _ = writeln!(s, "    f->n_robots = {};", c.n_robots);
    for (i, r) in c.robots().iter().enumerate() {
        let _ = writeln!(s, "    f->robots[{i}].n_arms = {};", r.n_arms);
    }
    for &id in ParamId::ALL {
        let _ = c.for_each_place(id, |at| {
            assign(&mut s, c, at);
            Ok::<(), ()>(())
        });
    }
    s
}

/// A C expression for `x`: Rust's round-trip decimal, or `INFINITY` (`<math.h>`).
fn c_num(x: f64) -> String {
    match x {
        f64::INFINITY => "INFINITY".to_string(),
        f64::NEG_INFINITY => "-INFINITY".to_string(),
        _ => format!("{x:?}"),
    }
}

fn assign(s: &mut String, c: &FleetConfig<f64>, at: At) {
    let p = at.param.row();
    let lhs = match (p.section, at.robot, at.arm) {
        (Section::Robot, Some(i), _) => format!("f->robots[{i}].{}", p.field),
        (Section::Arm, Some(i), Some(j)) => format!("f->robots[{i}].arms[{j}].{}", p.field),
        (sec, _, _) => format!("f->{}.{}", sec.name(), p.field),
    };
    match (c.field(at), p.shape) {
        (Some(FieldRef::Choice(i)), Shape::Choice(ch)) => {
            let (_, prefix) = c_enum(ch);
            let name = ch.names.get(i).copied().unwrap_or("");
            let _ = writeln!(s, "    {lhs} = {};", constant(prefix, name));
        }
        (Some(FieldRef::Reals(_)), shape) => {
            let v = c.values(at).unwrap_or(&[]);
            if shape == Shape::Scalar {
                let x = v.first().copied().unwrap_or(0.0);
                let _ = writeln!(s, "    {lhs} = {};", c_num(x));
            } else if shape == Shape::Shapes {
                for (k, x) in v.iter().enumerate() {
                    let _ = writeln!(s, "    {lhs}[{}][{}] = {};", k / 3, k % 3, c_num(*x));
                }
            } else {
                for (k, x) in v.iter().enumerate() {
                    let _ = writeln!(s, "    {lhs}[{k}] = {};", c_num(*x));
                }
            }
        }
        _ => {}
    }
}
