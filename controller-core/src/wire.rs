//! The decentralized deployment's two messages on the wire (DESIGN §12.6): the
//! end-effector report (robot → coordinator) and the reference (coordinator →
//! robot). Fixed size, little-endian, versioned, numbered, CRC-32 checked; numbers
//! are IEEE-754 `f64` whatever the scalar type of either side, so a C firmware in
//! `float` and a Rust coordinator in `f64` interoperate (and an `f64` pair is exact).
//!
//! Layout (byte offsets; every multi-byte field little-endian):
//!
//! | offset | size | field |
//! |---|---|---|
//! | 0 | 2 | magic `0x43 0x4D` ("CM") |
//! | 2 | 1 | version, [`VERSION`] |
//! | 3 | 1 | kind: 1 report, 2 reference |
//! | 4 | 1 | robot index, 0-based |
//! | 5 | 1 | number of end-effectors of the robot, 1 or 2 |
//! | 6 | 2 | reserved, 0 |
//! | 8 | 4 | sequence number, `u32` |
//! | 12 | 8 | time, s, `f64` (report: when measured; reference: when it holds) |
//! | 20 | 48 | `[f64; 6]`: end-effector 1 x, y, z, end-effector 2 x, y, z (m; report: measured position h, reference: h_d) |
//! | 68 | 48 | reference only: `[f64; 6]`, the ẋ_ref of the two end-effectors, m/s |
//! | end − 4 | 4 | CRC-32 (IEEE 802.3, reflected, polynomial 0xEDB88320) of all bytes before it |
//!
//! A report is [`REPORT_LEN`] = 72 bytes, a reference [`REFERENCE_LEN`] = 120 bytes.
//! Entries of an absent second end-effector are 0.

use crate::config::MAX_ARMS;
use crate::formation::Vec3;
use crate::robot_controller::RobotReference;
use crate::scalar::Real;

/// Version of the message layout.
pub const VERSION: u8 = 1;
/// Length of an end-effector report, bytes.
pub const REPORT_LEN: usize = 72;
/// Length of a reference, bytes.
pub const REFERENCE_LEN: usize = 120;
const MAGIC: [u8; 2] = *b"CM";
const KIND_REPORT: u8 = 1;
const KIND_REFERENCE: u8 = 2;

/// A robot's end-effector positions as it reports them to the coordinator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EeReport<T> {
    /// 0-based robot index.
    pub robot: usize,
    /// Number of end-effectors (1 or 2).
    pub n_arms: usize,
    /// Sequence number.
    pub seq: u32,
    /// Time of the measurement, s.
    pub t: T,
    /// Measured end-effector positions h, m (inertial frame).
    pub h: [Vec3<T>; MAX_ARMS],
}

/// Why a message was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WireError {
    /// Not the message's length.
    Length,
    /// Not starting with the magic bytes "CM".
    Magic,
    /// Another layout version.
    Version,
    /// Another kind of message (a report where a reference was expected, or unknown).
    Kind,
    /// The CRC-32 does not match: corrupted.
    Checksum,
    /// An end-effector count other than 1 or 2, non-zero reserved bytes or entries of an
    /// absent end-effector.
    Layout,
    /// A NaN or infinite number.
    NonFinite,
}

impl core::fmt::Display for WireError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let s = match self {
            WireError::Length => "wrong message length",
            WireError::Magic => "not a comanip message (magic)",
            WireError::Version => "unknown message version",
            WireError::Kind => "wrong message kind",
            WireError::Checksum => "checksum mismatch (corrupted message)",
            WireError::Layout => "malformed message (end-effector count, reserved bytes)",
            WireError::NonFinite => "non-finite number in message",
        };
        f.write_str(s)
    }
}

/// CRC-32 (IEEE 802.3) of `data`, bitwise (no table: small on a microcontroller).
pub fn crc32(data: &[u8]) -> u32 {
    let mut crc = 0xFFFF_FFFFu32;
    for &b in data {
        crc ^= u32::from(b);
        for _ in 0..8 {
            let mask = (crc & 1).wrapping_neg();
            crc = (crc >> 1) ^ (0xEDB8_8320 & mask);
        }
    }
    !crc
}

fn put(buf: &mut [u8], at: usize, bytes: &[u8]) {
    if let Some(dst) = buf.get_mut(at..at + bytes.len()) {
        dst.copy_from_slice(bytes);
    }
}

fn get<const N: usize>(buf: &[u8], at: usize) -> [u8; N] {
    let mut b = [0u8; N];
    if let Some(src) = buf.get(at..at + N) {
        b.copy_from_slice(src);
    }
    b
}

