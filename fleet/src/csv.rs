//! Closed-loop CSV files: one column per signal that some model outputs (DESIGN §7),
//! named as the FMU variables, so the native loop, the FMU loops and the plotting
//! tools share one vocabulary.

use crate::Sample;
use comanip_core::signals::{expand_signals, Role, SignalAt, SignalId};
use comanip_core::FleetConfig;

/// The signals a closed-loop CSV has, in column order (after `time`): every output
/// of the plant or the controller.
pub fn csv_signals(cfg: &FleetConfig<f64>) -> Vec<SignalAt> {
    let mut v = Vec::new();
    expand_signals(cfg, |s| {
        if s.signal.plant == Role::Output || s.signal.controller == Role::Output {
            v.push(s);
        }
    });
    v
}

/// Column names of a closed-loop CSV: `time`, then the FMU variable names.
pub fn csv_header(cfg: &FleetConfig<f64>) -> Vec<String> {
    std::iter::once("time".to_string())
        .chain(csv_signals(cfg).iter().map(|s| s.to_string()))
        .collect()
}

/// The value of signal `s` in a sample.
pub fn signal_value(sample: &Sample, s: &SignalAt) -> f64 {
    let st = sample.states.get(s.robot);
    let o = &sample.output;
    let cmd = o.commands.get(s.robot);
    let q = |v: &[[f64; 4]; 2]| v.get(s.arm).and_then(|a| a.get(s.index)).copied();
    let ee = |c: usize| o.ee.get(s.ee).and_then(|h| h.get(c)).copied();
    let z = |v: &[f64]| v.get(s.index).copied();
    let x = match s.signal.id {
        SignalId::X => st.map(|s| s.pose[0]),
        SignalId::Y => st.map(|s| s.pose[1]),
        SignalId::Psi => st.map(|s| s.pose[2]),
        SignalId::Q => st.and_then(|st| q(&st.q)),
        SignalId::U => cmd.map(|c| c.u),
        SignalId::Omega => cmd.map(|c| c.omega),
        SignalId::ULat => cmd.map(|c| c.u_lat),
        SignalId::Delta => cmd.map(|c| c.delta),
        SignalId::Dq => cmd.and_then(|c| q(&c.dq)),
        SignalId::EeX => ee(0),
        SignalId::EeY => ee(1),
        SignalId::EeZ => ee(2),
        SignalId::Zeta => z(&o.zeta),
        SignalId::ZetaD | SignalId::RefZetaD => z(&o.zeta_d),
        SignalId::RefZetaDDot => z(&o.zeta_d_dot),
        SignalId::Error => z(&o.error),
        SignalId::V => Some(o.lyapunov),
        SignalId::Status => Some(f64::from(o.status.0)),
        SignalId::RobotStatus => o.robot_status.get(s.robot).map(|x| f64::from(x.0)),
        SignalId::HX => ee(0),
        SignalId::HY => ee(1),
        SignalId::HZ => ee(2),
        SignalId::HdX => o.ee_d.get(s.ee).map(|h| h[0]),
        SignalId::HdY => o.ee_d.get(s.ee).map(|h| h[1]),
        SignalId::HdZ => o.ee_d.get(s.ee).map(|h| h[2]),
        // Decentralized only (DESIGN §12): not in a centralized sample.
        SignalId::RefSeq
        | SignalId::RefT
        | SignalId::RefAge
        | SignalId::HdotX
        | SignalId::HdotY
        | SignalId::HdotZ => None,
    };
    x.unwrap_or(0.0)
}

/// One CSV row matching [`csv_header`].
pub fn csv_row(cfg: &FleetConfig<f64>, s: &Sample) -> Vec<f64> {
    std::iter::once(s.t)
        .chain(csv_signals(cfg).iter().map(|sig| signal_value(s, sig)))
        .collect()
}

/// Writes a closed-loop run as CSV (header + one row per sample, full precision).
pub fn write_csv(
    cfg: &FleetConfig<f64>,
    samples: &[Sample],
    mut w: impl std::io::Write,
) -> std::io::Result<()> {
    let signals = csv_signals(cfg);
    writeln!(w, "{}", csv_header(cfg).join(","))?;
    for s in samples {
        let row: Vec<String> = std::iter::once(s.t)
            .chain(signals.iter().map(|sig| signal_value(s, sig)))
            .map(|x| format!("{x:e}"))
            .collect();
        writeln!(w, "{}", row.join(","))?;
    }
    Ok(())
}
