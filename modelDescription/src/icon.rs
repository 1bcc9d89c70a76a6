//! `model.png`, the icon FMI 2.0 places at the archive root (§2.3: "an
//! optional image file of the model icon"), drawn at build time from the
//! FMU's [`Icon`] and its model name: a 128 x 128 RGBA picture of a
//! coloured tile with a white glyph and the name in a 5 x 7 bitmap font,
//! anti-aliased by 4 x 4 supersampling, written as a PNG with stored
//! (uncompressed) deflate blocks: no image library, and the archive's own
//! deflate compresses it.

use std::f64::consts::FRAC_1_SQRT_2;

/// The glyph an FMU's icon shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Icon {
    /// A vehicle hull with its tail fin (a plant).
    Hull,
    /// A funnel narrowing around a decaying error (a funnel controller).
    Funnel,
    /// A three-bladed propeller (a thruster).
    Propeller,
    /// A dial with its needle (a sensor).
    Gauge,
    /// A transducer with a downward and a forward-down beam (a sonar).
    Beams,
    /// A path at constant height over a wavy seabed (a bottom follower).
    Terrain,
    /// The name only.
    Name,
}

/// Side of the square icon [px].
pub const SIZE: usize = 128;
const SUB: usize = 4;

/// RGB of the tile and of its border, per glyph.
fn colours(icon: Icon) -> ([u8; 3], [u8; 3]) {
    match icon {
        Icon::Hull => ([0x1f, 0x5f, 0x9e], [0x12, 0x3a, 0x61]),
        Icon::Funnel => ([0x2e, 0x7d, 0x4f], [0x1b, 0x4b, 0x2f]),
        Icon::Propeller => ([0xa8, 0x5a, 0x16], [0x66, 0x37, 0x0d]),
        Icon::Gauge => ([0x6a, 0x3d, 0x9a], [0x40, 0x25, 0x5d]),
        Icon::Beams => ([0x0e, 0x7c, 0x86], [0x08, 0x4a, 0x50]),
        Icon::Terrain => ([0x8a, 0x6d, 0x1e], [0x53, 0x41, 0x12]),
        Icon::Name => ([0x55, 0x5b, 0x63], [0x33, 0x37, 0x3c]),
    }
}

/// Whether the point `(x, y)` (unit square, y down) is inside the glyph.
fn glyph(icon: Icon, x: f64, y: f64) -> bool {
    let (cx, cy) = (x - 0.5, y - 0.36);
    match icon {
        Icon::Hull => {
            let hull = (cx / 0.36).powi(2) + (cy / 0.1).powi(2) <= 1.0;
            let fin = (0.15..0.23).contains(&x) && (cy.abs() <= 0.19 - 0.6 * (x - 0.15));
            hull || fin
        }
        Icon::Funnel => {
            let t = (x - 0.12) / 0.76;
            if !(0.0..=1.0).contains(&t) {
                return false;
            }
            let width = 0.035 + 0.19 * (-3.5 * t).exp();
            let error = 0.16 * (-4.0 * t).exp() * (9.0 * t).cos();
            (cy.abs() - width).abs() <= 0.014 || (cy - error).abs() <= 0.014
        }
        Icon::Propeller => {
            let (r, a) = (cx.hypot(cy), cy.atan2(cx));
            let blade = (0..3).any(|k| {
                let d = a - f64::from(k) * 2.0 * std::f64::consts::PI / 3.0;
                let along = r * d.cos();
                let across = r * d.sin();
                along > 0.0 && (along / 0.24 - 0.5).powi(2) + (across / 0.06).powi(2) <= 0.25
            });
            blade || r <= 0.05
        }
        Icon::Gauge => {
            let r = cx.hypot(cy);
            let ring = (0.19..=0.23).contains(&r);
            let (dx, dy) = (FRAC_1_SQRT_2, -FRAC_1_SQRT_2);
            let along = cx * dx + cy * dy;
            let needle = (0.0..=0.17).contains(&along) && (cx * dy - cy * dx).abs() <= 0.015;
            ring || needle || r <= 0.035
        }
        Icon::Beams => {
            // Transducer at (0.5, 0.12) of the square; two wedges of 8 deg
            // half-width, straight down and 45 deg forward (to the right).
            let (dx, dy) = (x - 0.38, y - 0.1);
            let (r, a) = (dx.hypot(dy), dx.atan2(dy));
            let wedge = |axis: f64| (a - axis).abs() <= 0.14 && (0.06..=0.5).contains(&r);
            wedge(0.0) || wedge(std::f64::consts::FRAC_PI_4) || r <= 0.05
        }
        Icon::Terrain => {
            let seabed = 0.5 + 0.07 * (std::f64::consts::TAU * x).sin();
            let bed = y >= seabed && y <= 0.62;
            let path = (y - (seabed - 0.22)).abs() <= 0.018 && (0.1..=0.9).contains(&x);
            bed || path
        }
        Icon::Name => false,
    }
}

