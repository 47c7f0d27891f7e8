//! Render target: per-sample RGBA8 colour and depth, stored tile by tile so that tiles
//! can be rasterised in parallel without locking or `unsafe`.

use crate::color::resolve4;
use crate::Error;

/// Tile edge in pixels (llvmpipe also uses 64x64 tiles; the MSAA scissor quirk depends
/// on that size, see [`crate::raster`]).
pub const TILE: usize = 64;

/// Largest supported target edge (lavapipe's `maxFramebufferWidth`/`Height`).
pub const MAX_TARGET_SIZE: u32 = 16384;

/// Number of samples per pixel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Samples {
    /// Single-sample.
    #[default]
    X1,
    /// 4x MSAA with the standard sample locations.
    X4,
}

impl Samples {
    /// The count as a number (1 or 4).
    pub fn count(self) -> u32 {
        match self {
            Samples::X1 => 1,
            Samples::X4 => 4,
        }
    }
}

/// Depth attachment format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DepthFormat {
    /// `D32_SFLOAT`: stored as is.
    #[default]
    D32Float,
    /// `X8_D24_UNORM_PACK32`: `round(z * 16777215)`.
    D24Unorm,
    /// `D16_UNORM`: `round(z * 65535)` (llvmpipe's magic-bias conversion rounds the same).
    D16Unorm,
}

impl DepthFormat {
    /// Quantises a depth value in [0, 1] to the format. Unorm formats return the integer
    /// code as an f32 (exact: codes are below 2^24) so comparisons are on codes.
    #[inline(always)]
    pub fn quantize(self, z: f32) -> f32 {
        match self {
            DepthFormat::D32Float => z,
            DepthFormat::D24Unorm => (z * 16_777_215.0).round_ties_even(),
            DepthFormat::D16Unorm => (z * 65_535.0).round_ties_even(),
        }
    }

    /// Converts a stored value back to a depth in [0, 1].
    pub fn decode(self, stored: f32) -> f32 {
        match self {
            DepthFormat::D32Float => stored,
            DepthFormat::D24Unorm => stored / 16_777_215.0,
            DepthFormat::D16Unorm => stored / 65_535.0,
        }
    }
}

/// One 64x64 tile: samples of a pixel are adjacent, pixels row-major within the tile.
#[derive(Debug, Clone)]
pub(crate) struct Tile {
    pub(crate) color: Vec<[u8; 4]>,
    pub(crate) depth: Vec<f32>,
    /// Per-sample write counter; empty unless counting is enabled.
    pub(crate) hits: Vec<u16>,
}

/// A colour + depth target with 1 or 4 samples per pixel.
#[derive(Debug, Clone)]
pub struct Target {
    width: u32,
    height: u32,
    samples: Samples,
    depth_format: DepthFormat,
    tiles_x: usize,
    tiles_y: usize,
    pub(crate) tiles: Vec<Tile>,
    /// Per-tile triangle lists, kept between draws so their capacity is reused.
    pub(crate) bins: Vec<Vec<u32>>,
}

impl Target {
    /// Creates a target cleared to transparent black colour and depth 1.0, with a
    /// `D32_SFLOAT` depth buffer.
    pub fn new(width: u32, height: u32, samples: Samples) -> Result<Target, Error> {
        Target::with_depth_format(width, height, samples, DepthFormat::D32Float)
    }

