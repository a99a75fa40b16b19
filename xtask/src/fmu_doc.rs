//! What an FMU carries for people: `documentation/index.html`, generated from the
//! same variable tables as `modelDescription.xml`, and `model.png`, the fleet's
//! layout drawn small (DESIGN §7).

use crate::fmu::Models;
use crate::png::{Canvas, Rgb};
use comanip_core::Platform as Base;
use comanip_fmu::model::{esc, Causality, Ty, Var, Variability};
use comanip_fmu::Kind;
use std::fmt::Write as _;

/// Side of the square icon, pixels.
const ICON: u32 = 128;

fn platform_name(p: Base) -> &'static str {
    match p {
        Base::Unicycle => "unicycle",
        Base::CarLike => "car-like",
        Base::Omnidirectional => "omnidirectional",
    }
}

fn platform_colour(p: Base) -> Rgb {
    match p {
        Base::Unicycle => [230, 120, 20],
        Base::CarLike => [40, 150, 60],
        Base::Omnidirectional => [130, 60, 180],
    }
}

/// The icon: the desired path of the point of interest (blue, over the fleet's
/// duration), the carried object (grey polygon through the end-effectors), and
/// each robot at its initial pose (a disc coloured by platform kind, a heading
/// tick, its arms to the end-effectors), in the world frame seen from above.
pub fn icon_png(fleet: &comanip_fleet::Fleet) -> Vec<u8> {
    icon(fleet).0.png()
}

/// The icon's canvas and its world → pixel map.
fn icon(fleet: &comanip_fleet::Fleet) -> (Canvas, Fit) {
    let cfg = &fleet.config;
    let robots = &cfg.robots[..cfg.n_robots];
    // (platform position, heading, [end-effector positions], kind)
    let mut bots = Vec::new();
    for r in robots {
        let ees: Vec<[f64; 2]> = r.arms[..r.n_arms]
            .iter()
            .map(|a| {
                let k = comanip_core::robot::arm_kinematics(r.height, a, &r.pose0, &a.q0);
                [k.h[0], k.h[1]]
            })
            .collect();
        bots.push(([r.pose0[0], r.pose0[1]], r.pose0[2], ees, r.platform));
    }
    let path: Vec<[f64; 2]> = if cfg.trajectory.kind == comanip_core::TrajectoryKind::External {
        Vec::new()
    } else {
        (0..=200)
            .map(|k| {
                let t = fleet.duration() * f64::from(k) / 200.0;
                let p = comanip_core::planning::path(&cfg.trajectory, t).p;
                [p[0], p[1]]
            })
            .collect()
    };
    let mut pts: Vec<[f64; 2]> = path.clone();
    for (p, _, ees, _) in &bots {
        pts.push(*p);
        pts.extend(ees.iter().copied());
    }
    let fit = Fit::new(&pts);
    let mut c = Canvas::new(ICON, ICON, [255, 255, 255]);
    let grey = [150, 150, 150];
    for w in path.windows(2) {
        c.line(fit.px(w[0]), fit.px(w[1]), 2.0, [70, 130, 220]);
    }
    let ees: Vec<[f64; 2]> = bots.iter().flat_map(|b| b.2.iter().copied()).collect();
    for (k, e) in ees.iter().enumerate() {
        c.line(fit.px(*e), fit.px(ees[(k + 1) % ees.len()]), 3.0, grey);
    }
    for (p, psi, ees, kind) in &bots {
        let (x, y) = fit.px(*p);
        for e in ees {
            c.line((x, y), fit.px(*e), 1.5, [60, 60, 60]);
        }
        c.disc(x, y, 5.5, platform_colour(*kind));
        c.line(
            (x, y),
            (x + 9.0 * psi.cos(), y - 9.0 * psi.sin()),
            2.0,
            [20, 20, 20],
        );
        for e in ees {
            let (ex, ey) = fit.px(*e);
            c.disc(ex, ey, 2.5, [0, 0, 0]);
        }
    }
    (c, fit)
}

/// World (x, y) in metres → icon pixels: the points' bounding box, uniformly
/// scaled into the icon with a margin, y up.
struct Fit {
    centre: [f64; 2],
    scale: f64,
}

