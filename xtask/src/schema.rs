//! `cargo xtask schema [--check]`: the core's schema (parameter and signal tables)
//! exported for everything that is not Rust: `python/comanip_plots/schema.json`
//! (read by the Python tools instead of a loader of their own) and the two tables of
//! `docs/DESIGN.md` (§6 keys, §7 signals, between their marker lines). `--check`
//! (run by `cargo xtask test lint`) fails when a committed file is stale.

use comanip_core::fields::Choices;
use comanip_core::schema::{Bound, DefaultRule, Fmu, Param, Range, Section, Shape, Unit, When};
use comanip_core::signals::{Deps, Kind, Role, Scope, Signal, SIGNALS};
use comanip_core::{ParamId, JOINTS, MAX_ARMS, MAX_EE, MAX_ROBOTS};
use serde_json::{json, Value};
use std::fmt::Write as _;
use std::fs;
use std::path::Path;

const JSON: &str = "python/comanip_plots/schema.json";
const DESIGN: &str = "docs/DESIGN.md";

fn section_scope(s: Section) -> &'static str {
    match s {
        Section::Robot => "robot",
        Section::Arm => "arm",
        _ => "fleet",
    }
}

/// A JSON number, or the strings "inf" / "-inf" that JSON has no number for
/// (Python: `float(value)` reads both).
fn number(x: f64) -> Value {
    if x.is_finite() {
        json!(x)
    } else {
        json!(if x > 0.0 { "inf" } else { "-inf" })
    }
}

fn shape_json(s: Shape) -> Value {
    match s {
        Shape::Scalar => json!({"kind": "scalar"}),
        Shape::Array(n) => json!({"kind": "array", "len": n}),
        Shape::PerZeta => json!({"kind": "per_zeta"}),
        Shape::PerAxis => json!({"kind": "per_axis"}),
        Shape::Shapes => json!({"kind": "shapes"}),
        Shape::Choice(c) => choices_json(c),
    }
}

fn choices_json(c: &Choices) -> Value {
    json!({"kind": "choice", "type": c.type_name, "names": c.names,
           "docs": c.docs.iter().map(|d| d.trim()).collect::<Vec<_>>()})
}

fn unit_json(u: Unit) -> Value {
    match u {
        Unit::One(u) => json!({"one": u}),
        Unit::Zeta { length, angle } => json!({"zeta": {"length": length, "angle": angle}}),
        Unit::Cycle(us) => json!({"cycle": us}),
    }
}

fn default_json(p: &Param) -> Value {
    match p.default {
        DefaultRule::Required => json!({"rule": "required"}),
        DefaultRule::Num(x) => json!({"rule": "num", "value": number(x)}),
        DefaultRule::Choice(i) => json!({"rule": "choice", "value": p.choices().get(i)}),
        DefaultRule::Same(k) => json!({"rule": "same", "key": k}),
        DefaultRule::Reach => json!({"rule": "reach"}),
        DefaultRule::Laps { laps, min } => json!({"rule": "laps", "laps": laps, "min": min}),
    }
}

fn bound_json(b: Bound) -> Value {
    match b {
        Bound::None => Value::Null,
        Bound::Closed(x) => json!({"value": number(x), "open": false}),
        Bound::Open(x) => json!({"value": number(x), "open": true}),
    }
}

fn range_json(r: &Range) -> Value {
    json!({"min": bound_json(r.min), "max": bound_json(r.max), "infinite": r.infinite, "text": r.text})
}

fn when_json(w: When) -> Value {
    match w {
        When::Always => json!({"always": true}),
        When::Platform(p) => json!({"platform": p.name()}),
        When::Trajectory(ks) => {
            json!({"trajectory": ks.iter().map(|k| k.name()).collect::<Vec<_>>()})
        }
    }
}

fn role(r: Role) -> Value {
    match r {
        Role::None => Value::Null,
        Role::Input => json!("input"),
        Role::Output => json!("output"),
        Role::Relay => json!("relay"),
    }
}

