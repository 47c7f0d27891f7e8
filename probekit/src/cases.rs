//! Seeded generators of triangle sets that stress the rasterisation rules: shared edges
//! (the fill rule), snapping ties, slivers, sub-pixel triangles, clipping against every
//! plane, huge and zero-area triangles. Every family mixes both windings.
//!
//! Generators work in pixel coordinates of the target and convert to clip space, so the
//! same case means the same geometry relative to the pixel grid at any size.

use crate::scene::{Rect, Triangle, Viewport};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A generated case: triangles plus the viewport and scissor to draw them with.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    /// The triangles, in draw order.
    pub triangles: Vec<Triangle>,
    /// Viewport (`None`: the full target).
    pub viewport: Option<Viewport>,
    /// Scissor (`None`: the full target).
    pub scissor: Option<Rect>,
}

impl Case {
    /// The pixels of a `width` x `height` target that a triangle can reach, row-major,
    /// by lavapipe's rules (`shared/docs/lavapipe-rules.md`, `docs/lavapipe-findings.md`
    /// finding 3), written out here rather than taken from the reference:
    /// - the viewport rounded to whole pixels as llvmpipe rounds it, in f32: first
    ///   column `(int)(x0 + 0.499)`, last column `(int)(2 * scale + x0 - 0.501)`
    ///   inclusive (an edge at `k + 0.5` rounds down, unlike `f32::round`), the same
    ///   for rows;
    /// - the scissor and the target;
    /// - under 4x MSAA, llvmpipe's scissor leak: samples with an offset above 127/256 in
    ///   the column left of (row above) the draw region pass when that edge is not on a
    ///   64-pixel tile boundary, so that column (row) is reachable too. The Vulkan
    ///   specification discards them: these are lavapipe's fragments outside the scissor.
    pub fn drawable_mask(&self, width: u32, height: u32, msaa4: bool) -> Vec<bool> {
        let (mut x0, mut y0, mut x1, mut y1) = (0i64, 0i64, width as i64, height as i64);
        if let Some(v) = self.viewport {
            let (sx, sy) = (v.width * 0.5, (v.height * 0.5).abs());
            let (tx, ty) = (v.x + v.width * 0.5, v.y + v.height * 0.5);
            let (vx0, vy0) = (tx - sx, ty - sy);
            x0 = x0.max((vx0 + 0.499) as i64);
            y0 = y0.max((vy0 + 0.499) as i64);
            x1 = x1.min((sx * 2.0 + vx0 - 0.501) as i64 + 1);
            y1 = y1.min((sy * 2.0 + vy0 - 0.501) as i64 + 1);
        }
        if let Some(s) = self.scissor {
            x0 = x0.max(s.x as i64);
            y0 = y0.max(s.y as i64);
            x1 = x1.min(s.x as i64 + s.width as i64);
            y1 = y1.min(s.y as i64 + s.height as i64);
        }
        let mut mask = vec![false; width as usize * height as usize];
        if x1 <= x0 || y1 <= y0 {
            return mask;
        }
        let leak = |e: i64| msaa4 && e > 0 && e % 64 != 0;
        let (lx0, ly0) = (x0 - leak(x0) as i64, y0 - leak(y0) as i64);
        for y in ly0..y1 {
            for x in lx0..x1 {
                mask[(y * width as i64 + x) as usize] = true;
            }
        }
        mask
    }

    /// How many pixels [`Case::drawable_mask`] holds.
    pub fn drawable_pixels(&self, width: u32, height: u32, msaa4: bool) -> u64 {
        self.drawable_mask(width, height, msaa4)
            .iter()
            .filter(|&&d| d)
            .count() as u64
    }
}

/// One family of cases.
struct Family {
    name: &'static str,
    about: &'static str,
    generate: fn(&mut Gen) -> Case,
}

