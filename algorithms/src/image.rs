//! A minimal RGBA8 image buffer, so the crate can return pictures without depending on
//! an image library. The samples hand [`RgbaImage::data`] to their PNG writer.

/// An 8-bit RGBA image stored row by row, top row first, 4 bytes per pixel.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RgbaImage {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height * 4` bytes: R, G, B, A for each pixel, rows top to bottom.
    pub data: Vec<u8>,
}

impl RgbaImage {
    /// A new image filled with one colour.
    pub fn new(width: u32, height: u32, fill: [u8; 4]) -> Self {
        let mut data = Vec::with_capacity(width as usize * height as usize * 4);
        for _ in 0..(width as usize * height as usize) {
            data.extend_from_slice(&fill);
        }
        Self {
            width,
            height,
            data,
        }
    }

    /// The colour at `(x, y)`, or `None` outside the image.
    pub fn get(&self, x: i64, y: i64) -> Option<[u8; 4]> {
        let i = self.index(x, y)?;
        Some([
            self.data[i],
            self.data[i + 1],
            self.data[i + 2],
            self.data[i + 3],
        ])
    }

    /// Sets `(x, y)` to `colour`; writes outside the image are ignored, which lets the
    /// drawing code clip by simply trying.
    pub fn put(&mut self, x: i64, y: i64, colour: [u8; 4]) {
        if let Some(i) = self.index(x, y) {
            self.data[i..i + 4].copy_from_slice(&colour);
        }
    }

    /// Blends `colour` over `(x, y)` with opacity `alpha` in `[0, 1]` (ignored outside).
    pub fn blend(&mut self, x: i64, y: i64, colour: [u8; 3], alpha: f64) {
        let a = alpha.clamp(0.0, 1.0);
        if let Some(i) = self.index(x, y) {
            for (c, &src) in colour.iter().enumerate() {
                let dst = f64::from(self.data[i + c]);
                self.data[i + c] = (dst + (f64::from(src) - dst) * a).round() as u8;
            }
            self.data[i + 3] = 255;
        }
    }

    /// Fills the axis-aligned rectangle `[x, x+w) x [y, y+h)` (clipped to the image).
    pub fn fill_rect(&mut self, x: i64, y: i64, w: i64, h: i64, colour: [u8; 4]) {
        let (x0, y0) = (x.max(0), y.max(0));
        let x1 = x.saturating_add(w).min(i64::from(self.width));
        let y1 = y.saturating_add(h).min(i64::from(self.height));
        for yy in y0..y1 {
            for xx in x0..x1 {
                self.put(xx, yy, colour);
            }
        }
    }

    fn index(&self, x: i64, y: i64) -> Option<usize> {
        if x < 0 || y < 0 || x >= i64::from(self.width) || y >= i64::from(self.height) {
            return None;
        }
        Some((y as usize * self.width as usize + x as usize) * 4)
    }
}

/// The largest integer zoom at which a grid of `cols` x `rows` cells, drawn with one
/// extra pixel for the closing grid line, fits in `max_w` x `max_h`; at least 1 (so a
/// grid too big to fit is drawn at zoom 1 and is larger than asked).
pub fn fit_zoom(cols: u32, rows: u32, max_w: u32, max_h: u32) -> u32 {
    let zw = max_w.saturating_sub(1) / cols.max(1);
    let zh = max_h.saturating_sub(1) / rows.max(1);
    zw.min(zh).max(1)
}

/// Glyph height of [`draw_text`]'s font, in font pixels.
pub const FONT_HEIGHT: u32 = 8;
/// Horizontal distance from one glyph of [`draw_text`] to the next, in font pixels (the
/// glyphs are 8 x 8 cells whose blank columns space the letters).
pub const FONT_ADVANCE: u32 = 8;

/// The 8 x 8 bitmap of a character: the public-domain IBM-PC-style glyphs of the
/// [`font8x8`] crate for printable ASCII, one byte per row, top row first, bit 0 the
/// leftmost column. Anything else (non-ASCII, control characters) is drawn as `?`.
fn glyph(c: char) -> [u8; 8] {
    let code = if c == ' ' || c.is_ascii_graphic() {
        c as usize
    } else {
        usize::from(b'?')
    };
    font8x8::legacy::BASIC_LEGACY[code]
}

