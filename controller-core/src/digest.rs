//! A 64-bit fingerprint of a closed-loop run: FNV-1a over the bit patterns of every
//! step's outputs.
//!
//! The MCU firmware (`examples/firmware`) computes it while it runs and prints it;
//! the host recomputes it from its own `f32` run of the same fleet (`cargo xtask test
//! embedded`). Equal fingerprints (and equal final end-effector bits) mean the two
//! runs produced the same bits at every step.

use crate::Output;

/// FNV-1a, 64 bit, fed bytes or 32-bit words (as their little-endian bytes).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Fnv1a64(u64);

impl Fnv1a64 {
    /// The FNV-1a 64-bit offset basis (the hash of no bytes).
    pub const OFFSET_BASIS: u64 = 0xcbf2_9ce4_8422_2325;
    /// The FNV 64-bit prime.
    pub const PRIME: u64 = 0x0000_0100_0000_01b3;

    /// The hash of nothing yet.
    pub const fn new() -> Self {
        Fnv1a64(Self::OFFSET_BASIS)
    }

    /// Feeds one byte.
    pub fn byte(&mut self, b: u8) {
        self.0 ^= u64::from(b);
        self.0 = self.0.wrapping_mul(Self::PRIME);
    }

    /// Feeds a 32-bit word as its four little-endian bytes.
    pub fn word(&mut self, w: u32) {
        for b in w.to_le_bytes() {
            self.byte(b);
        }
    }

    /// Feeds one step's `f32` output, in this order: the positions of the first
    /// `n_ee` end-effectors (x, y, z each); for each of the first `n_robots` robots
    /// u, u_lat, ω, δ and all `MAX_ARMS × JOINTS` joint rates; then V; then the
    /// status bits (as a word). Floats go in as their IEEE-754 bit patterns.
    pub fn output(&mut self, o: &Output<f32>, n_ee: usize, n_robots: usize) {
        for h in o.ee.iter().take(n_ee) {
            for &x in h {
                self.word(x.to_bits());
            }
        }
        for c in o.commands.iter().take(n_robots) {
            for x in [c.u, c.u_lat, c.omega, c.delta] {
                self.word(x.to_bits());
            }
            for &x in c.dq.iter().flatten() {
                self.word(x.to_bits());
            }
        }
        self.word(o.lyapunov.to_bits());
        self.word(u32::from(o.status.0));
    }

    /// The hash of everything fed so far.
    pub const fn value(self) -> u64 {
        self.0
    }
}

impl Default for Fnv1a64 {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(test)]
mod tests {
    use super::Fnv1a64;
    use crate::{Output, JOINTS, MAX_ARMS};

    fn bytes(s: &[u8]) -> u64 {
        let mut h = Fnv1a64::new();
        for &b in s {
            h.byte(b);
        }
        h.value()
    }

    /// Published FNV-1a 64 test vectors (Fowler/Noll/Vo reference `test_fnv.c`).
    #[test]
    fn known_vectors() {
        assert_eq!(bytes(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(bytes(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(bytes(b"foobar"), 0x8594_4171_f739_67e8);
    }

    /// A word is its little-endian bytes: "foob" as one word, then "ar".
    #[test]
    fn words_are_little_endian_bytes() {
        let mut h = Fnv1a64::new();
        h.word(u32::from_le_bytes(*b"foob"));
        h.byte(b'a');
        h.byte(b'r');
        assert_eq!(h.value(), 0x8594_4171_f739_67e8);
    }

    /// The words of an output, in the documented order, and only the first `n_ee`
    /// end-effectors and `n_robots` robots.
    #[test]
    fn output_words_in_order() {
        let mut o = Output::<f32>::zero();
        o.ee[0] = [1.0, 2.0, 3.0];
        o.ee[1] = [9.0, 9.0, 9.0];
        o.commands[0].u = 4.0;
        o.commands[0].dq[MAX_ARMS - 1][JOINTS - 1] = 5.0;
        o.commands[1].u = 9.0;
        o.lyapunov = 6.0;
        o.status.0 = 7;
        let mut expected = [0u32; 3 + 4 + MAX_ARMS * JOINTS + 2];
        expected[..3].copy_from_slice(&[1f32.to_bits(), 2f32.to_bits(), 3f32.to_bits()]);
        expected[3] = 4f32.to_bits();
        expected[3 + 4 + MAX_ARMS * JOINTS - 1] = 5f32.to_bits();
        expected[3 + 4 + MAX_ARMS * JOINTS] = 6f32.to_bits();
        expected[3 + 4 + MAX_ARMS * JOINTS + 1] = 7;
        let mut want = Fnv1a64::new();
        for w in expected {
            want.word(w);
        }
        let mut got = Fnv1a64::new();
        got.output(&o, 1, 1);
        assert_eq!(got, want);
        let mut more = Fnv1a64::new();
        more.output(&o, 2, 1);
        assert_ne!(more, want);
    }
}