const FAMILIES: &[Family] = &[
    Family { name: "soup", about: "random triangles of every size, half on a 1/512-pixel grid (snapping ties)", generate: soup },
    Family { name: "mesh", about: "jittered grid meshes with shared edges and vertices, some with perspective w", generate: mesh },
    Family { name: "fan", about: "closed triangle fans around a shared centre", generate: fan },
    Family { name: "sliver", about: "long thin triangles, some exactly axis-aligned", generate: sliver },
    Family { name: "subpixel", about: "triangles under a pixel, placed at pixel centres and sample positions", generate: subpixel },
    Family { name: "clip", about: "triangles crossing each viewport edge and the near/far planes (w in 0.5..3)", generate: clip },
    Family { name: "huge", about: "triangles far larger than the target (clipped, no guard band)", generate: huge },
    Family { name: "degenerate", about: "zero-area triangles (repeated and collinear vertices) mixed with tiny ones", generate: degenerate },
    Family {
        name: "viewport",
        about: "random triangles through an offset sub-viewport and a scissor off the 64-pixel tile grid",
        generate: viewport,
    },
];

/// The case family names, in a fixed order.
pub fn list() -> Vec<&'static str> {
    FAMILIES.iter().map(|f| f.name).collect()
}

/// A one-line description of family `name`.
pub fn describe(name: &str) -> Option<&'static str> {
    FAMILIES.iter().find(|f| f.name == name).map(|f| f.about)
}

/// Generates `count` triangles of family `name` for a `width` x `height` target;
/// `None` for an unknown family. The same arguments always give the same case.
pub fn generate(name: &str, seed: u64, count: usize, width: u32, height: u32) -> Option<Case> {
    let family = FAMILIES.iter().find(|f| f.name == name)?;
    // Mix the family into the seed so that families with the same seed differ.
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in name.bytes() {
        h = (h ^ b as u64).wrapping_mul(0x0100_0000_01b3);
    }
    let mut g = Gen {
        rng: ChaCha8Rng::seed_from_u64(seed ^ h),
        count,
        width: width.max(1) as f32,
        height: height.max(1) as f32,
        out: Vec::with_capacity(count),
    };
    let mut case = (family.generate)(&mut g);
    case.triangles.truncate(count);
    Some(case)
}

/// Generator state: the random stream, the target and the triangles so far.
struct Gen {
    rng: ChaCha8Rng,
    count: usize,
    width: f32,
    height: f32,
    out: Vec<Triangle>,
}

/// A vertex in pixel coordinates with its depth (0..1) and clip w.
#[derive(Debug, Clone, Copy)]
struct PixelVertex {
    x: f32,
    y: f32,
    z: f32,
    w: f32,
}

impl Gen {
    fn full(&self) -> bool {
        self.out.len() >= self.count
    }

    fn color(&mut self) -> [f32; 4] {
        [
            self.rng.gen(),
            self.rng.gen(),
            self.rng.gen(),
            self.rng.gen_range(0.25..=1.0),
        ]
    }

    fn depth(&mut self) -> f32 {
        self.rng.gen_range(0.02..0.98)
    }

    /// A vertex at pixel position `(x, y)` with random depth and w = 1.
    fn at(&mut self, x: f32, y: f32) -> PixelVertex {
        let z = self.depth();
        PixelVertex { x, y, z, w: 1.0 }
    }

    /// Clip-space position of a pixel-space vertex (full-target viewport, depth 0..1).
    fn clip(&self, v: PixelVertex) -> [f32; 4] {
        let nx = v.x / self.width * 2.0 - 1.0;
        let ny = v.y / self.height * 2.0 - 1.0;
        [nx * v.w, ny * v.w, v.z * v.w, v.w]
    }

    /// Appends a triangle with random vertex colours, flipping the winding half the time.
    fn push(&mut self, a: PixelVertex, b: PixelVertex, c: PixelVertex) {
        let p = [self.clip(a), self.clip(b), self.clip(c)];
        self.push_clip(p);
    }

