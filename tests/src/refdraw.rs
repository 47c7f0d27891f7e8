//! Adapter from the harness's [`Triangle`] / [`DrawConfig`] to the `reference` crate, so
//! both rasterisers draw exactly the same input and return the same [`Frame`] shape.

use crate::scene::{BlendMode, ColorMode, DrawConfig, Frame, Msaa, Triangle};
use reference::{
    ClipVertex, CompareOp, DepthOnly, DepthState, Fragment, FragmentShader, InterpolatedColor,
    Pipeline, Rect, Samples, Target, Viewport,
};
use std::time::{Duration, Instant};

/// Flat shading with the provoking (first) vertex's colour of each input triangle, as
/// `flat` varyings do on lavapipe (clipped pieces keep their triangle's colour).
struct ProvokingColor<'a>(&'a [[f32; 4]]);

impl FragmentShader<4> for ProvokingColor<'_> {
    // Like lavapipe's flat shader: no interpolation at all (neither varyings nor the
    // fragment's z and 1/w, which the shader does not read).
    const USES_VARYINGS: bool = false;
    const USES_FRAG_COORD: bool = false;
    // Depends on the primitive id only.
    const PER_PRIMITIVE: bool = true;
    #[inline(always)]
    fn shade(&self, f: &Fragment<4>) -> Option<[f32; 4]> {
        self.0.get(f.primitive_id as usize).copied()
    }
}

/// lavapipe rules the `reference` crate does not follow yet, which the adapter applies on
/// its side so the other comparisons stay meaningful. Each should move into `reference`;
/// the agreement tests check each one switched off, so they show when it has.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Emulation {
    /// Scissor to the viewport rounded to whole pixels (see [`viewport_scissor`]).
    pub viewport_scissor: bool,
}

impl Emulation {
    /// Every emulation on: what the harness uses.
    pub const ON: Emulation = Emulation {
        viewport_scissor: true,
    };
    /// Every emulation off: the reference exactly as it is.
    pub const OFF: Emulation = Emulation {
        viewport_scissor: false,
    };
}

impl Default for Emulation {
    fn default() -> Self {
        Self::ON
    }
}

/// The reference's fixed-function state for `config`.
pub fn pipeline(config: &DrawConfig) -> Pipeline {
    pipeline_with(config, Emulation::ON)
}

/// The reference's fixed-function state for `config`, with or without emulations.
pub fn pipeline_with(config: &DrawConfig, emulation: Emulation) -> Pipeline {
    let vp = config.viewport();
    let mut p = Pipeline::new(Viewport {
        x: vp.x,
        y: vp.y,
        width: vp.width,
        height: vp.height,
        min_depth: vp.min_depth,
        max_depth: vp.max_depth,
    });
    let s = config.scissor();
    let mut r = Rect {
        x: s.x as i32,
        y: s.y as i32,
        width: s.width,
        height: s.height,
    };
    if emulation.viewport_scissor {
        r = viewport_scissor(&vp, r);
    }
    p.scissor = Some(r);
    p.samples = samples(config.msaa);
    p.depth = config.depth.then_some(DepthState {
        compare: CompareOp::Less,
        write: true,
    });
    p.blend = match config.blend {
        BlendMode::Off => reference::BlendMode::Off,
        BlendMode::Additive => reference::BlendMode::Additive,
    };
    p.color_write = config.color != ColorMode::DepthOnly;
    p
}

/// lavapipe also scissors to the viewport rectangle rounded to whole pixels,
/// `[round(x), round(x + width)) x [round(y), round(y + height))` (found by experiment on
/// Mesa 22.3.6: samples inside a fractional viewport's last pixel column are dropped at 4x;
/// how exact .5 rounds is untested). The reference does not do this yet, so the adapter
/// intersects the scissor with it; this belongs in `reference`.
pub fn viewport_scissor(vp: &crate::scene::Viewport, scissor: Rect) -> Rect {
    let x0 = (vp.x.round() as i32).max(scissor.x);
    let y0 = (vp.y.round() as i32).max(scissor.y);
    let x1 = ((vp.x + vp.width).round() as i32).min(scissor.x.saturating_add(scissor.width as i32));
    let y1 =
        ((vp.y + vp.height).round() as i32).min(scissor.y.saturating_add(scissor.height as i32));
    Rect {
        x: x0,
        y: y0,
        width: (x1 - x0).max(0) as u32,
        height: (y1 - y0).max(0) as u32,
    }
}

