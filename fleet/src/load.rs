//! The fleet-file loader: TOML → the core's [`FleetConfig`], driven by the schema's
//! parameter table (DESIGN §6). Every key of every section is read by its row's
//! shape; absent keys take the row's default (derived ones after everything was
//! read); the values are checked once, by [`FleetConfig::validate`], whose errors
//! name the key. Unknown keys and keys the robot's platform does not use are warnings.

use crate::{Fleet, FleetError};
use comanip_core::fields::FieldMut;
use comanip_core::schema::{DefaultRule, Section, Shape};
use comanip_core::{
    At, ConfigError, FleetConfig, ParamId, RobotConfig, MAX_ARMS, MAX_EE, MAX_ROBOTS,
};
use toml::{Table, Value};

fn err<T>(key: impl Into<String>, message: impl Into<String>) -> Result<T, FleetError> {
    Err(FleetError {
        key: key.into(),
        message: message.into(),
    })
}

/// What the loader learns while reading: which places the file gave, which
/// list-shaped rows it gave per component, and the warnings.
#[derive(Default)]
struct Seen {
    given: Vec<At>,
    listed: Vec<ParamId>,
    warnings: Vec<String>,
}

/// Key path of a table: `""`, `trajectory`, `robot[2]`, `robot[2].arm[1]`.
fn key_of(path: &str, k: &str) -> String {
    if path.is_empty() {
        k.to_string()
    } else {
        format!("{path}.{k}")
    }
}

/// Warns about every key of `table` that is not in `known`.
fn unknown_keys(table: &Table, path: &str, known: &[&str], seen: &mut Seen) {
    for k in table.keys().filter(|k| !known.contains(&k.as_str())) {
        seen.warnings
            .push(format!("{}: unknown key (ignored)", key_of(path, k)));
    }
}

fn number(key: &str, v: &Value) -> Result<f64, FleetError> {
    match v {
        Value::Float(x) => Ok(*x),
        Value::Integer(i) => Ok(*i as f64),
        other => err(key, format!("expected a number, got {}", other.type_str())),
    }
}

fn numbers(key: &str, v: &Value, n: usize) -> Result<Vec<f64>, FleetError> {
    let Value::Array(a) = v else {
        return err(
            key,
            format!("expected a list of numbers, got {}", v.type_str()),
        );
    };
    if a.len() != n {
        return err(key, format!("expected {n} numbers, got {}", a.len()));
    }
    a.iter()
        .enumerate()
        .map(|(i, x)| number(&format!("{key}[{}]", i + 1), x))
        .collect()
}

/// The numbers of a Shapes row: M − 1 triples.
fn triples(key: &str, v: &Value, m: usize) -> Result<Vec<f64>, FleetError> {
    let Value::Array(a) = v else {
        return err(
            key,
            format!("expected a list of [d, theta, phi], got {}", v.type_str()),
        );
    };
    if a.len() + 1 != m {
        return err(
            key,
            format!(
                "{} triples given, the fleet's M = {m} end-effectors need M - 1 = {}",
                a.len(),
                m - 1
            ),
        );
    }
    let mut out = Vec::with_capacity(3 * a.len());
    for (k, t) in a.iter().enumerate() {
        out.extend(numbers(&format!("{key}[{}]", k + 1), t, 3)?);
    }
    Ok(out)
}