impl Fit {
    fn new(pts: &[[f64; 2]]) -> Fit {
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in pts {
            for i in 0..2 {
                lo[i] = lo[i].min(p[i]);
                hi[i] = hi[i].max(p[i]);
            }
        }
        let span = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(1e-3);
        let margin = 12.0;
        Fit {
            centre: [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0],
            scale: (f64::from(ICON) - 2.0 * margin) / span,
        }
    }
    fn px(&self, p: [f64; 2]) -> (f64, f64) {
        let half = f64::from(ICON) / 2.0;
        (
            half + (p[0] - self.centre[0]) * self.scale,
            half - (p[1] - self.centre[1]) * self.scale,
        )
    }
}

/// What each model does, for the page's introduction.
fn purpose(kind: Kind) -> &'static str {
    match kind {
        Kind::Controller => {
            "Inputs: the measured state of every robot (platform pose, joint angles). \
             At each communication point it evaluates the task plan ζ_d(t), the formation \
             law (eq. 7) and each robot's kinematic law (eq. 8) and outputs the velocity \
             commands (platform speeds, joint rates) held over the next step; \
             <code>formation.error[*]</code> and <code>formation.V</code> tell how far the \
             formation is from the desired one."
        }
        Kind::Plant => {
            "Inputs: the velocity commands of every robot, held over each communication \
             step. It integrates the robots' kinematics (platform and arm joints) with \
             classical RK4 and outputs their states and end-effector positions."
        }
        Kind::Coordinator => {
            "Decentralized deployment (DESIGN §12). Inputs: the end-effector positions the \
             robots report (<code>ee[e].h.*</code>). At each of its communication points \
             (typically 20 Hz) it evaluates the task plan and the formation law (eq. 7) and \
             outputs each robot's formation reference: desired end-effector positions \
             <code>ee[e].h_d.*</code>, reference velocities <code>ee[e].hdot_ref.*</code>, \
             numbered <code>robot[i].ref.seq</code> and stamped <code>robot[i].ref.t</code>."
        }
        Kind::Robot(_) => {
            "Decentralized deployment (DESIGN §12): one robot's own controller (typically \
             100 Hz). Inputs: that robot's measured state (the plant's names) and its \
             formation reference. Outputs: its commands (eq. 8 towards the reference \
             extrapolated to the step time), its status flags (64: reference older than \
             <code>control.reference_timeout</code>, the robot is being stopped), the age of \
             the reference used, and its report <code>ee[e].h.*</code> for the coordinator."
        }
        Kind::Network => {
            "Decentralized deployment (DESIGN §12.4): the link from the coordinator to the \
             robots. Inputs <code>sent.&lt;name&gt;</code>: the references as sent; outputs \
             <code>&lt;name&gt;</code>: as received. Each robot's reference is one message, \
             lost with probability <code>network.loss</code> (seeded) or delivered at its \
             time stamp + <code>network.delay</code>."
        }
    }
}

fn value(v: Option<f64>, ty: Ty) -> String {
    match (v, ty) {
        (None, _) => String::new(),
        (Some(x), Ty::Integer) => format!("{}", x as i64),
        (Some(x), Ty::Real) => format!("{x}"),
    }
}

/// One `<table>` of the variables of `table` with causality `c`.
fn var_table(x: &mut String, table: &[Var], c: Causality) {
    let _ = writeln!(
        x,
        "<table>\n<tr><th>name</th><th>vr</th><th>type</th><th>unit</th><th>variability</th>\
         <th>start</th><th>min</th><th>max</th><th>description</th></tr>"
    );
    for (vr, v) in table.iter().enumerate().filter(|(_, v)| v.causality == c) {
        let ty = match (v.ty, v.declared_type) {
            (Ty::Integer, _) => "Integer",
            (Ty::Real, Some(t)) => t,
            (Ty::Real, None) => "Real",
        };
        let var = match v.variability {
            Variability::Fixed => "fixed",
            Variability::Tunable => "tunable",
            Variability::Continuous => "continuous",
            Variability::Discrete => "discrete",
        };
        let _ = writeln!(
            x,
            "<tr><td><code>{}</code></td><td>{vr}</td><td>{ty}</td><td>{}</td><td>{var}</td>\
             <td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            esc(&v.name),
            esc(v.unit.unwrap_or("")),
            value(v.start, v.ty),
            value(v.min, v.ty),
            value(v.max, v.ty),
            esc(&v.description)
        );
    }
    let _ = writeln!(x, "</table>");
}

