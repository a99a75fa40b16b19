//! A tiny RGB canvas and PNG encoder (8-bit truecolour, filter 0 on every row,
//! one IDAT chunk of a zlib stream from miniz_oxide): deterministic output, for
//! the FMUs' `model.png`.

/// An RGB image, row-major, 3 bytes per pixel.
pub struct Canvas {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width · height · 3` bytes.
    pub rgb: Vec<u8>,
}

/// A colour (red, green, blue).
pub type Rgb = [u8; 3];

impl Canvas {
    /// A `width × height` canvas filled with `bg`.
    pub fn new(width: u32, height: u32, bg: Rgb) -> Canvas {
        let n = width as usize * height as usize;
        Canvas {
            width,
            height,
            rgb: bg.iter().copied().cycle().take(3 * n).collect(),
        }
    }

    /// Sets pixel (x, y) (x right, y down); outside the canvas: nothing.
    pub fn set(&mut self, x: i64, y: i64, c: Rgb) {
        if x < 0 || y < 0 || x >= i64::from(self.width) || y >= i64::from(self.height) {
            return;
        }
        let i = 3 * (y as usize * self.width as usize + x as usize);
        self.rgb[i..i + 3].copy_from_slice(&c);
    }

    /// The colour at (x, y), `None` outside (the tests read images back).
    #[cfg(test)]
    pub fn get(&self, x: i64, y: i64) -> Option<Rgb> {
        if x < 0 || y < 0 || x >= i64::from(self.width) || y >= i64::from(self.height) {
            return None;
        }
        let i = 3 * (y as usize * self.width as usize + x as usize);
        Some([self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]])
    }

    /// A filled disc of radius `r` pixels centred at (cx, cy).
    pub fn disc(&mut self, cx: f64, cy: f64, r: f64, c: Rgb) {
        let (x0, x1) = ((cx - r).floor() as i64, (cx + r).ceil() as i64);
        let (y0, y1) = ((cy - r).floor() as i64, (cy + r).ceil() as i64);
        for y in y0..=y1 {
            for x in x0..=x1 {
                let (dx, dy) = (x as f64 - cx, y as f64 - cy);
                if dx * dx + dy * dy <= r * r {
                    self.set(x, y, c);
                }
            }
        }
    }

    /// A line of width `w` pixels from (x0, y0) to (x1, y1) (discs along it).
    pub fn line(&mut self, (x0, y0): (f64, f64), (x1, y1): (f64, f64), w: f64, c: Rgb) {
        let n = ((x1 - x0).hypot(y1 - y0) * 2.0).ceil().max(1.0) as usize;
        for k in 0..=n {
            let s = k as f64 / n as f64;
            self.disc(x0 + s * (x1 - x0), y0 + s * (y1 - y0), w / 2.0, c);
        }
    }

    /// The PNG file of this canvas.
    pub fn png(&self) -> Vec<u8> {
        let row = 3 * self.width as usize;
        let mut raw = Vec::with_capacity((row + 1) * self.height as usize);
        for line in self.rgb.chunks_exact(row) {
            raw.push(0); // filter type 0 (None)
            raw.extend_from_slice(line);
        }
        let mut ihdr = Vec::new();
        ihdr.extend_from_slice(&self.width.to_be_bytes());
        ihdr.extend_from_slice(&self.height.to_be_bytes());
        // bit depth 8, colour type 2 (RGB), deflate, filter method 0, no interlace
        ihdr.extend_from_slice(&[8, 2, 0, 0, 0]);
        let mut out = b"\x89PNG\r\n\x1a\n".to_vec();
        chunk(&mut out, b"IHDR", &ihdr);
        chunk(
            &mut out,
            b"IDAT",
            &miniz_oxide::deflate::compress_to_vec_zlib(&raw, 9),
        );
        chunk(&mut out, b"IEND", &[]);
        out
    }
}

/// Appends one PNG chunk: length, type, data, CRC-32 of type and data.
fn chunk(out: &mut Vec<u8>, kind: &[u8; 4], data: &[u8]) {
    out.extend_from_slice(&(data.len() as u32).to_be_bytes());
    out.extend_from_slice(kind);
    out.extend_from_slice(data);
    let crc = crate::zip::crc32_update(crate::zip::crc32_update(!0, kind), data) ^ !0;
    out.extend_from_slice(&crc.to_be_bytes());
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn png_decodes_back_to_the_canvas() {
        let mut c = Canvas::new(7, 5, [255, 255, 255]);
        c.set(0, 0, [1, 2, 3]);
        c.disc(4.0, 2.0, 1.0, [200, 0, 0]);
        c.set(-1, 9, [0, 0, 0]); // outside: ignored
        let png = c.png();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
        // IHDR: length 13, then width and height.
        assert_eq!(&png[8..16], b"\0\0\0\x0dIHDR");
        assert_eq!(&png[16..24], &[0, 0, 0, 7, 0, 0, 0, 5]);
        // IDAT: inflate and strip the filter bytes.
        let idat_len = u32::from_be_bytes([png[33], png[34], png[35], png[36]]) as usize;
        assert_eq!(&png[37..41], b"IDAT");
        let raw = miniz_oxide::inflate::decompress_to_vec_zlib(&png[41..41 + idat_len]).unwrap();
        let rows: Vec<u8> = raw
            .chunks_exact(1 + 21)
            .flat_map(|r| {
                assert_eq!(r[0], 0);
                r[1..].to_vec()
            })
            .collect();
        assert_eq!(rows, c.rgb);
        assert_eq!(c.get(4, 2), Some([200, 0, 0]));
        assert_eq!(c.get(0, 0), Some([1, 2, 3]));
        assert_eq!(c.get(6, 4), Some([255, 255, 255]));
        // Every chunk's CRC covers its type and data.
        let crc = u32::from_be_bytes([png[29], png[30], png[31], png[32]]);
        assert_eq!(crc, crate::zip::crc32(&png[12..29]));
        assert!(png.ends_with(&[0, 0, 0, 0, b'I', b'E', b'N', b'D', 0xAE, 0x42, 0x60, 0x82]));
    }
}
