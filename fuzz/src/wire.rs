//! The wire-format target: arbitrary bytes as a reference or an end-effector report
//! (optionally resized to the message length and re-sealed with a correct CRC, so the
//! checks after the checksum are reached), then a decoded reference fed to a robot
//! controller of a fuzzed fleet.
//!
//! Properties: no panic; a decoded message is finite, has 1 or 2 end-effectors and
//! re-encodes to exactly its bytes; an `f32` receiver accepts only what an `f64` one
//! accepts, with the same values rounded; one flipped bit of an accepted message is
//! refused; a robot controller's step from an accepted reference is within the
//! documented bounds or an error with a zero command.

use crate::{check_command, fleet_config, states, Bytes};
use comanip_core::wire::{
    crc32, decode_reference, decode_report, encode_reference, encode_report, REFERENCE_LEN,
    REPORT_LEN,
};
use comanip_core::{Real, RobotCommand, RobotController, RobotOutput, RobotReference};

/// One case: byte 0 chooses the kind (bit 1: report) and re-sealing (bit 0).
pub fn case(data: &[u8]) {
    let Some((&mode, rest)) = data.split_first() else {
        return;
    };
    let len = if mode & 2 == 0 {
        REFERENCE_LEN
    } else {
        REPORT_LEN
    };
    let (mut msg, tail) = if mode & 1 == 1 {
        let n = rest.len().min(len);
        let mut m = rest[..n].to_vec();
        m.resize(len, 0);
        let crc = crc32(&m[..len - 4]);
        m[len - 4..].copy_from_slice(&crc.to_le_bytes());
        (m, rest.get(len..).unwrap_or(&[]))
    } else {
        (rest.to_vec(), &[][..])
    };
    let mut b = Bytes::new(tail);
    let reference = check_reference(&msg);
    check_report(&msg);
    if reference.is_some() || decode_report::<f64>(&msg).is_ok() {
        let bit = usize::from(b.u16()) % (8 * msg.len());
        msg[bit / 8] ^= 1 << (bit % 8);
        assert!(
            decode_reference::<f64>(&msg).is_err(),
            "bit {bit} flipped, reference accepted"
        );
        assert!(
            decode_report::<f64>(&msg).is_err(),
            "bit {bit} flipped, report accepted"
        );
    }
    if let Some(r) = reference {
        robot_step(&r, &mut b);
    }
}

/// The reference properties; the decoded reference when there is one.
fn check_reference(msg: &[u8]) -> Option<RobotReference<f64>> {
    let r64 = decode_reference::<f64>(msg);
    let r32 = decode_reference::<f32>(msg);
    match (&r64, &r32) {
        (Ok(r), r32) => {
            assert_eq!(
                &encode_reference(r)[..],
                msg,
                "reference does not re-encode to its bytes"
            );
            assert!((1..=2).contains(&r.n_arms));
            let all = |r: &RobotReference<f64>| {
                r.h_d
                    .iter()
                    .chain(&r.hdot_ref)
                    .flatten()
                    .copied()
                    .collect::<Vec<_>>()
            };
            assert!(r.t.is_finite() && all(r).iter().all(|x| x.is_finite()));
            if let Ok(s) = r32 {
                let s_all: Vec<f64> = s
                    .h_d
                    .iter()
                    .chain(&s.hdot_ref)
                    .flatten()
                    .map(|x| x.to_f64())
                    .collect();
                let rounded: Vec<f64> = all(r).iter().map(|x| f64::from(*x as f32)).collect();
                assert_eq!(s_all, rounded, "f32 values are not the f64 ones rounded");
                assert_eq!((s.robot, s.n_arms, s.seq), (r.robot, r.n_arms, r.seq));
            }
        }
        (Err(_), Ok(_)) => panic!("an f32 receiver accepted a reference an f64 one refused"),
        (Err(_), Err(_)) => {}
    }
    r64.ok()
}

/// The report properties.
fn check_report(msg: &[u8]) {
    match (decode_report::<f64>(msg), decode_report::<f32>(msg)) {
        (Ok(r), r32) => {
            assert_eq!(
                &encode_report(&r)[..],
                msg,
                "report does not re-encode to its bytes"
            );
            assert!((1..=2).contains(&r.n_arms) && r.t.is_finite());
            assert!(r.h.iter().flatten().all(|x| x.is_finite()));
            if let Ok(s) = r32 {
                assert_eq!((s.robot, s.n_arms, s.seq), (r.robot, r.n_arms, r.seq));
            }
        }
        (Err(_), Ok(_)) => panic!("an f32 receiver accepted a report an f64 one refused"),
        (Err(_), Err(_)) => {}
    }
}

/// A robot controller of a fuzzed fleet for the reference's robot: accept, step.
fn robot_step(r: &RobotReference<f64>, b: &mut Bytes) {
    let cfg = fleet_config(b);
    let st = states(b, &cfg);
    let Ok(mut rc) = RobotController::new(&cfg, r.robot) else {
        return;
    };
    let Some(state) = st.get(r.robot) else {
        return;
    };
    let accepted = rc.accept(r).is_ok();
    let t = r.t + b.num(-1.0, 1.0);
    let mut out = RobotOutput::zero();
    match rc.step(t, state, &mut out) {
        Ok(_) => {
            if let Err(e) = check_command(&cfg, &cfg.robots[r.robot], &out.command) {
                panic!("robot {} step (reference accepted: {accepted}): {e}\n{:?}\n{:?}\nstate {state:?} t {t} ref {r:?}", r.robot, cfg.robots[r.robot], cfg.control);
            }
        }
        Err(_) => assert_eq!(
            out.command,
            RobotCommand::zero(),
            "error with a non-zero command"
        ),
    }
}
