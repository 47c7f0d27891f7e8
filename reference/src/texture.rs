//! Simple, correct texture sampling for shading passes (float texels, Vulkan
//! conventions). These follow the Vulkan specification, not llvmpipe's 8-bit filtering
//! path, so filtered results can differ from lavapipe in the last bit or two.

use crate::Error;

/// Address mode for coordinates outside [0, 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Wrap {
    /// Tile the texture.
    #[default]
    Repeat,
    /// Tile with every other copy mirrored.
    MirroredRepeat,
    /// Clamp to the edge texel.
    ClampToEdge,
}

/// Texel filter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Filter {
    /// Nearest texel.
    #[default]
    Nearest,
    /// Bilinear (within a level) or linear between levels (for the mipmap filter).
    Linear,
}

/// Sampler state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Sampler {
    /// Filter when magnifying (lod <= 0).
    pub mag: Filter,
    /// Filter when minifying (lod > 0).
    pub min: Filter,
    /// Filter between mip levels.
    pub mipmap: Filter,
    /// Address mode along u.
    pub wrap_u: Wrap,
    /// Address mode along v.
    pub wrap_v: Wrap,
}

#[derive(Debug, Clone)]
struct Level {
    width: u32,
    height: u32,
    texels: Vec<[f32; 4]>,
}

/// A 2D RGBA float texture with optional mip levels.
#[derive(Debug, Clone)]
pub struct Texture2D {
    levels: Vec<Level>,
}

fn wrap_coord(i: i64, size: u32, wrap: Wrap) -> u32 {
    let n = size as i64;
    let r = match wrap {
        Wrap::Repeat => i.rem_euclid(n),
        Wrap::MirroredRepeat => {
            let m = i.rem_euclid(2 * n);
            if m < n {
                m
            } else {
                2 * n - 1 - m
            }
        }
        Wrap::ClampToEdge => i.clamp(0, n - 1),
    };
    r as u32
}

fn lerp4(a: [f32; 4], b: [f32; 4], t: f32) -> [f32; 4] {
    [
        a[0] + (b[0] - a[0]) * t,
        a[1] + (b[1] - a[1]) * t,
        a[2] + (b[2] - a[2]) * t,
        a[3] + (b[3] - a[3]) * t,
    ]
}

impl Texture2D {
    /// Creates a single-level texture from row-major texels.
    pub fn new(width: u32, height: u32, texels: Vec<[f32; 4]>) -> Result<Texture2D, Error> {
        if width == 0 || height == 0 {
            return Err(Error::BadTexture("zero size"));
        }
        if texels.len() != width as usize * height as usize {
            return Err(Error::BadTexture("texel count does not match size"));
        }
        Ok(Texture2D {
            levels: vec![Level {
                width,
                height,
                texels,
            }],
        })
    }

    /// Creates a single-level texture from RGBA8 unorm texels.
    pub fn from_rgba8(width: u32, height: u32, texels: &[[u8; 4]]) -> Result<Texture2D, Error> {
        let t = texels
            .iter()
            .map(|p| p.map(crate::color::unorm8_to_float))
            .collect();
        Texture2D::new(width, height, t)
    }

    /// Replaces any mip chain with one built by 2x2 box filtering down to 1x1
    /// (odd sizes clamp the second texel to the edge).
    pub fn generate_mipmaps(&mut self) {
        self.levels.truncate(1);
        loop {
            let prev = &self.levels[self.levels.len() - 1];
            if prev.width == 1 && prev.height == 1 {
                break;
            }
            let (w, h) = ((prev.width / 2).max(1), (prev.height / 2).max(1));
            let mut texels = Vec::with_capacity(w as usize * h as usize);
            for y in 0..h {
                for x in 0..w {
                    let xs = [(2 * x).min(prev.width - 1), (2 * x + 1).min(prev.width - 1)];
                    let ys = [
                        (2 * y).min(prev.height - 1),
                        (2 * y + 1).min(prev.height - 1),
                    ];
                    let mut acc = [0.0f32; 4];
                    for &yy in &ys {
                        for &xx in &xs {
                            let t = prev.texels[(yy * prev.width + xx) as usize];
                            for c in 0..4 {
                                acc[c] += t[c] * 0.25;
                            }
                        }
                    }
                    texels.push(acc);
                }
            }
            self.levels.push(Level {
                width: w,
                height: h,
                texels,
            });
        }
    }

    /// Number of mip levels.
    pub fn level_count(&self) -> usize {
        self.levels.len()
    }

    /// Size of a level, or `None` when it does not exist.
    pub fn level_size(&self, level: usize) -> Option<(u32, u32)> {
        self.levels.get(level).map(|l| (l.width, l.height))
    }

    /// Texel `(x, y)` of `level` after applying the wrap modes (level clamped to range).
    pub fn fetch(&self, level: usize, x: i64, y: i64, wu: Wrap, wv: Wrap) -> [f32; 4] {
        let l = &self.levels[level.min(self.levels.len() - 1)];
        let xi = wrap_coord(x, l.width, wu);
        let yi = wrap_coord(y, l.height, wv);
        l.texels[(yi * l.width + xi) as usize]
    }

