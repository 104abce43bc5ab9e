//! Labels on the demo's figures: a built-in 5×7 bitmap font (uppercase
//! letters, digits and a little punctuation), drawn scaled onto RGB8 images,
//! and the small image operations the figures are composed with.

/// One glyph: 7 rows of 5 bits, the top row first, bit 4 the leftmost pixel.
type Glyph = [u8; 7];

/// The classic 5×7 dot-matrix shapes (as on HD44780 character LCDs).
fn glyph(c: char) -> Glyph {
    match c.to_ascii_uppercase() {
        'A' => [0x0E, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11],
        'B' => [0x1E, 0x11, 0x11, 0x1E, 0x11, 0x11, 0x1E],
        'C' => [0x0E, 0x11, 0x10, 0x10, 0x10, 0x11, 0x0E],
        'D' => [0x1C, 0x12, 0x11, 0x11, 0x11, 0x12, 0x1C],
        'E' => [0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x1F],
        'F' => [0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x10],
        'G' => [0x0E, 0x11, 0x10, 0x17, 0x11, 0x11, 0x0F],
        'H' => [0x11, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11],
        'I' => [0x0E, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0E],
        'J' => [0x07, 0x02, 0x02, 0x02, 0x02, 0x12, 0x0C],
        'K' => [0x11, 0x12, 0x14, 0x18, 0x14, 0x12, 0x11],
        'L' => [0x10, 0x10, 0x10, 0x10, 0x10, 0x10, 0x1F],
        'M' => [0x11, 0x1B, 0x15, 0x15, 0x11, 0x11, 0x11],
        'N' => [0x11, 0x11, 0x19, 0x15, 0x13, 0x11, 0x11],
        'O' => [0x0E, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E],
        'P' => [0x1E, 0x11, 0x11, 0x1E, 0x10, 0x10, 0x10],
        'Q' => [0x0E, 0x11, 0x11, 0x11, 0x15, 0x12, 0x0D],
        'R' => [0x1E, 0x11, 0x11, 0x1E, 0x14, 0x12, 0x11],
        'S' => [0x0F, 0x10, 0x10, 0x0E, 0x01, 0x01, 0x1E],
        'T' => [0x1F, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04],
        'U' => [0x11, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E],
        'V' => [0x11, 0x11, 0x11, 0x11, 0x11, 0x0A, 0x04],
        'W' => [0x11, 0x11, 0x11, 0x15, 0x15, 0x15, 0x0A],
        'X' => [0x11, 0x11, 0x0A, 0x04, 0x0A, 0x11, 0x11],
        'Y' => [0x11, 0x11, 0x11, 0x0A, 0x04, 0x04, 0x04],
        'Z' => [0x1F, 0x01, 0x02, 0x04, 0x08, 0x10, 0x1F],
        '0' => [0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E],
        '1' => [0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E],
        '2' => [0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F],
        '3' => [0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E],
        '4' => [0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02],
        '5' => [0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E],
        '6' => [0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E],
        '7' => [0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08],
        '8' => [0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E],
        '9' => [0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C],
        '+' => [0x00, 0x04, 0x04, 0x1F, 0x04, 0x04, 0x00],
        '-' => [0x00, 0x00, 0x00, 0x1F, 0x00, 0x00, 0x00],
        '(' => [0x02, 0x04, 0x08, 0x08, 0x08, 0x04, 0x02],
        ')' => [0x08, 0x04, 0x02, 0x02, 0x02, 0x04, 0x08],
        '.' => [0x00, 0x00, 0x00, 0x00, 0x00, 0x0C, 0x0C],
        ',' => [0x00, 0x00, 0x00, 0x00, 0x0C, 0x04, 0x08],
        ':' => [0x00, 0x0C, 0x0C, 0x00, 0x0C, 0x0C, 0x00],
        '/' => [0x00, 0x01, 0x02, 0x04, 0x08, 0x10, 0x00],
        '=' => [0x00, 0x00, 0x1F, 0x00, 0x1F, 0x00, 0x00],
        '%' => [0x18, 0x19, 0x02, 0x04, 0x08, 0x13, 0x03],
        'x' | '×' => [0x00, 0x11, 0x0A, 0x04, 0x0A, 0x11, 0x00],
        _ => [0; 7],
    }
}

/// An RGB8 image, row 0 at the top.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Rgb8 {
    pub width: usize,
    pub height: usize,
    pub pixels: Vec<u8>,
}

impl Rgb8 {
    pub fn new(width: usize, height: usize, fill: [u8; 3]) -> Rgb8 {
        Rgb8 { width, height, pixels: fill.repeat(width * height) }
    }

    pub fn from_pixels(width: u32, height: u32, pixels: &[u8]) -> Rgb8 {
        Rgb8 { width: width as usize, height: height as usize, pixels: pixels.to_vec() }
    }

    pub fn get(&self, x: usize, y: usize) -> [u8; 3] {
        let i = (y * self.width + x) * 3;
        [self.pixels[i], self.pixels[i + 1], self.pixels[i + 2]]
    }