fn param_json(p: &Param) -> Value {
    let fmu = match p.fmu {
        Fmu::None => Value::Null,
        Fmu::Controller => json!("controller"),
        Fmu::Plant => json!("plant"),
    };
    json!({
        "section": p.section.name(), "scope": section_scope(p.section), "key": p.key,
        "field": p.field, "desc": p.desc, "shape": shape_json(p.shape),
        "unit": unit_json(p.unit), "default": default_json(p),
        "range": p.range.iter().map(range_json).collect::<Vec<_>>(),
        "tunable": p.tunable, "when": when_json(p.when), "fmu": fmu, "fmu_key": p.fmu_key,
    })
}

fn signal_json(s: &Signal) -> Value {
    let scope = match s.scope {
        Scope::Fleet => "fleet",
        Scope::Robot => "robot",
        Scope::Joint => "joint",
        Scope::Ee => "ee",
        Scope::Zeta => "zeta",
    };
    let deps = match s.deps {
        Deps::None => "none",
        Deps::Inputs => "inputs",
        Deps::States => "states",
        Deps::Arm => "arm",
        Deps::Reference => "reference",
    };
    json!({
        "id": format!("{:?}", s.id), "name": s.name, "scope": scope, "when": when_json(s.when),
        "controller": role(s.controller), "plant": role(s.plant),
        "coordinator": role(s.coordinator), "robot": role(s.robot), "network": role(s.network),
        "deps": deps,
        "unit": unit_json(s.unit),
        "type": if s.kind == Kind::Integer { "integer" } else { "real" }, "desc": s.desc,
    })
}

/// The schema as JSON text (stable key order, trailing newline).
pub fn json_text() -> String {
    let v = json!({
        "generator": "cargo xtask schema (from comanip_core::config and comanip_core::signals)",
        "capacity": {"max_robots": MAX_ROBOTS, "max_arms": MAX_ARMS, "joints": JOINTS, "max_ee": MAX_EE},
        "sections": Section::ALL.iter().map(|s| json!({"name": s.name(), "scope": section_scope(*s)})).collect::<Vec<_>>(),
        "names": comanip_core::config::NAME_KEYS.iter().map(|(s, d)| json!({"section": s, "key": "name", "desc": d})).collect::<Vec<_>>(),
        "params": ParamId::ALL.iter().map(|id| param_json(id.row())).collect::<Vec<_>>(),
        "signals": SIGNALS.iter().map(signal_json).collect::<Vec<_>>(),
        "reference_fleets": comanip_fleet::REFERENCE_FLEETS,
    });
    let mut s = serde_json::to_string_pretty(&v).unwrap_or_default();
    s.push('\n');
    s
}

fn unit_text(u: Unit) -> String {
    match u {
        Unit::One(u) => u.to_string(),
        Unit::Zeta { length, angle } => format!("{length} / {angle}"),
        Unit::Cycle(us) => us.join(", "),
    }
}

fn default_text(p: &Param) -> String {
    match p.default {
        DefaultRule::Required => "required".into(),
        DefaultRule::Num(x) => format!("{x}"),
        DefaultRule::Choice(i) => format!("`{}`", p.choices().get(i).copied().unwrap_or("")),
        DefaultRule::Same(k) => format!("= `{k}`"),
        DefaultRule::Reach => "reach at `q_nominal`".into(),
        DefaultRule::Laps { laps, min } => format!("{laps} laps, ≥ {min} s"),
    }
}

fn shape_text(p: &Param) -> String {
    match p.shape {
        Shape::Scalar => "number".into(),
        Shape::Array(n) => format!("{n} numbers"),
        Shape::PerZeta => "number or 3M list".into(),
        Shape::PerAxis => "number or [x, y, z]".into(),
        Shape::Shapes => "M − 1 triples".into(),
        Shape::Choice(c) => c.names.join(" \\| "),
    }
}