    /// Creates a target with the given depth format.
    pub fn with_depth_format(
        width: u32,
        height: u32,
        samples: Samples,
        depth_format: DepthFormat,
    ) -> Result<Target, Error> {
        if width == 0 || height == 0 || width > MAX_TARGET_SIZE || height > MAX_TARGET_SIZE {
            return Err(Error::BadTargetSize { width, height });
        }
        let tiles_x = (width as usize).div_ceil(TILE);
        let tiles_y = (height as usize).div_ceil(TILE);
        let per_tile = TILE * TILE * samples.count() as usize;
        let clear_depth = depth_format.quantize(1.0);
        let tile = Tile {
            color: vec![[0; 4]; per_tile],
            depth: vec![clear_depth; per_tile],
            hits: Vec::new(),
        };
        Ok(Target {
            width,
            height,
            samples,
            depth_format,
            tiles_x,
            tiles_y,
            tiles: vec![tile; tiles_x * tiles_y],
            bins: vec![Vec::new(); tiles_x * tiles_y],
        })
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Samples per pixel.
    pub fn samples(&self) -> Samples {
        self.samples
    }

    /// Depth format.
    pub fn depth_format(&self) -> DepthFormat {
        self.depth_format
    }

    pub(crate) fn tiles_x(&self) -> usize {
        self.tiles_x
    }

    pub(crate) fn tiles_y(&self) -> usize {
        self.tiles_y
    }

    /// Sets every sample's colour.
    pub fn clear_color(&mut self, c: [u8; 4]) {
        for t in &mut self.tiles {
            t.color.fill(c);
        }
    }

    /// Sets every sample's depth (clamped to [0, 1] and quantised to the format).
    pub fn clear_depth(&mut self, z: f32) {
        let q = self.depth_format.quantize(z.clamp(0.0, 1.0));
        for t in &mut self.tiles {
            t.depth.fill(q);
        }
    }

    /// Starts counting, per sample, how many fragments were written (after all tests),
    /// resetting any previous counts. Used by agreement checks for coverage.
    pub fn enable_hit_counting(&mut self) {
        let n = TILE * TILE * self.samples.count() as usize;
        for t in &mut self.tiles {
            t.hits.clear();
            t.hits.resize(n, 0);
        }
    }

    /// Stops counting and frees the counters.
    pub fn disable_hit_counting(&mut self) {
        for t in &mut self.tiles {
            t.hits = Vec::new();
        }
    }

    /// Location of a sample: (tile index, index within the tile), or `None` when out of
    /// range.
    fn locate(&self, x: u32, y: u32, s: u32) -> Option<(usize, usize)> {
        if x >= self.width || y >= self.height || s >= self.samples.count() {
            return None;
        }
        let (x, y) = (x as usize, y as usize);
        let tile = (y / TILE) * self.tiles_x + x / TILE;
        let local = ((y % TILE) * TILE + x % TILE) * self.samples.count() as usize + s as usize;
        Some((tile, local))
    }

    /// Colour of sample `s` of pixel `(x, y)`; `None` when out of range.
    pub fn sample_color(&self, x: u32, y: u32, s: u32) -> Option<[u8; 4]> {
        self.locate(x, y, s).map(|(t, i)| self.tiles[t].color[i])
    }

    /// Depth of sample `s` of pixel `(x, y)` decoded to [0, 1]; `None` when out of range.
    pub fn sample_depth(&self, x: u32, y: u32, s: u32) -> Option<f32> {
        self.locate(x, y, s)
            .map(|(t, i)| self.depth_format.decode(self.tiles[t].depth[i]))
    }

    /// Number of fragments written to sample `s` of `(x, y)` since counting was enabled
    /// (0 when counting is off or out of range).
    pub fn sample_hits(&self, x: u32, y: u32, s: u32) -> u16 {
        self.locate(x, y, s)
            .and_then(|(t, i)| self.tiles[t].hits.get(i).copied())
            .unwrap_or(0)
    }

    /// Bit mask of the samples of `(x, y)` written at least once since counting was
    /// enabled.
    pub fn coverage_mask(&self, x: u32, y: u32) -> u8 {
        (0..self.samples.count())
            .filter(|&s| self.sample_hits(x, y, s) > 0)
            .fold(0u8, |m, s| m | (1 << s))
    }

    /// Number of samples of `(x, y)` written at least once since counting was enabled.
    pub fn covered_samples(&self, x: u32, y: u32) -> u32 {
        self.coverage_mask(x, y).count_ones()
    }

    /// The colour of sample `s` of every pixel, row-major.
    pub fn sample_image(&self, s: u32) -> Vec<[u8; 4]> {
        let mut out = Vec::with_capacity(self.width as usize * self.height as usize);
        for y in 0..self.height {
            for x in 0..self.width {
                out.push(self.sample_color(x, y, s).unwrap_or([0; 4]));
            }
        }
        out
    }

    /// Resolves with `f`, which gets the samples of one pixel (1 or 4, in sample order)
    /// and returns its colour: the row-major image, computed tile by tile in parallel.
    /// For formats whose resolve is not [`Target::resolve`]'s unorm8 average (sRGB).
    pub fn resolve_with(&self, f: impl Fn(&[[u8; 4]]) -> [u8; 4] + Sync) -> Vec<[u8; 4]> {
        use rayon::prelude::*;
        let (w, h) = (self.width as usize, self.height as usize);
        let n = self.samples.count() as usize;
        let mut out = vec![[0u8; 4]; w * h];
        // One band of tile rows per task: each writes its own rows of `out`.
        out.par_chunks_mut(w * TILE)
            .enumerate()
            .for_each(|(ty, band)| {
                for tx in 0..self.tiles_x {
                    let tile = &self.tiles[ty * self.tiles_x + tx];
                    let rows = band.len() / w;
                    let cols = TILE.min(w - tx * TILE);
                    for ly in 0..rows {
                        for lx in 0..cols {
                            let base = (ly * TILE + lx) * n;
                            band[ly * w + tx * TILE + lx] = f(&tile.color[base..base + n]);
                        }
                    }
                }
            });
        debug_assert_eq!(h.div_ceil(TILE), self.tiles_y);
        out
    }

    /// Resolved colour image, row-major: sample 0 for single-sample targets, lavapipe's
    /// float average (see [`crate::color::resolve4`]) for 4x.
    pub fn resolve(&self) -> Vec<[u8; 4]> {
        match self.samples {
            Samples::X1 => self.sample_image(0),
            Samples::X4 => {
                let mut out = Vec::with_capacity(self.width as usize * self.height as usize);
                for y in 0..self.height {
                    for x in 0..self.width {
                        let mut s4 = [[0u8; 4]; 4];
                        for (s, v) in s4.iter_mut().enumerate() {
                            *v = self.sample_color(x, y, s as u32).unwrap_or([0; 4]);
                        }
                        out.push(resolve4(s4));
                    }
                }
                out
            }
        }
    }
}