/// Draws `text` with its top-left corner at `(x, y)` in an 8 x 8 bitmap font (from the
/// [`font8x8`] crate), each font pixel a `scale` x `scale` square (`scale` 0 counts as 1),
/// so the letters stay crisp at any integer size. One line only: a newline is drawn as
/// `?`. Only the glyphs' set pixels are written (the background shows through), and
/// pixels outside the image are skipped, so text running off an edge is clipped.
///
/// ```
/// use algorithms::image::{draw_text, text_width, RgbaImage, FONT_HEIGHT};
/// let mut img = RgbaImage::new(64, 12, [0, 0, 0, 255]);
/// draw_text(&mut img, 2, 2, "Hi", 1, [255, 255, 255, 255]);
/// assert_eq!(text_width("Hi", 1), 16);
/// assert_eq!(FONT_HEIGHT, 8);
/// ```
pub fn draw_text(img: &mut RgbaImage, x: i64, y: i64, text: &str, scale: u32, colour: [u8; 4]) {
    let s = i64::from(scale.max(1));
    let advance = i64::from(FONT_ADVANCE) * s;
    let (w, h) = (i64::from(img.width), i64::from(img.height));
    for (k, c) in text.chars().enumerate() {
        let gx = x + k as i64 * advance;
        if gx >= w || y >= h {
            break; // everything further right (or below) is off the image
        }
        if gx + advance <= 0 || y + i64::from(FONT_HEIGHT) * s <= 0 {
            continue;
        }
        for (row, bits) in glyph(c).iter().enumerate() {
            for col in 0..8 {
                if bits & (1 << col) != 0 {
                    img.fill_rect(gx + col * s, y + row as i64 * s, s, s, colour);
                }
            }
        }
    }
}

/// Width in image pixels that [`draw_text`] advances over for `text` at `scale`
/// ([`FONT_ADVANCE`] per character, the last glyph's blank column included).
pub fn text_width(text: &str, scale: u32) -> u32 {
    (text.chars().count() as u32)
        .saturating_mul(FONT_ADVANCE)
        .saturating_mul(scale.max(1))
}

/// Colour of the grid lines in the zoomed pixel-grid pictures.
pub(crate) const GRID: [u8; 4] = [200, 200, 200, 255];
/// Background of the zoomed pictures.
pub(crate) const PAPER: [u8; 4] = [255, 255, 255, 255];

/// Draws a zoomed pixel grid: every cell `zoom` by `zoom` image pixels, `on(x, y)` cells
/// filled with `ink`, grid lines between cells. Shared by the line and polygon pictures.
pub(crate) fn zoomed_grid(
    cols: u32,
    rows: u32,
    zoom: u32,
    ink: [u8; 4],
    on: impl Fn(i32, i32) -> bool,
) -> RgbaImage {
    let z = i64::from(zoom.max(1));
    let mut img = RgbaImage::new(cols * zoom.max(1) + 1, rows * zoom.max(1) + 1, PAPER);
    for row in 0..i64::from(rows) {
        for col in 0..i64::from(cols) {
            if on(col as i32, row as i32) {
                img.fill_rect(col * z, row * z, z, z, ink);
            }
        }
    }
    let (w, h) = (i64::from(img.width), i64::from(img.height));
    for k in 0..=i64::from(cols) {
        img.fill_rect(k * z, 0, 1, h, GRID);
    }
    for k in 0..=i64::from(rows) {
        img.fill_rect(0, k * z, w, 1, GRID);
    }
    img
}