/// One connection: output `out` of model `from` feeds input `input` of model `to`.
#[derive(Clone, Debug, PartialEq)]
pub struct Connection {
    /// The model with the output.
    pub from: Kind,
    /// The output's name.
    pub out: String,
    /// The model with the input.
    pub to: Kind,
    /// The input's name.
    pub input: String,
}

/// Whether `kind` is part of the centralized system (controller and plant) or, with
/// `centralized` false, of the decentralized one (coordinator, robots, network, plant).
pub fn in_system(kind: Kind, centralized: bool) -> bool {
    match kind {
        Kind::Controller => centralized,
        Kind::Plant => true,
        _ => !centralized,
    }
}

/// The by-name connections of a system (DESIGN §7, §12.3): every input is fed by the
/// output of the same name of another model; the network's inputs `sent.<name>` by
/// the output `<name>`, and where the network relays a name, its output is the one
/// that feeds the robots.
pub fn connections(m: &Models, centralized: bool) -> Vec<Connection> {
    let models: Vec<_> = m
        .models
        .iter()
        .filter(|x| in_system(x.0, centralized))
        .collect();
    let mut out = Vec::new();
    for (to, table, _) in &models {
        for v in table.iter().filter(|v| v.causality == Causality::Input) {
            let name = v.name.strip_prefix("sent.").unwrap_or(&v.name);
            let mut from: Vec<Kind> = models
                .iter()
                .filter(|o| o.0 != *to)
                .filter(|o| {
                    o.1.iter()
                        .any(|x| x.causality == Causality::Output && x.name == name)
                })
                .map(|o| o.0)
                .collect();
            if *to != Kind::Network && from.contains(&Kind::Network) {
                from = vec![Kind::Network];
            }
            out.extend(from.into_iter().map(|from| Connection {
                from,
                out: name.to_string(),
                to: *to,
                input: v.name.clone(),
            }));
        }
    }
    out
}

fn fleet_section(x: &mut String, m: &Models, guid: &str, date: &str) {
    let f = &m.fleet;
    let cfg = &f.config;
    let _ = writeln!(x, "<h2>The fleet</h2>\n<table>");
    let _ = writeln!(x, "<tr><th>fleet</th><td>{}</td></tr>", esc(&f.name));
    for (k, r) in cfg.robots[..cfg.n_robots].iter().enumerate() {
        let name = f.robot_names.get(k).map(String::as_str).unwrap_or("");
        let _ = writeln!(
            x,
            "<tr><th>robot[{}]</th><td>{} ({}, {} arm{})</td></tr>",
            k + 1,
            esc(name),
            platform_name(r.platform),
            r.n_arms,
            if r.n_arms == 1 { "" } else { "s" }
        );
    }
    let _ = writeln!(
        x,
        "<tr><th>step, duration</th><td>{} s, {} s (the DefaultExperiment)</td></tr>\n\
         <tr><th>GUID</th><td><code>{}</code></td></tr>\n\
         <tr><th>generated</th><td>{} by comanip-fmu {}</td></tr>\n</table>",
        f.step(),
        f.duration(),
        esc(guid),
        esc(date),
        env!("CARGO_PKG_VERSION")
    );
}

