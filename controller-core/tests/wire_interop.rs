//! Messages written by an independent encoder (Python's `struct` and `zlib.crc32`:
//! the committed seeds of the `wire_decode` fuzz target, byte 0 of each being the
//! target's mode byte) decode to the values written, and re-encode to the same bytes.
#![allow(clippy::unwrap_used, clippy::indexing_slicing)] // test code
use comanip_core::wire::{decode_reference, decode_report, encode_reference, encode_report};

const REFERENCE: &[u8] = include_bytes!("../../fuzz/corpus/wire_decode/seed-reference");
const REPORT: &[u8] = include_bytes!("../../fuzz/corpus/wire_decode/seed-report");

#[test]
fn python_written_reference_decodes() {
    let msg = &REFERENCE[1..];
    let r = decode_reference::<f64>(msg).unwrap();
    assert_eq!((r.robot, r.n_arms, r.seq, r.t), (1, 2, 42, 3.5));
    assert_eq!(r.h_d, [[1.0, -0.5, 0.6], [1.2, 0.1, 0.55]]);
    assert_eq!(r.hdot_ref, [[0.1, 0.2, 0.0], [-0.1, 0.2, 0.01]]);
    assert_eq!(&encode_reference(&r)[..], msg);
}

#[test]
fn python_written_report_decodes() {
    let msg = &REPORT[1..];
    let r = decode_report::<f32>(msg).unwrap();
    assert_eq!((r.robot, r.n_arms, r.seq, r.t), (2, 1, 9, 1.0));
    assert_eq!(r.h[0], [0.3f32, 0.4, 0.5]);
    let r64 = decode_report::<f64>(msg).unwrap();
    assert_eq!(&encode_report(&r64)[..], msg);
}