/// Draws the ideal segment between two points given in *grid* coordinates (pixel units,
/// so a pixel centre is `x + 0.5`) over a picture made by [`zoomed_grid`], as a thin
/// antialiased line: each image pixel is blended by its distance to the segment.
pub(crate) fn overlay_segment(
    img: &mut RgbaImage,
    zoom: u32,
    a: (f64, f64),
    b: (f64, f64),
    colour: [u8; 3],
) {
    let z = f64::from(zoom.max(1));
    let (ax, ay, bx, by) = (a.0 * z, a.1 * z, b.0 * z, b.1 * z);
    let (minx, maxx) = (ax.min(bx).floor() as i64 - 2, ax.max(bx).ceil() as i64 + 2);
    let (miny, maxy) = (ay.min(by).floor() as i64 - 2, ay.max(by).ceil() as i64 + 2);
    let (dx, dy) = (bx - ax, by - ay);
    let len2 = dx * dx + dy * dy;
    for y in miny..=maxy {
        for x in minx..=maxx {
            let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
            // Closest point on the segment, then a soft 1-pixel-wide falloff.
            let t = if len2 > 0.0 {
                (((px - ax) * dx + (py - ay) * dy) / len2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let d = ((px - ax - t * dx).powi(2) + (py - ay - t * dy).powi(2)).sqrt();
            let alpha = (1.5 - d).clamp(0.0, 1.0);
            if alpha > 0.0 {
                img.blend(x, y, colour, alpha);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn put_get_and_clip() {
        let mut img = RgbaImage::new(2, 3, [1, 2, 3, 4]);
        assert_eq!(img.data.len(), 24);
        img.put(1, 2, [9, 9, 9, 9]);
        img.put(5, 5, [7, 7, 7, 7]); // ignored
        assert_eq!(img.get(1, 2), Some([9, 9, 9, 9]));
        assert_eq!(img.get(0, 0), Some([1, 2, 3, 4]));
        assert_eq!(img.get(2, 0), None);
    }

    /// The pixels `draw_text` lit, as rows of `#` and `.`.
    fn picture(img: &RgbaImage) -> Vec<String> {
        (0..i64::from(img.height))
            .map(|y| {
                (0..i64::from(img.width))
                    .map(|x| if img.get(x, y) == Some(INK) { '#' } else { '.' })
                    .collect()
            })
            .collect()
    }

    const INK: [u8; 4] = [255, 255, 255, 255];
    const BLACK: [u8; 4] = [0, 0, 0, 255];

    #[test]
    fn a_glyph_lights_the_expected_pixels() {
        // font8x8's 'T': a bar 6 wide on top, a stem 2 wide below it, last row blank.
        let mut img = RgbaImage::new(8, 8, BLACK);
        draw_text(&mut img, 0, 0, "T", 1, INK);
        assert_eq!(
            picture(&img),
            [
                "######..", "#.##.#..", "..##....", "..##....", "..##....", "..##....", ".####...",
                "........",
            ]
        );
        // Scale 2: every font pixel becomes a 2 x 2 square; offset by (3, 1).
        let mut big = RgbaImage::new(20, 20, BLACK);
        draw_text(&mut big, 3, 1, "T", 2, INK);
        for (y, row) in picture(&img).iter().enumerate() {
            for (x, ch) in row.chars().enumerate() {
                let lit = ch == '#';
                for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                    let (px, py) = (3 + 2 * x as i64 + dx, 1 + 2 * y as i64 + dy);
                    assert_eq!(big.get(px, py) == Some(INK), lit, "({px},{py})");
                }
            }
        }
        // Nothing outside the scaled glyph's cell.
        assert_eq!(big.get(2, 1), Some(BLACK));
        assert_eq!(big.get(3, 0), Some(BLACK));
    }

    #[test]
    fn glyphs_advance_and_space_is_blank() {
        let mut img = RgbaImage::new(24, 8, BLACK);
        draw_text(&mut img, 0, 0, "T T", 1, INK);
        let rows = picture(&img);
        assert_eq!(&rows[0][..8], "######..");
        assert_eq!(&rows[0][8..16], "........");
        assert_eq!(&rows[0][16..], "######..");
        assert_eq!(text_width("T T", 1), 24);
        assert_eq!(text_width("l1", 2), 32);
        assert_eq!(text_width("", 3), 0);
        // Characters outside printable ASCII are drawn as '?'.
        let (mut a, mut b) = (RgbaImage::new(8, 8, BLACK), RgbaImage::new(8, 8, BLACK));
        draw_text(&mut a, 0, 0, "\u{e9}", 1, INK);
        draw_text(&mut b, 0, 0, "?", 1, INK);
        assert_eq!(a, b);
    }

    #[test]
    fn text_is_clipped_at_the_edges() {
        // Running off the right and bottom edges, and starting left of and above the
        // image: no panic, and the visible part is the same glyph shifted.
        let mut img = RgbaImage::new(10, 6, BLACK);
        draw_text(&mut img, 5, 3, "TTTTTTTTTTTT", 3, INK);
        draw_text(&mut img, -4, -2, "T", 1, INK);
        draw_text(&mut img, i64::MIN / 4, i64::MAX / 4, "T", u32::MAX, INK);
        let rows = picture(&img);
        // The 'T' at (-4, -2) shows only glyph rows 2..8, columns 4..8: row 6,
        // ".####...", lights image column 0 of row 4.
        assert_eq!(&rows[4][..5], "#....");
        // The scaled 'T' at (5, 3): its top bar starts at column 5, row 3.
        assert_eq!(&rows[3][5..], "#####");
        assert_eq!(&rows[0], "..........");
    }

    #[test]
    fn fit_zoom_fits() {
        assert_eq!(fit_zoom(8, 5, 1280, 720), 143);
        assert_eq!(fit_zoom(8, 5, 65, 100), 8);
        assert_eq!(fit_zoom(5000, 5, 100, 100), 1);
    }

    #[test]
    fn zoomed_grid_has_expected_size() {
        let img = zoomed_grid(3, 2, 4, [0, 0, 0, 255], |x, y| x == 1 && y == 1);
        assert_eq!((img.width, img.height), (13, 9));
        assert_eq!(img.get(6, 6), Some([0, 0, 0, 255]));
        assert_eq!(img.get(2, 2), Some(PAPER));
        assert_eq!(img.get(0, 2), Some(GRID));
    }
}