    /// Appends a clip-space triangle with random vertex colours and random winding.
    fn push_clip(&mut self, mut p: [[f32; 4]; 3]) {
        if self.full() {
            return;
        }
        if self.rng.gen_bool(0.5) {
            p.swap(1, 2);
        }
        // Rotate the vertex order too: which vertex comes first matters to clipping
        // (the polygon walk) and to the provoking vertex.
        p.rotate_left(self.rng.gen_range(0..3));
        let colors = [self.color(), self.color(), self.color()];
        self.out.push(Triangle {
            positions: p,
            colors,
        });
    }

    fn finish(&mut self) -> Case {
        Case {
            triangles: std::mem::take(&mut self.out),
            viewport: None,
            scissor: None,
        }
    }

    /// A random point in the target, extended by `margin` pixels on each side.
    fn point(&mut self, margin: f32) -> (f32, f32) {
        (
            self.rng.gen_range(-margin..self.width + margin),
            self.rng.gen_range(-margin..self.height + margin),
        )
    }

    /// Rounds to a 1/512-pixel grid so that some snaps land exactly on ties.
    fn grid512(v: f32) -> f32 {
        (v * 512.0).round() / 512.0
    }
}

fn soup(g: &mut Gen) -> Case {
    while !g.full() {
        let (cx, cy) = g.point(0.0);
        let size =
            (g.rng.gen_range(0.0f32..1.0) * (g.width.max(g.height) / 2.0).ln()).exp() * 0.5 + 0.25;
        let tie = g.rng.gen_bool(0.5);
        let mut v = [g.at(0.0, 0.0); 3];
        for vk in &mut v {
            let mut x = cx + g.rng.gen_range(-1.0f32..1.0) * size;
            let mut y = cy + g.rng.gen_range(-1.0f32..1.0) * size;
            if tie {
                x = Gen::grid512(x);
                y = Gen::grid512(y);
            }
            *vk = g.at(x, y);
        }
        g.push(v[0], v[1], v[2]);
    }
    g.finish()
}

fn mesh(g: &mut Gen) -> Case {
    while !g.full() {
        // Roughly 256..4096 triangles per mesh, over a random sub-rectangle.
        let remaining = (g.count - g.out.len()).clamp(8, 4096);
        let cells = remaining / 2;
        let cols = ((cells as f32).sqrt() * g.rng.gen_range(0.6f32..1.6)).max(1.0) as usize;
        let rows = (cells / cols).max(1);
        let x0 = g.rng.gen_range(-0.05 * g.width..0.3 * g.width);
        let y0 = g.rng.gen_range(-0.05 * g.height..0.3 * g.height);
        let x1 = g.rng.gen_range(0.7 * g.width..1.05 * g.width);
        let y1 = g.rng.gen_range(0.7 * g.height..1.05 * g.height);
        let (cw, ch) = ((x1 - x0) / cols as f32, (y1 - y0) / rows as f32);
        let perspective = g.rng.gen_bool(0.5);
        let tie = g.rng.gen_bool(0.3);
        let mut verts = Vec::with_capacity((cols + 1) * (rows + 1));
        for j in 0..=rows {
            for i in 0..=cols {
                let mut x = x0 + i as f32 * cw;
                let mut y = y0 + j as f32 * ch;
                // Jitter interior vertices only, so the outline stays a rectangle.
                if i > 0 && i < cols {
                    x += g.rng.gen_range(-0.45f32..0.45) * cw;
                }
                if j > 0 && j < rows {
                    y += g.rng.gen_range(-0.45f32..0.45) * ch;
                }
                if tie {
                    x = Gen::grid512(x);
                    y = Gen::grid512(y);
                }
                let mut v = g.at(x, y);
                if perspective {
                    v.w = g.rng.gen_range(0.5..3.0);
                }
                // Shared vertices must be bit-identical in clip space for watertightness.
                verts.push(g.clip(v));
            }
        }
        let idx = |i: usize, j: usize| j * (cols + 1) + i;
        for j in 0..rows {
            for i in 0..cols {
                let (a, b, c, d) = (
                    verts[idx(i, j)],
                    verts[idx(i + 1, j)],
                    verts[idx(i, j + 1)],
                    verts[idx(i + 1, j + 1)],
                );
                if g.rng.gen_bool(0.5) {
                    g.push_clip([a, b, d]);
                    g.push_clip([a, d, c]);
                } else {
                    g.push_clip([a, b, c]);
                    g.push_clip([b, d, c]);
                }
            }
        }
    }
    g.finish()
}