/// Inside the rounded tile (radius 0.12) at `(x, y)`; `inset` shrinks it.
fn in_tile(x: f64, y: f64, inset: f64) -> bool {
    let r = 0.12 - inset;
    let qx = ((x - 0.5).abs() - (0.5 - inset - r)).max(0.0);
    let qy = ((y - 0.5).abs() - (0.5 - inset - r)).max(0.0);
    qx.hypot(qy) <= r
}

/// 5 x 7 glyphs of `A`-`Z` (rows top to bottom, bit 4 = left column).
const FONT: [[u8; 7]; 26] = [
    [14, 17, 17, 31, 17, 17, 17],
    [30, 17, 17, 30, 17, 17, 30],
    [14, 17, 16, 16, 16, 17, 14],
    [30, 17, 17, 17, 17, 17, 30],
    [31, 16, 16, 30, 16, 16, 31],
    [31, 16, 16, 30, 16, 16, 16],
    [14, 17, 16, 23, 17, 17, 15],
    [17, 17, 17, 31, 17, 17, 17],
    [14, 4, 4, 4, 4, 4, 14],
    [7, 2, 2, 2, 2, 18, 12],
    [17, 18, 20, 24, 20, 18, 17],
    [16, 16, 16, 16, 16, 16, 31],
    [17, 27, 21, 21, 17, 17, 17],
    [17, 17, 25, 21, 19, 17, 17],
    [14, 17, 17, 17, 17, 17, 14],
    [30, 17, 17, 30, 16, 16, 16],
    [14, 17, 17, 17, 21, 18, 13],
    [30, 17, 17, 30, 20, 18, 17],
    [15, 16, 16, 14, 1, 1, 30],
    [31, 4, 4, 4, 4, 4, 4],
    [17, 17, 17, 17, 17, 17, 14],
    [17, 17, 17, 17, 17, 10, 4],
    [17, 17, 17, 21, 21, 21, 10],
    [17, 17, 10, 4, 10, 17, 17],
    [17, 17, 17, 10, 4, 4, 4],
    [31, 1, 2, 4, 8, 16, 31],
];

/// The label's lines: the model name without a leading `Auv`, split at
/// capitals into lines of at most 9 letters, upper case.
fn label_lines(model_name: &str) -> Vec<String> {
    let name = model_name.strip_prefix("Auv").unwrap_or(model_name);
    let mut words: Vec<String> = Vec::new();
    for c in name.chars().filter(char::is_ascii_alphabetic) {
        match words.last_mut() {
            Some(w) if !c.is_ascii_uppercase() || w.len() < 2 => w.push(c),
            _ => words.push(c.to_string()),
        }
    }
    let mut lines: Vec<String> = Vec::new();
    for w in words {
        match lines.last_mut() {
            Some(l) if l.len() + w.len() <= 9 => l.push_str(&w),
            _ => lines.push(w),
        }
    }
    lines.into_iter().map(|l| l.to_ascii_uppercase()).collect()
}

/// Whether pixel `(px, py)` is lit by the label (2 px per font pixel,
/// lines centred in the lower third).
fn in_label(lines: &[String], px: usize, py: usize) -> bool {
    const SCALE: usize = 2;
    let line_h = 9 * SCALE;
    let top = 122usize.saturating_sub(lines.len() * line_h);
    let Some(row) = py.checked_sub(top) else {
        return false;
    };
    let Some(line) = lines.get(row / line_h) else {
        return false;
    };
    let (gy, width) = ((row % line_h) / SCALE, line.len() * 6 * SCALE);
    let Some(col) = px.checked_sub((SIZE.saturating_sub(width)) / 2) else {
        return false;
    };
    let (ci, gx) = (col / (6 * SCALE), (col % (6 * SCALE)) / SCALE);
    let Some(c) = line.as_bytes().get(ci) else {
        return false;
    };
    gy < 7
        && gx < 5
        && c.is_ascii_uppercase()
        && FONT[usize::from(c - b'A')][gy] >> (4 - gx) & 1 == 1
}

