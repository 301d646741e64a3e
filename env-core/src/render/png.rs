//! Image files without dependencies: a minimal PNG encoder (8-bit RGB, zlib with stored deflate blocks,
//! CRC-32 and Adler-32 as in RFC 1950/1951 and the PNG specification) and a binary PPM writer.

use crate::{Error, Result};
use std::io::Write;
use std::path::Path;

/// CRC-32 (IEEE 802.3, reflected, polynomial 0xEDB88320) lookup table, built at compile time.
const CRC_TABLE: [u32; 256] = {
    let mut table = [0u32; 256];
    let mut n = 0;
    while n < 256 {
        let mut c = n as u32;
        let mut k = 0;
        while k < 8 {
            c = if c & 1 != 0 {
                0xEDB8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
            k += 1;
        }
        table[n] = c;
        n += 1;
    }
    table
};

fn crc32(chunks: &[&[u8]]) -> u32 {
    let mut c = 0xFFFF_FFFFu32;
    for bytes in chunks {
        for &b in *bytes {
            c = CRC_TABLE[((c ^ b as u32) & 0xFF) as usize] ^ (c >> 8);
        }
    }
    c ^ 0xFFFF_FFFF
}

/// Adler-32 checksum (RFC 1950) over a sequence of byte slices.
struct Adler32 {
    a: u32,
    b: u32,
}

impl Adler32 {
    const MOD: u32 = 65_521;
    fn new() -> Self {
        Self { a: 1, b: 0 }
    }
    fn update(&mut self, bytes: &[u8]) {
        // 5552 bytes is the longest run whose sums cannot overflow u32 before the modulo.
        for block in bytes.chunks(5552) {
            for &x in block {
                self.a += x as u32;
                self.b += self.a;
            }
            self.a %= Self::MOD;
            self.b %= Self::MOD;
        }
    }
    fn value(&self) -> u32 {
        (self.b << 16) | self.a
    }
}

fn check_len(width: u32, height: u32, rgb: &[u8]) -> Result<()> {
    let expected = width as usize * height as usize * 3;
    if rgb.len() != expected {
        return Err(Error::WrongLength {
            name: "rgb",
            got: rgb.len(),
            expected,
        });
    }
    Ok(())
}

/// Encodes an 8-bit RGB image (row-major, top row first, `width · height · 3` bytes) as a PNG file.
///
/// The image data is stored uncompressed (deflate "stored" blocks), so the file is about the size of the
/// raw pixels; any PNG reader opens it.
///
/// # Errors
/// [`Error::WrongLength`] if `rgb` does not hold `width · height · 3` bytes.
///
/// # Example
/// ```
/// let png = env_core::render::encode_png(2, 1, &[255, 0, 0, 0, 0, 255]).unwrap();
/// assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
/// ```
pub fn encode_png(width: u32, height: u32, rgb: &[u8]) -> Result<Vec<u8>> {
    check_len(width, height, rgb)?;
    // Filtered scanlines: a 0 ("None" filter) byte, then the row.
    let row_len = width as usize * 3;
    let mut raw = Vec::with_capacity((row_len + 1) * height as usize);
    for row in 0..height as usize {
        raw.push(0);
        raw.extend_from_slice(&rgb[row * row_len..(row + 1) * row_len]);
    }
    // zlib header (deflate, 32 KiB window, no preset dictionary, check bits), then stored blocks of at most
    // 65535 bytes: a header byte (BFINAL on the last, BTYPE = 00), LEN and its one's complement NLEN.
    let mut zlib = Vec::with_capacity(2 + raw.len() + 5 * (raw.len() / 65_535 + 1) + 4);
    zlib.extend_from_slice(&[0x78, 0x01]);
    let blocks: Vec<&[u8]> = if raw.is_empty() {
        vec![&[]]
    } else {
        raw.chunks(65_535).collect()
    };
    for (k, block) in blocks.iter().enumerate() {
        let len = block.len() as u16;
        zlib.push(u8::from(k + 1 == blocks.len()));
        zlib.extend_from_slice(&len.to_le_bytes());
        zlib.extend_from_slice(&(!len).to_le_bytes());
        zlib.extend_from_slice(block);
    }
    let mut adler = Adler32::new();
    adler.update(&raw);
    zlib.extend_from_slice(&adler.value().to_be_bytes());

    let mut ihdr = Vec::with_capacity(13);
    ihdr.extend_from_slice(&width.to_be_bytes());
    ihdr.extend_from_slice(&height.to_be_bytes());
    // Bit depth 8, colour type 2 (RGB), deflate, adaptive filtering, no interlace.
    ihdr.extend_from_slice(&[8, 2, 0, 0, 0]);

    let mut png = Vec::with_capacity(8 + 25 + 12 + zlib.len() + 12);
    png.extend_from_slice(b"\x89PNG\r\n\x1a\n");
    for (kind, data) in [
        (b"IHDR", &ihdr[..]),
        (b"IDAT", &zlib[..]),
        (b"IEND", &[][..]),
    ] {
        png.extend_from_slice(&(data.len() as u32).to_be_bytes());
        png.extend_from_slice(kind);
        png.extend_from_slice(data);
        png.extend_from_slice(&crc32(&[kind, data]).to_be_bytes());
    }
    Ok(png)
}

fn invalid_input(e: Error) -> std::io::Error {
    std::io::Error::new(std::io::ErrorKind::InvalidInput, e.to_string())
}

/// Writes an 8-bit RGB image as a PNG file (see [`encode_png`]).
///
/// # Errors
/// An [`std::io::Error`] of kind `InvalidInput` if `rgb` has the wrong length, or any I/O error.
pub fn write_png(
    path: impl AsRef<Path>,
    width: u32,
    height: u32,
    rgb: &[u8],
) -> std::io::Result<()> {
    let png = encode_png(width, height, rgb).map_err(invalid_input)?;
    std::fs::write(path, png)
}

/// Writes an 8-bit RGB image as a binary PPM (`P6`) file.
///
/// # Errors
/// An [`std::io::Error`] of kind `InvalidInput` if `rgb` has the wrong length, or any I/O error.
pub fn write_ppm(
    path: impl AsRef<Path>,
    width: u32,
    height: u32,
    rgb: &[u8],
) -> std::io::Result<()> {
    check_len(width, height, rgb).map_err(invalid_input)?;
    let mut file = std::io::BufWriter::new(std::fs::File::create(path)?);
    write!(file, "P6\n{width} {height}\n255\n")?;
    file.write_all(rgb)?;
    file.flush()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checksums_match_known_values() {
        assert_eq!(crc32(&[b"123456789"]), 0xCBF4_3926);
        let mut a = Adler32::new();
        a.update(b"Wikipedia");
        assert_eq!(a.value(), 0x11E6_0398);
    }

    /// Inflates stored blocks back and checks the scanlines, across several 64 KiB blocks.
    #[test]
    fn png_round_trips_through_stored_blocks() {
        let (w, h) = (300u32, 200u32);
        let rgb: Vec<u8> = (0..w * h * 3).map(|i| (i * 7 % 251) as u8).collect();
        let png = encode_png(w, h, &rgb).unwrap();
        // IDAT payload starts after signature (8) + IHDR chunk (25) + IDAT length and type (8).
        let len = u32::from_be_bytes(png[33..37].try_into().unwrap()) as usize;
        let zlib = &png[41..41 + len];
        let mut raw = Vec::new();
        let mut pos = 2;
        loop {
            let last = zlib[pos] & 1 == 1;
            let n = u16::from_le_bytes([zlib[pos + 1], zlib[pos + 2]]) as usize;
            raw.extend_from_slice(&zlib[pos + 5..pos + 5 + n]);
            pos += 5 + n;
            if last {
                break;
            }
        }
        let mut adler = Adler32::new();
        adler.update(&raw);
        assert_eq!(&zlib[pos..pos + 4], &adler.value().to_be_bytes());
        assert_eq!(raw.len(), (w as usize * 3 + 1) * h as usize);
        for (r, row) in raw.chunks_exact(w as usize * 3 + 1).enumerate() {
            assert_eq!(row[0], 0);
            assert_eq!(
                &row[1..],
                &rgb[r * w as usize * 3..(r + 1) * w as usize * 3]
            );
        }
        assert!(encode_png(2, 2, &[0; 11]).is_err());
    }
}
