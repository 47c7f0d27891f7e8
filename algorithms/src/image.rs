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
        for yy in y..y + h {
            for xx in x..x + w {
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

/// Glyph height of [`draw_text`]'s font, in font pixels (glyphs are 3 wide, plus 1 gap).
pub const FONT_HEIGHT: u32 = 5;

/// The 3 x 5 bitmap of a character (letters drawn as capitals; unknown characters as
/// a filled box), one row per entry, bit 2 = leftmost column.
fn glyph(c: char) -> [u8; 5] {
    match c.to_ascii_lowercase() {
        'a' => [0b010, 0b101, 0b111, 0b101, 0b101],
        'b' => [0b110, 0b101, 0b110, 0b101, 0b110],
        'c' => [0b011, 0b100, 0b100, 0b100, 0b011],
        'd' => [0b110, 0b101, 0b101, 0b101, 0b110],
        'e' => [0b111, 0b100, 0b110, 0b100, 0b111],
        'f' => [0b111, 0b100, 0b110, 0b100, 0b100],
        'g' => [0b011, 0b100, 0b101, 0b101, 0b011],
        'h' => [0b101, 0b101, 0b111, 0b101, 0b101],
        'i' => [0b111, 0b010, 0b010, 0b010, 0b111],
        'j' => [0b001, 0b001, 0b001, 0b101, 0b010],
        'k' => [0b101, 0b101, 0b110, 0b101, 0b101],
        'l' => [0b100, 0b100, 0b100, 0b100, 0b111],
        'm' => [0b101, 0b111, 0b111, 0b101, 0b101],
        'n' => [0b110, 0b101, 0b101, 0b101, 0b101],
        'o' => [0b010, 0b101, 0b101, 0b101, 0b010],
        'p' => [0b110, 0b101, 0b110, 0b100, 0b100],
        'q' => [0b010, 0b101, 0b101, 0b110, 0b011],
        'r' => [0b110, 0b101, 0b110, 0b101, 0b101],
        's' => [0b011, 0b100, 0b010, 0b001, 0b110],
        't' => [0b111, 0b010, 0b010, 0b010, 0b010],
        'u' => [0b101, 0b101, 0b101, 0b101, 0b111],
        'v' => [0b101, 0b101, 0b101, 0b101, 0b010],
        'w' => [0b101, 0b101, 0b111, 0b111, 0b101],
        'x' => [0b101, 0b101, 0b010, 0b101, 0b101],
        'y' => [0b101, 0b101, 0b010, 0b010, 0b010],
        'z' => [0b111, 0b001, 0b010, 0b100, 0b111],
        '0' => [0b111, 0b101, 0b101, 0b101, 0b111],
        '1' => [0b010, 0b110, 0b010, 0b010, 0b111],
        '2' => [0b110, 0b001, 0b010, 0b100, 0b111],
        '3' => [0b110, 0b001, 0b010, 0b001, 0b110],
        '4' => [0b101, 0b101, 0b111, 0b001, 0b001],
        '5' => [0b111, 0b100, 0b110, 0b001, 0b110],
        '6' => [0b011, 0b100, 0b111, 0b101, 0b111],
        '7' => [0b111, 0b001, 0b010, 0b010, 0b010],
        '8' => [0b111, 0b101, 0b111, 0b101, 0b111],
        '9' => [0b111, 0b101, 0b111, 0b001, 0b110],
        '.' => [0b000, 0b000, 0b000, 0b000, 0b010],
        '(' => [0b001, 0b010, 0b010, 0b010, 0b001],
        ')' => [0b100, 0b010, 0b010, 0b010, 0b100],
        '-' => [0b000, 0b000, 0b111, 0b000, 0b000],
        ' ' => [0b000, 0b000, 0b000, 0b000, 0b000],
        '/' => [0b001, 0b001, 0b010, 0b100, 0b100],
        '=' => [0b000, 0b111, 0b000, 0b111, 0b000],
        ',' => [0b000, 0b000, 0b000, 0b010, 0b100],
        _ => [0b111; 5],
    }
}

/// Draws `text` with its top-left corner at `(x, y)` in a tiny 3 x 5 bitmap font, each
/// font pixel a `scale` x `scale` square. Used to label the comparison pictures.
pub fn draw_text(img: &mut RgbaImage, x: i64, y: i64, text: &str, scale: u32, colour: [u8; 4]) {
    let s = i64::from(scale.max(1));
    for (k, c) in text.chars().enumerate() {
        let gx = x + k as i64 * 4 * s;
        for (row, bits) in glyph(c).iter().enumerate() {
            for col in 0..3 {
                if bits & (0b100 >> col) != 0 {
                    img.fill_rect(gx + col * s, y + row as i64 * s, s, s, colour);
                }
            }
        }
    }
}

/// Width in image pixels of `text` drawn by [`draw_text`] at `scale`.
pub fn text_width(text: &str, scale: u32) -> u32 {
    (text.chars().count() as u32 * 4).saturating_sub(1) * scale.max(1)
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

    #[test]
    fn text_is_drawn() {
        let mut img = RgbaImage::new(20, 10, [0, 0, 0, 255]);
        draw_text(&mut img, 1, 1, "l1", 1, [255, 255, 255, 255]);
        // 'l' is a vertical bar in column 0 with a foot: (1,1) lit, (2,1) not.
        assert_eq!(img.get(1, 1), Some([255, 255, 255, 255]));
        assert_eq!(img.get(2, 1), Some([0, 0, 0, 255]));
        assert_eq!(img.get(3, 5), Some([255, 255, 255, 255]));
        assert_eq!(text_width("l1", 2), 14);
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