fn header(buf: &mut [u8], kind: u8, robot: usize, n_arms: usize, seq: u32, t: f64) {
    put(buf, 0, &MAGIC);
    put(buf, 2, &[VERSION, kind, robot as u8, n_arms as u8, 0, 0]);
    put(buf, 8, &seq.to_le_bytes());
    put(buf, 12, &t.to_le_bytes());
}

fn put_points<T: Real>(buf: &mut [u8], at: usize, p: &[Vec3<T>; MAX_ARMS], n_arms: usize) {
    for (a, v) in p.iter().enumerate() {
        for (c, x) in v.iter().enumerate() {
            let x = if a < n_arms { x.to_f64() } else { 0.0 };
            put(buf, at + 8 * (3 * a + c), &x.to_le_bytes());
        }
    }
}

fn seal(buf: &mut [u8]) {
    let n = buf.len() - 4;
    let crc = crc32(buf.get(..n).unwrap_or(&[]));
    put(buf, n, &crc.to_le_bytes());
}

/// Encodes an end-effector report (72 bytes). A robot index above 255 is written modulo 256.
pub fn encode_report<T: Real>(r: &EeReport<T>) -> [u8; REPORT_LEN] {
    let mut b = [0u8; REPORT_LEN];
    header(&mut b, KIND_REPORT, r.robot, r.n_arms, r.seq, r.t.to_f64());
    put_points(&mut b, 20, &r.h, r.n_arms);
    seal(&mut b);
    b
}

/// Encodes a reference (120 bytes).
pub fn encode_reference<T: Real>(r: &RobotReference<T>) -> [u8; REFERENCE_LEN] {
    let mut b = [0u8; REFERENCE_LEN];
    header(
        &mut b,
        KIND_REFERENCE,
        r.robot,
        r.n_arms,
        r.seq,
        r.t.to_f64(),
    );
    put_points(&mut b, 20, &r.h_d, r.n_arms);
    put_points(&mut b, 68, &r.hdot_ref, r.n_arms);
    seal(&mut b);
    b
}

/// The checked header: `(robot, n_arms, seq, t)`.
fn check(buf: &[u8], len: usize, kind: u8) -> Result<(usize, usize, u32, f64), WireError> {
    if buf.len() != len {
        return Err(WireError::Length);
    }
    if get::<2>(buf, 0) != MAGIC {
        return Err(WireError::Magic);
    }
    let crc = u32::from_le_bytes(get::<4>(buf, len - 4));
    if crc32(buf.get(..len - 4).unwrap_or(&[])) != crc {
        return Err(WireError::Checksum);
    }
    let [version, k, robot, n_arms, r0, r1] = get::<6>(buf, 2);
    if version != VERSION {
        return Err(WireError::Version);
    }
    if k != kind {
        return Err(WireError::Kind);
    }
    if !(1..=MAX_ARMS as u8).contains(&n_arms) || r0 != 0 || r1 != 0 {
        return Err(WireError::Layout);
    }
    let t = f64::from_le_bytes(get::<8>(buf, 12));
    if !t.is_finite() {
        return Err(WireError::NonFinite);
    }
    let seq = u32::from_le_bytes(get::<4>(buf, 8));
    Ok((usize::from(robot), usize::from(n_arms), seq, t))
}

fn points<T: Real>(buf: &[u8], at: usize, n_arms: usize) -> Result<[Vec3<T>; MAX_ARMS], WireError> {
    let mut p = [[T::ZERO; 3]; MAX_ARMS];
    for (a, v) in p.iter_mut().enumerate() {
        for (c, x) in v.iter_mut().enumerate() {
            let y = f64::from_le_bytes(get::<8>(buf, at + 8 * (3 * a + c)));
            if a >= n_arms {
                if y.to_bits() != 0 {
                    return Err(WireError::Layout);
                }
                continue;
            }
            *x = T::of(y);
            // finite in f64 and in the receiver's scalar type (1e300 is not an f32)
            if !y.is_finite() || !Real::is_finite(*x) {
                return Err(WireError::NonFinite);
            }
        }
    }
    Ok(p)
}

/// The time in the receiver's scalar type, refused when it does not fit.
fn time<T: Real>(t: f64) -> Result<T, WireError> {
    let x = T::of(t);
    if Real::is_finite(x) {
        Ok(x)
    } else {
        Err(WireError::NonFinite)
    }
}

/// Decodes and checks an end-effector report.
pub fn decode_report<T: Real>(buf: &[u8]) -> Result<EeReport<T>, WireError> {
    let (robot, n_arms, seq, t) = check(buf, REPORT_LEN, KIND_REPORT)?;
    Ok(EeReport {
        robot,
        n_arms,
        seq,
        t: time(t)?,
        h: points(buf, 20, n_arms)?,
    })
}