/// `documentation/index.html` of the `kind` FMU of `m`.
pub fn index_html(kind: Kind, m: &Models, date: &str) -> String {
    let Some((_, table, guid)) = m.models.iter().find(|x| x.0 == kind) else {
        return String::new();
    };
    let id = kind.identifier();
    let mut x = String::new();
    let _ = writeln!(
        x,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <title>{id} — comanip FMU of fleet {name}</title>\n<style>\n\
         body {{ font-family: sans-serif; max-width: 70em; margin: 2em auto; padding: 0 1em; }}\n\
         table {{ border-collapse: collapse; margin: 0.5em 0 1.5em; }}\n\
         th, td {{ border: 1px solid #ccc; padding: 2px 6px; text-align: left; vertical-align: top; }}\n\
         pre {{ background: #f4f4f4; padding: 0.5em; }}\n</style>\n</head>\n<body>\n\
         <h1><img src=\"../model.png\" alt=\"fleet layout\" width=\"64\" height=\"64\"> {id}</h1>\n\
         <p>{}.</p>\n<p>{}</p>",
        esc(&kind.description()),
        purpose(kind),
        name = esc(&m.fleet.name),
    );
    fleet_section(&mut x, m, guid, date);
    let centralized = in_system(kind, true);
    let conns = connections(m, centralized);
    let _ = writeln!(
        x,
        "<h2>Connecting controller and plant</h2>\n<p>Connect by name: every input of \
         one FMU is the output of the same name of the other ({} connections, all \
         <code>Real</code>). Each communication point t<sub>k</sub>: plant outputs → \
         controller inputs, controller outputs → plant inputs, then both do the step \
         (h = {} s). <code>closed-loop.ssp</code>, written beside the FMUs, holds this \
         system for SSP tools.</p>\n<table>\n<tr><th>from</th><th>variable</th><th>to</th></tr>",
        conns.len(),
        m.fleet.step()
    );
    for c in &conns {
        let _ = writeln!(
            x,
            "<tr><td>{}</td><td><code>{}</code></td><td>{}</td></tr>",
            c.from.identifier(),
            esc(&c.input),
            c.to.identifier()
        );
    }
    let _ = writeln!(x, "</table>");
    for (title, c) in [
        ("Inputs", Causality::Input),
        ("Outputs", Causality::Output),
        ("Parameters", Causality::Parameter),
    ] {
        let _ = writeln!(x, "<h2>{title}</h2>");
        var_table(&mut x, table, c);
    }
    let _ = writeln!(
        x,
        "<h2>Fleet file (<code>resources/fleet.toml</code>)</h2>\n<pre>{}</pre>\n\
         <p>Editing it changes the GUID: the binary then refuses to instantiate.</p>\n\
         </body>\n</html>",
        esc(&m.text)
    );
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fleet(name: &str) -> comanip_fleet::Fleet {
        let path = crate::root().join(format!("examples/fleets/{name}.toml"));
        comanip_fleet::load(&path).unwrap()
    }

    #[test]
    fn icon_shows_each_robot_in_its_platform_colour() {
        for name in comanip_fleet::REFERENCE_FLEETS {
            let f = fleet(name);
            let (canvas, fit) = icon(&f);
            for r in &f.config.robots[..f.config.n_robots] {
                // The disc centre, offset against the heading tick drawn over it.
                let (x, y) = fit.px([r.pose0[0], r.pose0[1]]);
                let (bx, by) = (x - 3.0 * r.pose0[2].cos(), y + 3.0 * r.pose0[2].sin());
                let c = canvas.get(bx.round() as i64, by.round() as i64);
                assert_eq!(c, Some(platform_colour(r.platform)), "{name}");
            }
            // Everything fits: the border rows and columns stay background.
            for k in 0..i64::from(ICON) {
                for (x, y) in [
                    (k, 0),
                    (0, k),
                    (k, i64::from(ICON) - 1),
                    (i64::from(ICON) - 1, k),
                ] {
                    assert_eq!(canvas.get(x, y), Some([255, 255, 255]), "{name} at {x},{y}");
                }
            }
            assert_eq!(icon_png(&f), icon_png(&f));
        }
    }

    #[test]
    fn every_input_is_connected_once() {
        for name in comanip_fleet::REFERENCE_FLEETS {
            let path = crate::root().join(format!("examples/fleets/{name}.toml"));
            let m = Models::load(&path).unwrap();
            for centralized in [true, false] {
                let conns = connections(&m, centralized);
                for (kind, table, _) in m.models.iter().filter(|x| in_system(x.0, centralized)) {
                    for v in table.iter().filter(|v| v.causality == Causality::Input) {
                        let n = conns
                            .iter()
                            .filter(|c| c.to == *kind && c.input == v.name)
                            .count();
                        assert_eq!(n, 1, "{name}: {} of {}", v.name, kind.identifier());
                    }
                }
            }
        }
    }
}