/// The icon's RGBA pixels, row by row.
pub fn pixels(icon: Icon, model_name: &str) -> Vec<u8> {
    let (fill, border) = colours(icon);
    let lines = label_lines(model_name);
    let mut out = Vec::with_capacity(SIZE * SIZE * 4);
    for py in 0..SIZE {
        for px in 0..SIZE {
            let (mut tile, mut inner, mut white) = (0usize, 0usize, 0usize);
            for s in 0..SUB * SUB {
                let x = (px as f64 + (s % SUB) as f64 / SUB as f64 + 0.125) / SIZE as f64;
                let y = (py as f64 + (s / SUB) as f64 / SUB as f64 + 0.125) / SIZE as f64;
                tile += usize::from(in_tile(x, y, 0.0));
                inner += usize::from(in_tile(x, y, 0.025));
                white += usize::from(glyph(icon, x, y));
            }
            let n = (SUB * SUB) as f64;
            let lit = if in_label(&lines, px, py) {
                1.0
            } else {
                white as f64 / n
            };
            let body = inner as f64 / tile.max(1) as f64;
            for k in 0..3 {
                let base =
                    f64::from(border[k]) + body * (f64::from(fill[k]) - f64::from(border[k]));
                out.push((base + lit * (255.0 - base)).round() as u8);
            }
            out.push((255.0 * tile as f64 / n).round() as u8);
        }
    }
    out
}

/// CRC-32 (ISO-HDLC, as PNG chunks use).
pub fn crc32(data: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in data {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 == 1 {
                (crc >> 1) ^ 0xEDB8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

/// Adler-32 (the zlib stream's checksum).
pub fn adler32(data: &[u8]) -> u32 {
    let (mut a, mut b) = (1u32, 0u32);
    for &x in data {
        a = (a + u32::from(x)) % 65521;
        b = (b + a) % 65521;
    }
    (b << 16) | a
}

fn chunk(png: &mut Vec<u8>, kind: &[u8; 4], data: &[u8]) {
    png.extend_from_slice(&u32::try_from(data.len()).unwrap_or(u32::MAX).to_be_bytes());
    let start = png.len();
    png.extend_from_slice(kind);
    png.extend_from_slice(data);
    let crc = crc32(&png[start..]);
    png.extend_from_slice(&crc.to_be_bytes());
}

/// A zlib stream of stored deflate blocks holding `raw`.
fn zlib_stored(raw: &[u8]) -> Vec<u8> {
    let mut z = vec![0x78, 0x01];
    let blocks: Vec<&[u8]> = raw.chunks(65_535).collect();
    for (i, block) in blocks.iter().enumerate() {
        z.push(u8::from(i + 1 == blocks.len()));
        let len = u16::try_from(block.len()).unwrap_or(u16::MAX);
        z.extend_from_slice(&len.to_le_bytes());
        z.extend_from_slice(&(!len).to_le_bytes());
        z.extend_from_slice(block);
    }
    z.extend_from_slice(&adler32(raw).to_be_bytes());
    z
}

/// `model.png` for an FMU with this glyph and model name.
pub fn model_png(icon: Icon, model_name: &str) -> Vec<u8> {
    let rgba = pixels(icon, model_name);
    let mut raw = Vec::with_capacity(SIZE * (SIZE * 4 + 1));
    for row in rgba.chunks(SIZE * 4) {
        raw.push(0); // filter type None
        raw.extend_from_slice(row);
    }
    let side = u32::try_from(SIZE).unwrap_or(0).to_be_bytes();
    let mut ihdr = Vec::with_capacity(13);
    ihdr.extend_from_slice(&side);
    ihdr.extend_from_slice(&side);
    ihdr.extend_from_slice(&[8, 6, 0, 0, 0]); // 8 bit, RGBA, deflate, no filter, no interlace
    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    chunk(&mut png, b"IHDR", &ihdr);
    chunk(&mut png, b"IDAT", &zlib_stored(&raw));
    chunk(&mut png, b"IEND", &[]);
    png
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checksums_match_their_published_check_values() {
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
        assert_eq!(adler32(b"Wikipedia"), 0x11E6_0398);
    }

    #[test]
    fn labels_split_at_capitals_into_short_lines() {
        assert_eq!(label_lines("AuvPlant"), ["PLANT"]);
        assert_eq!(label_lines("AuvDepthSensor"), ["DEPTH", "SENSOR"]);
        assert_eq!(label_lines("AuvController"), ["CONTROLLER"]);
    }

    #[test]
    fn every_glyph_lights_some_pixels_inside_the_tile() {
        for icon in [
            Icon::Hull,
            Icon::Funnel,
            Icon::Propeller,
            Icon::Gauge,
            Icon::Beams,
            Icon::Terrain,
        ] {
            let lit = (0..SIZE * SIZE)
                .filter(|i| {
                    glyph(
                        icon,
                        (i % SIZE) as f64 / SIZE as f64,
                        (i / SIZE) as f64 / SIZE as f64,
                    )
                })
                .count();
            assert!(lit > 200 && lit < SIZE * SIZE / 3, "{icon:?}: {lit}");
        }
    }
}