/// Decodes and checks a reference.
pub fn decode_reference<T: Real>(buf: &[u8]) -> Result<RobotReference<T>, WireError> {
    let (robot, n_arms, seq, t) = check(buf, REFERENCE_LEN, KIND_REFERENCE)?;
    Ok(RobotReference {
        robot,
        n_arms,
        seq,
        t: time(t)?,
        h_d: points(buf, 20, n_arms)?,
        hdot_ref: points(buf, 68, n_arms)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc32_known_vector() {
        // The standard check value of CRC-32/ISO-HDLC.
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
        assert_eq!(crc32(b""), 0);
    }

    fn reference() -> RobotReference<f64> {
        RobotReference {
            robot: 2,
            n_arms: 2,
            seq: 77,
            t: 12.34,
            h_d: [[1.0, -2.5, 0.5], [0.1, 0.2, 0.3]],
            hdot_ref: [[0.01, 0.02, -0.03], [1e-9, -7.0, 3.5]],
        }
    }

    #[test]
    fn round_trips_exactly_and_has_the_documented_layout() {
        let r = reference();
        let b = encode_reference(&r);
        assert_eq!(&b[0..4], &[0x43, 0x4D, VERSION, 2]);
        assert_eq!((b[4], b[5]), (2, 2));
        assert_eq!(u32::from_le_bytes([b[8], b[9], b[10], b[11]]), 77);
        assert_eq!(f64::from_le_bytes(b[12..20].try_into().unwrap()), 12.34);
        assert_eq!(f64::from_le_bytes(b[68..76].try_into().unwrap()), 0.01);
        assert_eq!(decode_reference::<f64>(&b), Ok(r));
        let rep = EeReport {
            robot: 0,
            n_arms: 1,
            seq: 3,
            t: 0.5,
            h: [[1.0, 2.0, 3.0], [0.0; 3]],
        };
        let b = encode_report(&rep);
        assert_eq!(b.len(), 72);
        assert_eq!(decode_report::<f64>(&b), Ok(rep));
    }

    #[test]
    fn every_corruption_is_refused() {
        let b = encode_reference(&reference());
        assert_eq!(decode_reference::<f64>(&b[..100]), Err(WireError::Length));
        assert_eq!(decode_report::<f64>(&b), Err(WireError::Length));
        for i in 0..b.len() {
            for bit in 0..8 {
                let mut c = b;
                c[i] ^= 1 << bit;
                assert!(
                    decode_reference::<f64>(&c).is_err(),
                    "byte {i} bit {bit} accepted"
                );
            }
        }
        // A well-sealed message of another version, kind or layout.
        let reseal = |f: &dyn Fn(&mut [u8; REFERENCE_LEN])| {
            let mut c = b;
            f(&mut c);
            seal(&mut c);
            decode_reference::<f64>(&c)
        };
        assert_eq!(reseal(&|c| c[2] = 2), Err(WireError::Version));
        assert_eq!(reseal(&|c| c[3] = 1), Err(WireError::Kind));
        assert_eq!(reseal(&|c| c[5] = 3), Err(WireError::Layout));
        assert_eq!(reseal(&|c| c[0] = b'X'), Err(WireError::Magic));
        assert_eq!(
            reseal(&|c| c[20..28].copy_from_slice(&f64::NAN.to_le_bytes())),
            Err(WireError::NonFinite)
        );
        let one = RobotReference {
            n_arms: 1,
            ..reference()
        };
        let mut c = encode_reference(&one);
        c[44..52].copy_from_slice(&1.0f64.to_le_bytes());
        seal(&mut c);
        assert_eq!(
            decode_reference::<f64>(&c),
            Err(WireError::Layout),
            "absent arm not zero"
        );
    }

    #[test]
    fn an_f32_receiver_refuses_what_it_cannot_represent() {
        let mut r = reference();
        r.hdot_ref[1][2] = 1e300;
        let b = encode_reference(&r);
        assert!(decode_reference::<f64>(&b).is_ok());
        assert_eq!(decode_reference::<f32>(&b), Err(WireError::NonFinite));
        let mut r = reference();
        r.t = 1e39;
        assert_eq!(
            decode_reference::<f32>(&encode_reference(&r)),
            Err(WireError::NonFinite)
        );
        let r32 = decode_reference::<f32>(&encode_reference(&reference())).unwrap();
        assert_eq!(r32.h_d[0][1], -2.5f32);
    }
}
