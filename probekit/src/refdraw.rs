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

/// The reference's fixed-function state for `config`.
pub fn pipeline(config: &DrawConfig) -> Pipeline {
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
    p.scissor = Some(Rect {
        x: s.x as i32,
        y: s.y as i32,
        width: s.width,
        height: s.height,
    });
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
        let target = Target::new(config.width, config.height, samples(config.msaa))?;
        Ok(Self {
            pipeline: pipeline(&config),
            config,
            target,
            vertices: Vec::new(),
            flat_colors: Vec::new(),
        })
    }

    /// The same under other rasterisation rules (a model of another driver, see
    /// [`reference::fixed::RasterRules`]).
    pub fn with_rules(
        config: DrawConfig,
        rules: reference::fixed::RasterRules,
    ) -> Result<Self, reference::Error> {
        let mut d = RefDrawer::new(config)?;
        d.pipeline.rules = rules;
        Ok(d)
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