fn fan(g: &mut Gen) -> Case {
    while !g.full() {
        let (cx, cy) = g.point(0.0);
        let radius = g.rng.gen_range(1.0..g.width.min(g.height) * 0.4);
        let spokes = g.rng.gen_range(3..48);
        let centre = g.at(cx, cy);
        let centre = g.clip(centre);
        let phase: f32 = g.rng.gen_range(0.0..std::f32::consts::TAU);
        let rim: Vec<[f32; 4]> = (0..spokes)
            .map(|k| {
                let a = phase + k as f32 / spokes as f32 * std::f32::consts::TAU;
                let r = radius * g.rng.gen_range(0.6f32..1.0);
                let v = g.at(cx + r * a.cos(), cy + r * a.sin());
                g.clip(v)
            })
            .collect();
        for k in 0..spokes {
            g.push_clip([centre, rim[k], rim[(k + 1) % spokes]]);
        }
    }
    g.finish()
}

fn sliver(g: &mut Gen) -> Case {
    while !g.full() {
        let (ax, ay) = g.point(0.0);
        let (mut bx, mut by) = g.point(0.0);
        match g.rng.gen_range(0..4) {
            0 => by = ay, // horizontal
            1 => bx = ax, // vertical
            _ => {}
        }
        let t: f32 = g.rng.gen_range(0.0..1.0);
        let (dx, dy) = (bx - ax, by - ay);
        let len = (dx * dx + dy * dy).sqrt().max(1e-3);
        let thickness =
            (g.rng.gen_range(-7.0f32..0.0)).exp2() * if g.rng.gen_bool(0.5) { 1.0 } else { -1.0 };
        let (nx, ny) = (-dy / len * thickness, dx / len * thickness);
        let a = g.at(ax, ay);
        let b = g.at(bx, by);
        let c = g.at(ax + dx * t + nx, ay + dy * t + ny);
        g.push(a, b, c);
    }
    g.finish()
}

/// The 4x sample offsets in pixels (plus the centre), where sub-pixel triangles are put.
const SPOTS: [(f32, f32); 5] = [
    (0.5, 0.5),
    (0.375, 0.125),
    (0.875, 0.375),
    (0.125, 0.625),
    (0.625, 0.875),
];

fn subpixel(g: &mut Gen) -> Case {
    while !g.full() {
        let px = g.rng.gen_range(0..g.width as u32) as f32;
        let py = g.rng.gen_range(0..g.height as u32) as f32;
        let (sx, sy) = SPOTS[g.rng.gen_range(0..SPOTS.len())];
        let size = (g.rng.gen_range(-8.0f32..0.5)).exp2();
        let (cx, cy) = (
            px + sx + g.rng.gen_range(-0.5f32..0.5) * size,
            py + sy + g.rng.gen_range(-0.5f32..0.5) * size,
        );
        let mut v = [g.at(0.0, 0.0); 3];
        for vk in &mut v {
            let (dx, dy) = (g.rng.gen_range(-1.0f32..1.0), g.rng.gen_range(-1.0f32..1.0));
            *vk = g.at(cx + dx * size, cy + dy * size);
        }
        g.push(v[0], v[1], v[2]);
    }
    g.finish()
}