/// Reads one row's value at `at` from `v` into `cfg`. Returns whether it was a
/// list for a row that may also be one number ([`Shape::broadcasts`]).
fn read_value(
    cfg: &mut FleetConfig<f64>,
    at: At,
    key: &str,
    v: &Value,
) -> Result<bool, FleetError> {
    let row = at.param.row();
    let m = cfg.n_ee();
    let (values, broadcast) = match row.shape {
        Shape::Choice(c) => {
            let names = c.names;
            let Value::String(s) = v else {
                return err(key, format!("expected a string, got {}", v.type_str()));
            };
            let Some(i) = names.iter().position(|n| n == s) else {
                return err(
                    key,
                    format!(
                        "unknown {} \"{s}\" (expected one of: {})",
                        row.key,
                        names.join(", ")
                    ),
                );
            };
            if let Some(FieldMut::Choice(c)) = cfg.field_mut(at) {
                c.set_index(i);
            }
            return Ok(false);
        }
        Shape::Scalar => (vec![number(key, v)?], false),
        Shape::Array(n) => (numbers(key, v, n)?, false),
        Shape::PerZeta | Shape::PerAxis if !matches!(v, Value::Array(_)) => {
            (vec![number(key, v)?], true)
        }
        s @ (Shape::PerZeta | Shape::PerAxis) => (numbers(key, v, s.len(m))?, false),
        Shape::Shapes => (triples(key, v, m)?, false),
    };
    if let Some(FieldMut::Reals(dst)) = cfg.field_mut(at) {
        if broadcast {
            dst.fill(values.first().copied().unwrap_or(0.0));
        } else {
            dst.iter_mut().zip(&values).for_each(|(d, s)| *d = *s);
        }
    }
    Ok(row.shape.broadcasts() && !broadcast)
}

/// Reads every row of `section` at place `at` (robot/arm indices set) from `table`.
fn read_section(
    cfg: &mut FleetConfig<f64>,
    section: Section,
    table: &Table,
    path: &str,
    at: At,
    seen: &mut Seen,
) -> Result<(), FleetError> {
    for &id in ParamId::ALL.iter().filter(|id| id.row().section == section) {
        let row = id.row();
        let here = At { param: id, ..at };
        let key = key_of(path, row.key);
        match table.get(row.key) {
            Some(_) if !cfg.uses(here) => {
                let whom = match row.when {
                    comanip_core::schema::When::Platform(p) => format!("{} robots", p.name()),
                    _ => "other trajectory kinds".into(),
                };
                seen.warnings
                    .push(format!("{key}: only used by {whom} (ignored)"));
            }
            Some(v) => {
                if read_value(cfg, here, &key, v)? {
                    seen.listed.push(id);
                }
                seen.given.push(here);
            }
            None if row.default == DefaultRule::Required && cfg.uses(here) => {
                return err(key, "missing");
            }
            None => {}
        }
    }
    let mut known: Vec<&str> = ParamId::ALL
        .iter()
        .map(|id| id.row())
        .filter(|r| r.section == section)
        .map(|r| r.key)
        .collect();
    known.extend(extra_keys(section));
    unknown_keys(table, path, &known, seen);
    Ok(())
}

/// Keys of a section that are not parameter rows: names and the arm tables.
fn extra_keys(section: Section) -> &'static [&'static str] {
    match section {
        Section::Robot => &["name", "arm"],
        _ => &[],
    }
}

fn tables<'a>(v: Option<&'a Value>, key: &str, what: &str) -> Result<Vec<&'a Table>, FleetError> {
    match v {
        Some(Value::Array(a)) => a
            .iter()
            .enumerate()
            .map(|(i, t)| match t {
                Value::Table(t) => Ok(t),
                _ => err(format!("{key}[{}]", i + 1), "expected a table"),
            })
            .collect(),
        Some(v) => err(key, format!("expected {what} tables, got {}", v.type_str())),
        None => Ok(Vec::new()),
    }
}