fn samples(msaa: Msaa) -> Samples {
    match msaa {
        Msaa::X1 => Samples::X1,
        Msaa::X4 => Samples::X4,
    }
}

/// A reusable reference target and pipeline for one [`DrawConfig`].
pub struct RefDrawer {
    config: DrawConfig,
    pipeline: Pipeline,
    target: Target,
    vertices: Vec<ClipVertex<4>>,
    flat_colors: Vec<[f32; 4]>,
}

impl RefDrawer {
    /// Creates the target (cleared to 0 colour, depth 1.0) and pipeline.
    pub fn new(config: DrawConfig) -> Result<Self, reference::Error> {
        Self::with_emulation(config, Emulation::ON)
    }

    /// Like [`RefDrawer::new`], choosing which lavapipe rules the adapter emulates.
    pub fn with_emulation(
        config: DrawConfig,
        emulation: Emulation,
    ) -> Result<Self, reference::Error> {
        let target = Target::new(config.width, config.height, samples(config.msaa))?;
        Ok(Self {
            pipeline: pipeline_with(&config, emulation),
            config,
            target,
            vertices: Vec::new(),
            flat_colors: Vec::new(),
        })
    }

    /// Sets the triangles of the next [`RefDrawer::render`].
    pub fn set_triangles(&mut self, triangles: &[Triangle]) {
        self.vertices.clear();
        self.flat_colors.clear();
        for t in triangles {
            for v in 0..3 {
                self.vertices
                    .push(ClipVertex::new(t.positions[v], t.colors[v]));
            }
            self.flat_colors.push(t.colors[0]);
        }
    }

    /// Clears the target and draws the triangles set last; returns the time of the draw
    /// call alone (the benchmark's reference time).
    pub fn render(&mut self) -> Result<Duration, reference::Error> {
        self.target.clear_color([0; 4]);
        self.target.clear_depth(1.0);
        let start = Instant::now();
        let (t, p, v) = (&mut self.target, &self.pipeline, &self.vertices);
        match self.config.color {
            ColorMode::DepthOnly => reference::draw(t, p, v, None, &DepthOnly)?,
            ColorMode::Flat => reference::draw(t, p, v, None, &ProvokingColor(&self.flat_colors))?,
            ColorMode::Smooth => reference::draw(t, p, v, None, &InterpolatedColor)?,
        };
        Ok(start.elapsed())
    }

    /// Draws `triangles` into a cleared target and returns every sample.
    pub fn draw(&mut self, triangles: &[Triangle]) -> Result<Frame, reference::Error> {
        self.set_triangles(triangles);
        self.render()?;
        Ok(self.frame())
    }

    /// The target's contents in [`Frame`] form.
    pub fn frame(&self) -> Frame {
        let (w, h, n) = (
            self.config.width,
            self.config.height,
            self.config.msaa.count(),
        );
        let t = &self.target;
        let has_color = self.config.color != ColorMode::DepthOnly;
        let mut color = Vec::new();
        let mut depth = Vec::new();
        for y in 0..h {
            for x in 0..w {
                for s in 0..n {
                    if has_color {
                        color.push(t.sample_color(x, y, s).unwrap_or([0; 4]));
                    }
                    if self.config.depth {
                        depth.push(t.sample_depth(x, y, s).unwrap_or(1.0));
                    }
                }
            }
        }
        let resolved = if has_color { t.resolve() } else { Vec::new() };
        Frame {
            width: w,
            height: h,
            samples: n,
            color,
            resolved,
            depth: self.config.depth.then_some(depth),
        }
    }
}