fn clip(g: &mut Gen) -> Case {
    let mut plane = 0usize;
    while !g.full() {
        // Each triangle has a vertex outside plane `plane` (cycling over the six, and
        // sometimes two planes at once); the others are random, mostly inside.
        let mut p = [[0.0f32; 4]; 3];
        for v in &mut p {
            let w: f32 = g.rng.gen_range(0.5..3.0);
            let nx: f32 = g.rng.gen_range(-1.1..1.1);
            let ny: f32 = g.rng.gen_range(-1.1..1.1);
            let nz: f32 = g.rng.gen_range(-0.1..1.1);
            *v = [nx * w, ny * w, nz * w, w];
        }
        let out = g.rng.gen_range(0..3);
        let planes = if g.rng.gen_bool(0.25) {
            vec![plane, g.rng.gen_range(0..6)]
        } else {
            vec![plane]
        };
        for &pl in &planes {
            let v = &mut p[out];
            let w = v[3];
            let beyond: f32 = g.rng.gen_range(1.05f32..4.0);
            match pl {
                0 => v[0] = w * beyond,
                1 => v[0] = -w * beyond,
                2 => v[1] = w * beyond,
                3 => v[1] = -w * beyond,
                4 => v[2] = -w * (beyond - 1.0),
                _ => v[2] = w * beyond,
            }
        }
        plane = (plane + 1) % 6;
        g.push_clip(p);
    }
    g.finish()
}

fn huge(g: &mut Gen) -> Case {
    while !g.full() {
        let scale = (g.rng.gen_range(2.0f32..14.0)).exp2();
        let mut p = [[0.0f32; 4]; 3];
        for v in &mut p {
            let w: f32 = if g.rng.gen_bool(0.5) {
                1.0
            } else {
                g.rng.gen_range(0.5..3.0)
            };
            let nx = g.rng.gen_range(-1.0f32..1.0) * scale;
            let ny = g.rng.gen_range(-1.0f32..1.0) * scale;
            let nz: f32 = g.rng.gen_range(0.0..1.0);
            *v = [nx * w, ny * w, nz * w, w];
        }
        g.push_clip(p);
    }
    g.finish()
}

fn degenerate(g: &mut Gen) -> Case {
    while !g.full() {
        let (ax, ay) = g.point(2.0);
        let (bx, by) = g.point(2.0);
        let a = g.at(ax, ay);
        let mut b = g.at(bx, by);
        let c = match g.rng.gen_range(0..7) {
            0 => a,                                      // repeated vertex
            1 => g.at(ax, ay),                           // same position, another depth
            2 => g.at((ax + bx) * 0.5, (ay + by) * 0.5), // collinear midpoint (in pixels)
            3 => {
                // Three points on one horizontal line: zero area exactly.
                b.y = ay;
                let t: f32 = g.rng.gen_range(-0.5..1.5);
                g.at(ax + (bx - ax) * t, ay)
            }
            4 => {
                // Three points on one vertical line.
                b.x = ax;
                let t: f32 = g.rng.gen_range(-0.5..1.5);
                g.at(ax, ay + (by - ay) * t)
            }
            5 => g.at(ax + 1.0 / 1024.0, ay), // area below the snapping resolution
            _ => {
                // A genuine tiny triangle, so the family also draws something.
                let s = g.rng.gen_range(0.05f32..1.0);
                g.at(ax + s, ay + s * 0.5)
            }
        };
        g.push(a, b, c);
    }
    g.finish()
}