/// Reads the `[[robot]]` tables (and their arms) into `cfg`; returns the names.
fn read_robots(
    cfg: &mut FleetConfig<f64>,
    root: &Table,
    seen: &mut Seen,
) -> Result<Vec<String>, FleetError> {
    let robots = tables(root.get("robot"), "robot", "[[robot]]")?;
    if robots.is_empty() {
        return err("robot", "missing: at least one [[robot]] is required");
    }
    if robots.len() > MAX_ROBOTS {
        return err(
            "robot",
            format!(
                "{} robots exceed the capacity of {MAX_ROBOTS}",
                robots.len()
            ),
        );
    }
    let mut names = Vec::new();
    for (i, rt) in robots.iter().enumerate() {
        let path = format!("robot[{}]", i + 1);
        names.push(match rt.get("name") {
            None => format!("r{}", i + 1),
            Some(Value::String(s)) => s.clone(),
            Some(v) => {
                return err(
                    key_of(&path, "name"),
                    format!("expected a string, got {}", v.type_str()),
                )
            }
        });
        cfg.push_robot(RobotConfig::default())
            .map_err(|e| config_error(e, &[]))?;
        read_section(
            cfg,
            Section::Robot,
            rt,
            &path,
            At::of(ParamId::Platform, i, 0),
            seen,
        )?;
        let akey = key_of(&path, "arm");
        let arms = tables(rt.get("arm"), &akey, "[[robot.arm]]")?;
        if arms.is_empty() {
            return err(akey, "missing: every robot needs 1 or 2 [[robot.arm]]");
        }
        if arms.len() > MAX_ARMS {
            return err(akey, format!("{} arms: a robot carries 1 or 2", arms.len()));
        }
        if let Some(r) = cfg.robots.get_mut(i) {
            r.n_arms = arms.len();
        }
        for (j, at_) in arms.iter().enumerate() {
            let apath = format!("{path}.arm[{}]", j + 1);
            read_section(
                cfg,
                Section::Arm,
                at_,
                &apath,
                At::of(ParamId::Links, i, j),
                seen,
            )?;
        }
    }
    let m = cfg.n_ee();
    if m > MAX_EE {
        return err(
            "robot",
            format!("{m} end-effectors exceed the capacity of {MAX_EE}"),
        );
    }
    Ok(names)
}

/// The fleet-file error of a configuration error: its key (without the component
/// when the file gave one number for every component) and its problem.
pub(crate) fn config_error(e: ConfigError, listed: &[ParamId]) -> FleetError {
    let e = match e {
        ConfigError::Value { at, value }
            if at.param.row().shape.broadcasts() && !listed.contains(&at.param) =>
        {
            ConfigError::Value {
                at: At { index: None, ..at },
                value,
            }
        }
        e => e,
    };
    let key = e.key().to_string();
    let message = e.problem().to_string();
    FleetError { key, message }
}

/// Parses fleet-file text; `default_name` names a fleet without `name`.
pub(crate) fn parse_named(text: &str, default_name: &str) -> Result<Fleet, FleetError> {
    let root: Table = text.parse().map_err(|e: toml::de::Error| FleetError {
        key: String::new(),
        message: format!("TOML syntax: {}", e.message()),
    })?;
    let mut seen = Seen::default();
    let name = match root.get("name") {
        None => default_name.to_string(),
        Some(Value::String(s)) => s.clone(),
        Some(v) => return err("name", format!("expected a string, got {}", v.type_str())),
    };
    let mut cfg = FleetConfig::<f64>::empty();
    let robot_names = read_robots(&mut cfg, &root, &mut seen)?;
    let empty = Table::new();
    let mut known = vec!["name", "robot"];
    for section in Section::ALL
        .into_iter()
        .filter(|s| !matches!(s, Section::Robot | Section::Arm))
    {
        let table = match root.get(section.name()) {
            None => &empty,
            Some(Value::Table(t)) => t,
            Some(v) => {
                return err(
                    section.name(),
                    format!("expected a table, got {}", v.type_str()),
                )
            }
        };
        read_section(
            &mut cfg,
            section,
            table,
            section.name(),
            At::fleet(ParamId::Center),
            &mut seen,
        )?;
        known.push(section.name());
    }
    unknown_keys(&root, "", &known, &mut seen);
    derive_defaults(&mut cfg, &seen.given);
    cfg.validate().map_err(|e| config_error(e, &seen.listed))?;
    let mut warnings = seen.warnings;
    crate::warnings::curvature(&cfg, &robot_names, &mut warnings);
    Ok(Fleet {
        name,
        robot_names,
        config: cfg,
        listed: seen.listed,
        warnings,
    })
}

/// Applies the derived defaults (q_nominal, reach, duration) where the file gave none.
fn derive_defaults(cfg: &mut FleetConfig<f64>, given: &[At]) {
    for &id in ParamId::ALL {
        if !matches!(
            id.row().default,
            DefaultRule::Same(_) | DefaultRule::Reach | DefaultRule::Laps { .. }
        ) {
            continue;
        }
        let mut places = Vec::new();
        let _ = cfg.for_each_place(id, |at| {
            places.push(at);
            Ok::<(), ()>(())
        });
        for at in places.into_iter().filter(|at| !given.contains(at)) {
            cfg.set_default(at);
        }
    }
}
