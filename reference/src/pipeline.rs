//! Fixed-function state of a draw, mirroring the Vulkan pipeline state lavapipe sees.

use crate::clip::viewport_scale_translate;
use crate::color::BlendMode;
use crate::target::Samples;

/// A Vulkan viewport (`VkViewport`). Negative heights flip y as in Vulkan 1.1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Viewport {
    /// Left edge in pixels.
    pub x: f32,
    /// Top edge in pixels.
    pub y: f32,
    /// Width in pixels.
    pub width: f32,
    /// Height in pixels (may be negative).
    pub height: f32,
    /// Depth mapped from clip z = 0.
    pub min_depth: f32,
    /// Depth mapped from clip z = w.
    pub max_depth: f32,
}

impl Viewport {
    /// A viewport covering `width` x `height` pixels from the origin, depth 0..1.
    pub fn full(width: u32, height: u32) -> Viewport {
        Viewport {
            x: 0.0,
            y: 0.0,
            width: width as f32,
            height: height as f32,
            min_depth: 0.0,
            max_depth: 1.0,
        }
    }

    /// The viewport as an inclusive pixel rectangle `[x0, y0, x1, y1]`, computed exactly as
    /// llvmpipe's `lp_setup_set_viewports` (`lp_setup.c`) computes `setup->vpwh` from the
    /// viewport's scale and translate, in f32:
    ///
    /// `x0 = translate.x - scale.x`, `vpwh.x0 = (int)(x0 + 0.499f)`,
    /// `vpwh.x1 = (int)(scale.x * 2 + x0 - 0.501f)`, and the same for y with `|scale.y|`
    /// (so negative heights work), `(int)` truncating toward zero.
    ///
    /// llvmpipe intersects the draw region (target ∩ scissor) with it whenever its linear
    /// rasteriser is permitted (`try_update_scene_state`; on SSE2 hosts such as this one),
    /// whatever the sample count, so lavapipe never draws outside the viewport rounded to
    /// whole pixels. On every side an edge at `k + f` rounds to `k` when `f` is below
    /// about 0.501 and to `k + 1` otherwise: ties (and a little above) go down, unlike
    /// `f32::round`. The samples of a partly covered pixel column are all kept or all dropped,
    /// even under MSAA. Like a scissor edge it also makes llvmpipe add scissor planes, with
    /// the MSAA leak described in [`crate::raster`].
    pub fn pixel_rect(&self) -> [i32; 4] {
        let (scale, translate) = viewport_scale_translate(self);
        let half_height = scale[1].abs();
        let x0 = translate[0] - scale[0];
        let y0 = translate[1] - half_height;
        // Rust's `as i32` truncates toward zero like C's `(int)` (and saturates instead of
        // being undefined; valid viewports are within +-32768 anyway).
        [
            (x0 + 0.499) as i32,
            (y0 + 0.499) as i32,
            (scale[0] * 2.0 + x0 - 0.501) as i32,
            (half_height * 2.0 + y0 - 0.501) as i32,
        ]
    }

    /// Whether the viewport is finite and inside lavapipe's bounds (|coord| <= 32768).
    pub fn is_valid(&self) -> bool {
        let lim = 32768.0;
        [self.x, self.y, self.width, self.height]
            .iter()
            .all(|v| v.is_finite() && v.abs() <= lim)
            && (self.x + self.width).abs() <= lim
            && (self.y + self.height).abs() <= lim
            && self.min_depth.is_finite()
            && self.max_depth.is_finite()
    }
}

/// A scissor rectangle in pixels (`VkRect2D`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rect {
    /// Left edge.
    pub x: i32,
    /// Top edge.
    pub y: i32,
    /// Width.
    pub width: u32,
    /// Height.
    pub height: u32,
}

/// Which faces are culled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CullMode {
    /// Draw both faces.
    #[default]
    None,
    /// Cull front faces.
    Front,
    /// Cull back faces.
    Back,
    /// Cull everything.
    FrontAndBack,
}

/// Which winding is front-facing, in Vulkan's y-down framebuffer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FrontFace {
    /// Counter-clockwise (positive Vulkan area) is front.
    #[default]
    CounterClockwise,
    /// Clockwise is front.
    Clockwise,
}

/// Depth comparison (`VkCompareOp`): the fragment passes when `fragment OP stored`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CompareOp {
    /// Never passes.
    Never,
    /// `<`
    #[default]
    Less,
    /// `==`
    Equal,
    /// `<=`
    LessOrEqual,
    /// `>`
    Greater,
    /// `!=`
    NotEqual,
    /// `>=`
    GreaterOrEqual,
    /// Always passes.
    Always,
}

impl CompareOp {
    /// Evaluates `a OP b`.
    #[inline(always)]
    pub fn test(self, a: f32, b: f32) -> bool {
        match self {
            CompareOp::Never => false,
            CompareOp::Less => a < b,
            CompareOp::Equal => a == b,
            CompareOp::LessOrEqual => a <= b,
            CompareOp::Greater => a > b,
            CompareOp::NotEqual => a != b,
            CompareOp::GreaterOrEqual => a >= b,
            CompareOp::Always => true,
        }
    }
}

/// Depth test state (`VkPipelineDepthStencilStateCreateInfo`, depth part).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct DepthState {
    /// Comparison against the stored depth.
    pub compare: CompareOp,
    /// Whether passing fragments write their depth.
    pub write: bool,
}

/// Depth bias (`depthBiasConstantFactor`, `depthBiasSlopeFactor`, `depthBiasClamp`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DepthBias {
    /// Constant factor in units of the format's minimum resolvable difference.
    pub constant: f32,
    /// Factor on the larger of |dz/dx|, |dz/dy|.
    pub slope: f32,
    /// Clamp of the total bias; 0 disables it.
    pub clamp: f32,
}

/// Everything fixed-function about a draw.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pipeline {
    /// The viewport transform.
    pub viewport: Viewport,
    /// Scissor rectangle; `None` means the whole target (lavapipe always scissors, and
    /// Vulkan requires one, so `None` is the same as a full-target scissor).
    pub scissor: Option<Rect>,
    /// Face culling.
    pub cull: CullMode,
    /// Front-face winding.
    pub front_face: FrontFace,
    /// Sample count; must equal the target's.
    pub samples: Samples,
    /// Depth test, or `None` for no depth test and no depth writes.
    pub depth: Option<DepthState>,
    /// `depthClampEnable`: disables the near/far clip planes and clamps depth instead.
    pub depth_clamp: bool,
    /// Depth bias, when enabled.
    pub depth_bias: Option<DepthBias>,
    /// Colour blending.
    pub blend: BlendMode,
    /// Whether colour is written (colour write mask all or nothing).
    pub color_write: bool,
    /// The rasterisation rules: lavapipe's unless a model of another driver is wanted.
    pub rules: crate::fixed::RasterRules,
}

impl Pipeline {
    /// A pipeline with the given viewport, no culling, CCW front faces, single-sample,
    /// no depth test, no blending and colour writes on.
    pub fn new(viewport: Viewport) -> Pipeline {
        Pipeline {
            viewport,
            scissor: None,
            cull: CullMode::None,
            front_face: FrontFace::CounterClockwise,
            samples: Samples::X1,
            depth: None,
            depth_clamp: false,
            depth_bias: None,
            blend: BlendMode::Off,
            color_write: true,
            rules: crate::fixed::RasterRules::LAVAPIPE,
        }
    }
}