fn viewport(g: &mut Gen) -> Case {
    // An off-grid viewport (fractional origin, inside the target) and a scissor whose
    // left/top edges are not on 64-pixel tile boundaries.
    let (w, h) = (g.width, g.height);
    let vp = Viewport {
        x: (g.rng.gen_range(0.05f32..0.25) * w * 256.0).round() / 256.0,
        y: (g.rng.gen_range(0.05f32..0.25) * h * 256.0).round() / 256.0,
        width: (g.rng.gen_range(0.5f32..0.7) * w).round(),
        height: (g.rng.gen_range(0.5f32..0.7) * h).round(),
        min_depth: 0.0,
        max_depth: 1.0,
    };
    let sx = g.rng.gen_range(1..(w as u32 / 3).max(2));
    let sy = g.rng.gen_range(1..(h as u32 / 3).max(2));
    let scissor = Rect {
        x: sx,
        y: sy,
        width: g.rng.gen_range(1..=(w as u32 - sx).max(1)),
        height: g.rng.gen_range(1..=(h as u32 - sy).max(1)),
    };
    // Triangles are generated against the whole target and then mapped to the
    // viewport by the pipeline, so some cross the viewport edges and get clipped.
    let mut case = soup(g);
    case.viewport = Some(vp);
    case.scissor = Some(scissor);
    // A scissor that misses the viewport draws nothing, which proves nothing: scissor to
    // the viewport's own pixels instead (no random draw, so other seeds are unchanged).
    if case.drawable_pixels(w as u32, h as u32, false) == 0 {
        let (x0, y0) = (vp.x.round() as u32, vp.y.round() as u32);
        case.scissor = Some(Rect {
            x: x0,
            y: y0,
            width: ((vp.x + vp.width).round() as u32).saturating_sub(x0).max(1),
            height: ((vp.y + vp.height).round() as u32)
                .saturating_sub(y0)
                .max(1),
        });
    }
    case
}

#[cfg(test)]
mod tests {
    use super::*;

    fn case(viewport: Option<Viewport>, scissor: Option<Rect>) -> Case {
        Case {
            triangles: Vec::new(),
            viewport,
            scissor,
        }
    }

    /// Columns (x) of row `y` in the mask.
    fn columns(mask: &[bool], width: u32, y: u32) -> Vec<u32> {
        (0..width)
            .filter(|&x| mask[(y * width + x) as usize])
            .collect()
    }

    #[test]
    fn drawable_region_rounds_the_viewport_as_llvmpipe_and_adds_the_4x_leak() {
        // A viewport from x = 10.5 to 20.5: llvmpipe keeps columns 10..=19 (ties round
        // down on both sides), where f32::round would keep 11..=20.
        let vp = Viewport {
            x: 10.5,
            y: 2.0,
            width: 10.0,
            height: 3.0,
            min_depth: 0.0,
            max_depth: 1.0,
        };
        let c = case(Some(vp), None);
        let m = c.drawable_mask(32, 8, false);
        assert_eq!(columns(&m, 32, 3), (10..20).collect::<Vec<_>>());
        assert_eq!(columns(&m, 32, 1), Vec::<u32>::new());
        assert_eq!(c.drawable_pixels(32, 8, false), 30);
        // Under 4x the column left of x0 = 10 and the row above y0 = 2 are reachable.
        let m4 = c.drawable_mask(32, 8, true);
        assert_eq!(columns(&m4, 32, 3), (9..20).collect::<Vec<_>>());
        assert_eq!(columns(&m4, 32, 1), (9..20).collect::<Vec<_>>());
        assert_eq!(c.drawable_pixels(32, 8, true), 44);
        // No leak at a tile boundary or at the target's edge, and a scissor intersects.
        let s = case(
            None,
            Some(Rect {
                x: 64,
                y: 0,
                width: 4,
                height: 2,
            }),
        );
        assert_eq!(s.drawable_pixels(80, 4, true), 8);
        assert_eq!(s.drawable_pixels(80, 4, false), 8);
        let both = case(
            Some(vp),
            Some(Rect {
                x: 12,
                y: 0,
                width: 100,
                height: 100,
            }),
        );
        assert_eq!(
            columns(&both.drawable_mask(32, 8, false), 32, 3),
            (12..20).collect::<Vec<_>>()
        );
        // A scissor that misses the viewport leaves nothing, leak included.
        let none = case(
            Some(vp),
            Some(Rect {
                x: 25,
                y: 0,
                width: 4,
                height: 8,
            }),
        );
        assert_eq!(none.drawable_pixels(32, 8, true), 0);
    }
}