    fn set(&mut self, x: usize, y: usize, c: [u8; 3]) {
        if x < self.width && y < self.height {
            let i = (y * self.width + x) * 3;
            self.pixels[i..i + 3].copy_from_slice(&c);
        }
    }

    pub fn fill_rect(&mut self, x: usize, y: usize, w: usize, h: usize, c: [u8; 3]) {
        for yy in y..(y + h).min(self.height) {
            for xx in x..(x + w).min(self.width) {
                self.set(xx, yy, c);
            }
        }
    }

    /// A rectangle's outline, `t` pixels thick.
    pub fn outline(&mut self, x: usize, y: usize, w: usize, h: usize, t: usize, c: [u8; 3]) {
        self.fill_rect(x, y, w, t, c);
        self.fill_rect(x, (y + h).saturating_sub(t), w, t, c);
        self.fill_rect(x, y, t, h, c);
        self.fill_rect((x + w).saturating_sub(t), y, t, h, c);
    }

    /// Copies `src` with its top-left corner at (x, y).
    pub fn blit(&mut self, src: &Rgb8, x: usize, y: usize) {
        for sy in 0..src.height {
            for sx in 0..src.width {
                self.set(x + sx, y + sy, src.get(sx, sy));
            }
        }
    }

    /// The rectangle (x, y, w, h) enlarged `k` times, nearest neighbour (so
    /// the pixels themselves show).
    pub fn magnified(&self, x: usize, y: usize, w: usize, h: usize, k: usize) -> Rgb8 {
        let mut out = Rgb8::new(w * k, h * k, [0, 0, 0]);
        for oy in 0..h * k {
            for ox in 0..w * k {
                let (sx, sy) = ((x + ox / k).min(self.width - 1), (y + oy / k).min(self.height - 1));
                out.set(ox, oy, self.get(sx, sy));
            }
        }
        out
    }
}

/// Width in pixels of `text` drawn at `scale` (5 columns and a gap per glyph).
pub fn text_width(text: &str, scale: usize) -> usize {
    (text.chars().count() * 6).saturating_sub(1) * scale
}

/// Height in pixels of a line drawn at `scale`.
pub fn text_height(scale: usize) -> usize {
    7 * scale
}

/// Draws `text` with its top-left corner at (x, y), each font pixel a
/// `scale`×`scale` square.
pub fn draw_text(img: &mut Rgb8, x: usize, y: usize, text: &str, scale: usize, color: [u8; 3]) {
    for (i, c) in text.chars().enumerate() {
        let rows = glyph(c);
        for (r, bits) in rows.iter().enumerate() {
            for col in 0..5 {
                if bits & (0x10 >> col) != 0 {
                    img.fill_rect(x + (i * 6 + col) * scale, y + r * scale, scale, scale, color);
                }
            }
        }
    }
}

/// A label on a dark box, readable over any picture, with its top-left at (x, y).
pub fn draw_label(img: &mut Rgb8, x: usize, y: usize, text: &str, scale: usize) {
    let pad = 2 * scale;
    img.fill_rect(x, y, text_width(text, scale) + 2 * pad, text_height(scale) + 2 * pad, [20, 20, 24]);
    draw_text(img, x + pad, y + pad, text, scale, [250, 250, 250]);
}

/// A label centred on column `cx`.
pub fn draw_label_centred(img: &mut Rgb8, cx: usize, y: usize, text: &str, scale: usize) {
    let w = text_width(text, scale) + 4 * scale;
    draw_label(img, cx.saturating_sub(w / 2), y, text, scale);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn glyphs_draw_their_bits_at_scale() {
        let mut img = Rgb8::new(20, 10, [0, 0, 0]);
        draw_text(&mut img, 1, 1, "T", 2, [255, 255, 255]);
        // T: the top row is full (10 pixels wide at scale 2), the stem is column 2.
        assert!((1..11).all(|x| img.get(x, 1) == [255, 255, 255] && img.get(x, 2) == [255, 255, 255]));
        assert_eq!(img.get(11, 1), [0, 0, 0]);
        assert_eq!(img.get(5, 9), [255, 255, 255]);
        assert_eq!(img.get(1, 5), [0, 0, 0]);
        assert_eq!(text_width("AB", 1), 11);
    }

    #[test]
    fn every_label_character_has_a_glyph() {
        for c in "ABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789+-().,:/=%".chars() {
            assert!(glyph(c).iter().any(|&r| r != 0), "{c}");
            assert!(glyph(c).iter().all(|&r| r < 32), "{c}");
        }
    }

    #[test]
    fn magnified_repeats_each_pixel() {
        let mut img = Rgb8::new(4, 4, [0, 0, 0]);
        img.set(1, 2, [9, 8, 7]);
        let m = img.magnified(1, 2, 2, 2, 3);
        assert_eq!((m.width, m.height), (6, 6));
        assert!((0..3).all(|y| (0..3).all(|x| m.get(x, y) == [9, 8, 7])));
        assert_eq!(m.get(3, 0), [0, 0, 0]);
    }
}