fn param_rows() -> String {
    let mut s = String::from(
        "| key | values | unit | default | valid | tunable | FMU | what |\n|---|---|---|---|---|---|---|---|\n",
    );
    for p in ParamId::ALL.iter().map(|id| id.row()) {
        let valid: Vec<&str> = p.range.iter().map(|r| r.text).collect();
        let valid = if matches!(p.shape, Shape::Choice(_)) {
            "".to_string()
        } else {
            valid.join("; ").replace('|', "\\|")
        };
        let when = match p.when {
            When::Always => String::new(),
            When::Platform(pl) => format!(" ({} only)", pl.name()),
            When::Trajectory(ks) => format!(
                " ({} only)",
                ks.iter().map(|k| k.name()).collect::<Vec<_>>().join(", ")
            ),
        };
        let fmu = match p.fmu {
            Fmu::None => "",
            Fmu::Controller => "controller",
            Fmu::Plant => "plant",
        };
        let _ = writeln!(
            s,
            "| `{}.{}` | {} | {} | {} | {valid} | {} | {fmu} | {}{when} |",
            p.section.name(),
            p.key,
            shape_text(p),
            unit_text(p.unit),
            default_text(p),
            if p.tunable { "yes" } else { "" },
            p.desc.replace('|', "\\|"),
        );
    }
    s
}

fn signal_rows() -> String {
    let mut s = String::from(
        "| name | controller | plant | coordinator | robot | network | unit | what |\n\
         |---|---|---|---|---|---|---|---|\n",
    );
    let r = |x: Role| match x {
        Role::None => "",
        Role::Input => "input",
        Role::Output => "output",
        Role::Relay => "relay",
    };
    for sig in SIGNALS {
        let when = match sig.when {
            When::Always => String::new(),
            When::Platform(p) => format!(" ({} only)", p.name()),
            When::Trajectory(ks) => format!(
                " (trajectory {} only)",
                ks.iter().map(|k| k.name()).collect::<Vec<_>>().join(", ")
            ),
        };
        let _ = writeln!(
            s,
            "| `{}` | {} | {} | {} | {} | {} | {} | {}{when} |",
            sig.name,
            r(sig.controller),
            r(sig.plant),
            r(sig.coordinator),
            r(sig.robot),
            r(sig.network),
            unit_text(sig.unit),
            sig.desc.replace('|', "\\|"),
        );
    }
    s
}

/// `text` with the lines between `<!-- schema:NAME:begin -->` and `…:end -->` replaced.
fn splice(text: &str, name: &str, body: &str) -> Result<String, String> {
    let begin = format!("<!-- schema:{name}:begin -->\n");
    let end = format!("<!-- schema:{name}:end -->");
    let a = text
        .find(&begin)
        .ok_or(format!("{DESIGN}: no `{}` marker", begin.trim()))?
        + begin.len();
    let b = text[a..]
        .find(&end)
        .ok_or(format!("{DESIGN}: no `{end}` marker"))?
        + a;
    let note = "<!-- generated by `cargo xtask schema` from the core's schema; do not edit -->\n";
    Ok(format!("{}{note}{body}{}", &text[..a], &text[b..]))
}

fn design_text(root: &Path) -> Result<String, String> {
    let text = fs::read_to_string(root.join(DESIGN)).map_err(|e| format!("{DESIGN}: {e}"))?;
    let text = splice(&text, "params", &param_rows())?;
    splice(&text, "signals", &signal_rows())
}

/// Writes the generated files, or with `check` fails if a committed one differs.
pub fn schema(root: &Path, check: bool) -> Result<(), String> {
    for (path, text) in [(JSON, json_text()), (DESIGN, design_text(root)?)] {
        let full = root.join(path);
        if check {
            let committed = fs::read_to_string(&full).unwrap_or_default();
            if committed != text {
                return Err(format!(
                    "{path} is stale: run `cargo xtask schema` and commit the result"
                ));
            }
        } else {
            fs::write(&full, text).map_err(|e| format!("{path}: {e}"))?;
            println!("wrote {path}");
        }
    }
    if check {
        println!("schema: {JSON} and the tables of {DESIGN} are up to date");
    }
    Ok(())
}
