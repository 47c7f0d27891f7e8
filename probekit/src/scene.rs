//! What both rasterisers are asked to draw, and what comes back: backend-neutral types.

/// One triangle: clip-space positions and a per-vertex RGBA colour (linear, 0..1).
///
/// A flat per-triangle colour is the same colour on all three vertices.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Triangle {
    /// Clip-space `(x, y, z, w)` of each vertex.
    pub positions: [[f32; 4]; 3],
    /// RGBA of each vertex.
    pub colors: [[f32; 4]; 3],
}

impl Triangle {
    /// A triangle with one colour on every vertex.
    pub fn flat(positions: [[f32; 4]; 3], color: [f32; 4]) -> Self {
        Self {
            positions,
            colors: [color; 3],
        }
    }

    /// The same triangle with every vertex coloured `color`.
    pub fn with_color(&self, color: [f32; 4]) -> Self {
        Self {
            positions: self.positions,
            colors: [color; 3],
        }
    }
}

/// Samples per pixel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Msaa {
    /// Single-sample.
    #[default]
    X1,
    /// 4x with the standard sample locations.
    X4,
}

impl Msaa {
    /// 1 or 4.
    pub fn count(self) -> u32 {
        match self {
            Msaa::X1 => 1,
            Msaa::X4 => 4,
        }
    }

    /// Parses 1 or 4.
    pub fn from_count(n: u32) -> Option<Self> {
        match n {
            1 => Some(Msaa::X1),
            4 => Some(Msaa::X4),
            _ => None,
        }
    }
}

/// How fragments are coloured.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ColorMode {
    /// No colour attachment, no fragment shader (depth only).
    DepthOnly,
    /// The provoking (first) vertex's colour, `flat` in GLSL: exact by construction.
    #[default]
    Flat,
    /// Perspective-correct interpolation of the vertex colours.
    Smooth,
}

/// Colour blending.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BlendMode {
    /// The fragment replaces the sample.
    #[default]
    Off,
    /// `ONE, ONE` saturating add: with a colour of 1/255 in red, the red channel counts
    /// the triangles that covered each sample.
    Additive,
}

/// A Vulkan-style viewport (y down, depth range `min_depth..max_depth`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Viewport {
    /// Left edge in pixels.
    pub x: f32,
    /// Top edge in pixels.
    pub y: f32,
    /// Width in pixels.
    pub width: f32,
    /// Height in pixels.
    pub height: f32,
    /// Depth for NDC z = 0.
    pub min_depth: f32,
    /// Depth for NDC z = 1.
    pub max_depth: f32,
}

impl Viewport {
    /// The whole `width` x `height` target, depth 0..1.
    pub fn full(width: u32, height: u32) -> Self {
        Self {
            x: 0.0,
            y: 0.0,
            width: width as f32,
            height: height as f32,
            min_depth: 0.0,
            max_depth: 1.0,
        }
    }
}

/// A scissor rectangle in pixels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rect {
    /// Left edge.
    pub x: u32,
    /// Top edge.
    pub y: u32,
    /// Width.
    pub width: u32,
    /// Height.
    pub height: u32,
}

/// Fixed state of a draw: target shape, tests and colour handling.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DrawConfig {
    /// Target width in pixels.
    pub width: u32,
    /// Target height in pixels.
    pub height: u32,
    /// Samples per pixel.
    pub msaa: Msaa,
    /// D32_SFLOAT depth, compare LESS, writes on, cleared to 1.0.
    pub depth: bool,
    /// Colour blending.
    pub blend: BlendMode,
    /// Colour source.
    pub color: ColorMode,
    /// Viewport; `None` is the full target.
    pub viewport: Option<Viewport>,
    /// Scissor; `None` is the full target.
    pub scissor: Option<Rect>,
}

impl DrawConfig {
    /// Flat colour, no depth, no blending, full viewport.
    pub fn new(width: u32, height: u32, msaa: Msaa) -> Self {
        Self {
            width,
            height,
            msaa,
            depth: false,
            blend: BlendMode::Off,
            color: ColorMode::Flat,
            viewport: None,
            scissor: None,
        }
    }

    /// The coverage-counting configuration: flat colour, additive blending, no depth.
    pub fn coverage(width: u32, height: u32, msaa: Msaa) -> Self {
        Self {
            blend: BlendMode::Additive,
            ..Self::new(width, height, msaa)
        }
    }

    /// The effective viewport.
    pub fn viewport(&self) -> Viewport {
        self.viewport
            .unwrap_or_else(|| Viewport::full(self.width, self.height))
    }

    /// The effective scissor, clamped to the target.
    pub fn scissor(&self) -> Rect {
        let r = self.scissor.unwrap_or(Rect {
            x: 0,
            y: 0,
            width: self.width,
            height: self.height,
        });
        let x = r.x.min(self.width);
        let y = r.y.min(self.height);
        Rect {
            x,
            y,
            width: r.width.min(self.width - x),
            height: r.height.min(self.height - y),
        }
    }
}

/// The colour added per covering triangle when counting coverage (one unorm8 step).
pub const COUNT_STEP: [f32; 4] = [1.0 / 255.0, 0.0, 0.0, 0.0];

/// The most triangles one counting draw may hold: a sample's red channel saturates at 255.
pub const MAX_COUNT_BATCH: usize = 255;

/// What a draw produced, per sample.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Samples per pixel.
    pub samples: u32,
    /// RGBA8 per sample, index `(y * width + x) * samples + s`; empty for depth-only.
    pub color: Vec<[u8; 4]>,
    /// Resolved RGBA8 per pixel (equal to `color` at 1x); empty for depth-only.
    pub resolved: Vec<[u8; 4]>,
    /// Depth per sample (same indexing as `color`), when depth was on.
    pub depth: Option<Vec<f32>>,
}

impl Frame {
    /// Index of sample `s` of pixel `(x, y)`.
    pub fn index(&self, x: u32, y: u32, s: u32) -> usize {
        ((y as usize * self.width as usize) + x as usize) * self.samples as usize + s as usize
    }

    /// Number of pixels.
    pub fn pixels(&self) -> usize {
        self.width as usize * self.height as usize
    }
}
