//! A minimal deterministic ZIP writer for FMUs and SSPs: deflated entries
//! (miniz_oxide, level 9) or stored ones (already compressed content), CRC-32,
//! one fixed modification time for every entry, UTF-8 names, no extra fields —
//! the same inputs give the same bytes.

/// One archive member.
pub struct Entry {
    /// Path inside the archive (forward slashes, no leading `./`).
    pub name: String,
    /// Content.
    pub data: Vec<u8>,
    /// Store instead of deflating (for content that is compressed already).
    pub stored: bool,
}

impl Entry {
    /// A deflated entry.
    pub fn deflated(name: impl Into<String>, data: impl Into<Vec<u8>>) -> Entry {
        Entry {
            name: name.into(),
            data: data.into(),
            stored: false,
        }
    }
}

const fn crc_table() -> [u32; 256] {
    let mut table = [0u32; 256];
    let mut i = 0;
    while i < 256 {
        let mut c = i as u32;
        let mut k = 0;
        while k < 8 {
            c = if c & 1 != 0 {
                0xEDB8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
            k += 1;
        }
        table[i] = c;
        i += 1;
    }
    table
}

const CRC_TABLE: [u32; 256] = crc_table();

/// CRC-32 (IEEE, as in ZIP and PNG).
pub fn crc32(data: &[u8]) -> u32 {
    crc32_update(!0, data) ^ !0
}

/// Feeds `data` into a running (pre-inverted) CRC-32 register.
pub fn crc32_update(mut c: u32, data: &[u8]) -> u32 {
    for &b in data {
        c = CRC_TABLE[((c ^ u32::from(b)) & 0xff) as usize] ^ (c >> 8);
    }
    c
}

/// A UTC time as the MS-DOS (date, time) pair of ZIP headers, 2-second
/// resolution, clamped to the format's range (1980…2107).
pub fn dos_time(unix: i64) -> (u16, u16) {
    let (y, mo, d, h, mi, s) = crate::stamp::civil(unix);
    if y < 1980 {
        return (1 << 5 | 1, 0); // 1980-01-01 00:00
    }
    let y = (y - 1980).min(127) as u16;
    let date = y << 9 | (mo as u16) << 5 | d as u16;
    let time = (h as u16) << 11 | (mi as u16) << 5 | ((s as u16) / 2);
    (date, time)
}

fn put16(v: &mut Vec<u8>, x: u16) {
    v.extend_from_slice(&x.to_le_bytes());
}

fn put32(v: &mut Vec<u8>, x: u32) {
    v.extend_from_slice(&x.to_le_bytes());
}

fn u32_len(n: usize, what: &str) -> Result<u32, String> {
    u32::try_from(n).map_err(|_| format!("zip: {what} too large for ZIP32 ({n} bytes)"))
}

/// The ZIP archive of `entries`, in that order, every entry stamped with the
/// Unix time `mtime` (UTC).
pub fn zip(entries: &[Entry], mtime: i64) -> Result<Vec<u8>, String> {
    let (date, time) = dos_time(mtime);
    let mut out = Vec::new();
    let mut central = Vec::new();
    for Entry { name, data, stored } in entries {
        let packed = if *stored {
            data.clone()
        } else {
            miniz_oxide::deflate::compress_to_vec(data, 9)
        };
        let crc = crc32(data);
        let offset = u32_len(out.len(), "archive")?;
        let n = name.as_bytes();
        let (size, csize) = (u32_len(data.len(), name)?, u32_len(packed.len(), name)?);
        let name_len = u16::try_from(n.len()).map_err(|_| format!("zip: name {name} too long"))?;
        // Fields shared by the local header and the central directory entry:
        // version needed 2.0, UTF-8 names, deflate, time, date, CRC, sizes, name length.
        let mut common = Vec::new();
        put16(&mut common, 20);
        put16(&mut common, 0x0800);
        put16(&mut common, if *stored { 0 } else { 8 });
        put16(&mut common, time);
        put16(&mut common, date);
        put32(&mut common, crc);
        put32(&mut common, csize);
        put32(&mut common, size);
        put16(&mut common, name_len);
        put16(&mut common, 0); // extra field length
        put32(&mut out, 0x0403_4b50);
        out.extend_from_slice(&common);
        out.extend_from_slice(n);
        out.extend_from_slice(&packed);
        put32(&mut central, 0x0201_4b50);
        put16(&mut central, 0x031e); // made by: Unix, spec 3.0
        central.extend_from_slice(&common);
        put16(&mut central, 0); // comment length
        put16(&mut central, 0); // disk
        put16(&mut central, 0); // internal attributes
        put32(&mut central, 0o100644 << 16); // external attributes: -rw-r--r--
        put32(&mut central, offset);
        central.extend_from_slice(n);
    }
    let count = u16::try_from(entries.len()).map_err(|_| "zip: too many entries".to_string())?;
    let cd_offset = u32_len(out.len(), "archive")?;
    let cd_len = u32_len(central.len(), "central directory")?;
    out.extend_from_slice(&central);
    put32(&mut out, 0x0605_4b50);
    put32(&mut out, 0); // this disk, disk with the central directory
    put16(&mut out, count);
    put16(&mut out, count);
    put32(&mut out, cd_len);
    put32(&mut out, cd_offset);
    put16(&mut out, 0); // comment length
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc_of_check_string() {
        // The standard check value of CRC-32/ISO-HDLC.
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
        assert_eq!(
            crc32_update(crc32_update(!0, b"1234"), b"56789") ^ !0,
            0xCBF4_3926
        );
    }

    #[test]
    fn dos_time_fields() {
        // 2026-12-16T06:27:59Z
        let (d, t) = dos_time(1_797_402_479);
        assert_eq!((d >> 9) + 1980, 2026);
        assert_eq!((d >> 5) & 15, 12);
        assert_eq!(d & 31, 16);
        assert_eq!((t >> 11, (t >> 5) & 63, (t & 31) * 2), (6, 27, 58));
        assert_eq!(dos_time(0), (33, 0));
    }

    #[test]
    fn round_trip_through_inflate() {
        let entries = vec![
            Entry::deflated("a.txt", b"hello hello hello hello".to_vec()),
            Entry::deflated(
                "dir/b.bin",
                (0..=255u8).cycle().take(5000).collect::<Vec<_>>(),
            ),
            Entry {
                name: "c.fmu".into(),
                data: b"stored as is".to_vec(),
                stored: true,
            },
        ];
        let z = zip(&entries, 1_700_000_000).unwrap();
        assert_eq!(z, zip(&entries, 1_700_000_000).unwrap());
        // Walk the local headers and inflate each entry independently.
        let mut at = 0;
        for Entry { name, data, stored } in &entries {
            let h = &z[at..];
            assert_eq!(&h[..4], &0x0403_4b50u32.to_le_bytes());
            let le32 = |o: usize| u32::from_le_bytes([h[o], h[o + 1], h[o + 2], h[o + 3]]);
            let csize = le32(18) as usize;
            let nlen = u16::from_le_bytes([h[26], h[27]]) as usize;
            assert_eq!(&h[30..30 + nlen], name.as_bytes());
            let body = &h[30 + nlen..30 + nlen + csize];
            let plain = if *stored {
                body.to_vec()
            } else {
                miniz_oxide::inflate::decompress_to_vec(body).unwrap()
            };
            assert_eq!(
                u16::from_le_bytes([h[8], h[9]]),
                if *stored { 0 } else { 8 }
            );
            assert_eq!(&plain, data);
            assert_eq!(le32(14), crc32(data));
            at += 30 + nlen + csize;
        }
    }
}