    fn sample_level(&self, level: usize, uv: [f32; 2], filter: Filter, s: &Sampler) -> [f32; 4] {
        let l = &self.levels[level.min(self.levels.len() - 1)];
        let u = uv[0] * l.width as f32;
        let v = uv[1] * l.height as f32;
        match filter {
            Filter::Nearest => self.fetch(
                level,
                u.floor() as i64,
                v.floor() as i64,
                s.wrap_u,
                s.wrap_v,
            ),
            Filter::Linear => {
                let (u, v) = (u - 0.5, v - 0.5);
                let (x0, y0) = (u.floor(), v.floor());
                let (a, b) = (u - x0, v - y0);
                let (x0, y0) = (x0 as i64, y0 as i64);
                let t00 = self.fetch(level, x0, y0, s.wrap_u, s.wrap_v);
                let t10 = self.fetch(level, x0 + 1, y0, s.wrap_u, s.wrap_v);
                let t01 = self.fetch(level, x0, y0 + 1, s.wrap_u, s.wrap_v);
                let t11 = self.fetch(level, x0 + 1, y0 + 1, s.wrap_u, s.wrap_v);
                lerp4(lerp4(t00, t10, a), lerp4(t01, t11, a), b)
            }
        }
    }

    /// Samples at normalised `uv` with an explicit level of detail.
    pub fn sample_lod(&self, uv: [f32; 2], lod: f32, s: &Sampler) -> [f32; 4] {
        if !uv[0].is_finite() || !uv[1].is_finite() {
            return [0.0; 4];
        }
        let lod = if lod.is_nan() { 0.0 } else { lod };
        if lod <= 0.0 {
            return self.sample_level(0, uv, s.mag, s);
        }
        let max = (self.levels.len() - 1) as f32;
        let lod = lod.min(max);
        match s.mipmap {
            Filter::Nearest => {
                // Vulkan: level = ceil(lod + 0.5) - 1 for nearest mipmapping.
                let level = ((lod + 0.5).ceil() - 1.0).max(0.0) as usize;
                self.sample_level(level, uv, s.min, s)
            }
            Filter::Linear => {
                let l0 = lod.floor();
                let a = self.sample_level(l0 as usize, uv, s.min, s);
                let b = self.sample_level((l0 as usize + 1).min(max as usize), uv, s.min, s);
                lerp4(a, b, lod - l0)
            }
        }
    }

    /// Samples level 0 (magnification filter).
    pub fn sample(&self, uv: [f32; 2], s: &Sampler) -> [f32; 4] {
        self.sample_lod(uv, 0.0, s)
    }

    /// Samples with the level of detail derived from uv derivatives per pixel:
    /// `lod = log2(max(|d(uv)/dx|, |d(uv)/dy|) * size)`.
    pub fn sample_grad(&self, uv: [f32; 2], ddx: [f32; 2], ddy: [f32; 2], s: &Sampler) -> [f32; 4] {
        let l = &self.levels[0];
        let (w, h) = (l.width as f32, l.height as f32);
        let rx = ((ddx[0] * w).powi(2) + (ddx[1] * h).powi(2)).sqrt();
        let ry = ((ddy[0] * w).powi(2) + (ddy[1] * h).powi(2)).sqrt();
        let rho = rx.max(ry);
        let lod = if rho > 0.0 {
            rho.log2()
        } else {
            f32::NEG_INFINITY
        };
        self.sample_lod(uv, lod, s)
    }
}

/// Cube map faces in Vulkan order: +X, -X, +Y, -Y, +Z, -Z.
#[derive(Debug, Clone)]
pub struct CubeMap {
    faces: [Texture2D; 6],
}

/// Face index and face uv for a direction, per the Vulkan cube map selection table.
/// Returns `None` for the zero or a non-finite vector.
pub fn cube_face_uv(d: [f32; 3]) -> Option<(usize, [f32; 2])> {
    let [x, y, z] = d;
    if !(x.is_finite() && y.is_finite() && z.is_finite()) {
        return None;
    }
    let (ax, ay, az) = (x.abs(), y.abs(), z.abs());
    let (face, sc, tc, ma) = if ax >= ay && ax >= az {
        if x >= 0.0 {
            (0, -z, -y, ax)
        } else {
            (1, z, -y, ax)
        }
    } else if ay >= az {
        if y >= 0.0 {
            (2, x, z, ay)
        } else {
            (3, x, -z, ay)
        }
    } else if z >= 0.0 {
        (4, x, -y, az)
    } else {
        (5, -x, -y, az)
    };
    if ma == 0.0 {
        return None;
    }
    Some((face, [0.5 * (sc / ma + 1.0), 0.5 * (tc / ma + 1.0)]))
}

impl CubeMap {
    /// Creates a cube map from six square faces of equal size.
    pub fn new(faces: [Texture2D; 6]) -> Result<CubeMap, Error> {
        let s = faces[0].level_size(0);
        if faces.iter().any(|f| f.level_size(0) != s) {
            return Err(Error::BadTexture("cube faces differ in size"));
        }
        if s.is_some_and(|(w, h)| w != h) {
            return Err(Error::BadTexture("cube faces are not square"));
        }
        Ok(CubeMap { faces })
    }

    /// Samples in direction `d` at `lod` (edges clamp within the face, no seamless
    /// filtering across faces).
    pub fn sample_lod(&self, d: [f32; 3], lod: f32, s: &Sampler) -> [f32; 4] {
        match cube_face_uv(d) {
            Some((face, uv)) => {
                let s = Sampler {
                    wrap_u: Wrap::ClampToEdge,
                    wrap_v: Wrap::ClampToEdge,
                    ..*s
                };
                self.faces[face].sample_lod(uv, lod, &s)
            }
            None => [0.0; 4],
        }
    }

    /// Samples level 0 in direction `d`.
    pub fn sample(&self, d: [f32; 3], s: &Sampler) -> [f32; 4] {
        self.sample_lod(d, 0.0, s)
    }
}
