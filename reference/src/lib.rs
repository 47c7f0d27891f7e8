//! Software reference rasteriser that follows Mesa 22.3 lavapipe's rules, so that its
//! output can be compared with lavapipe sample for sample.
//!
//! The rules are documented in `shared/docs/lavapipe-rules.md`; each module names the
//! Mesa source it mirrors. Pipeline: vertex function → clip-space clipping exactly as
//! Mesa's draw module ([`clip`]) → viewport transform → 8-bit sub-pixel snap and 64-bit
//! integer edge functions with lavapipe's top-left tie-break ([`fixed`]) → coverage at
//! pixel centres or the 4x standard sample positions → scissor (with lavapipe's MSAA
//! quirk) → llvmpipe-exact plane-equation interpolation ([`interp`]) → fragment
//! function → unorm8 conversion and 8-bit integer blending ([`color`]) → store.
//!
//! Rendering is binned into 64x64 tiles rasterised in parallel with rayon. Results do not
//! depend on the host: `f32::mul_add` is always fused (the AVX2/FMA build is only faster).
//!
//! # Rules and where they are reproduced
//! - Snap `round_half_even((x - 0.5) * 256)` (no -0.5 under 4x), 64-bit area, zero area
//!   dropped, CW triangles reordered `(v0, v2, v1)`: [`fixed`].
//! - Edge functions with the `c + 1` tie-break, inside when `>= 1`; 4x standard sample
//!   positions: [`fixed`]; rows are solved exactly for their covered span ([`raster`]).
//! - Mesa 22.3 draw-module clipping (plane order, new vertices interpolated from the end
//!   nearer the plane, crossings by sign tests with on-plane vertices inside, NaN
//!   discard, fan around vertex 0 with every triangle emitted, unfused window
//!   coordinates for new vertices, fused for originals): [`clip`].
//! - Scissor to the viewport rounded to whole pixels, as llvmpipe's `vpwh`:
//!   [`Viewport::pixel_rect`], applied in [`raster`].
//! - Draw-module float cull stage when a draw needed clipping and culling is on (by
//!   reading; applied to the whole draw, Mesa applies it per vertex segment).
//! - MSAA scissor leak of 127/256 on the left/top edges (by reading, `raster`).
//! - Plane equations and `fma` evaluation, perspective division, per-sample depth under
//!   MSAA, clamp to the viewport depth range with llvmpipe's NaN behaviour (NaN becomes
//!   the far end): [`interp`], [`raster`].
//! - Depth bias (llvmpipe's cross-product slope, float-depth exponent rule, clamp;
//!   confirmed on D32_SFLOAT and D16_UNORM by `tests/tests/depth_bias.rs`) and D24/D16
//!   quantisation: [`raster`], [`target`].
//! - Depth-comparison (shadow map) sampling, NEAREST and 2x2 LINEAR PCF, bit-exact with
//!   lavapipe (confirmed by `tests/tests/shadow_sampling.rs`): [`shadow`].
//! - unorm8 conversion, blending (`mul_norm8`, and the lerp llvmpipe uses for
//!   complementary factors, by reading), resolve: [`color`].
//!
//! Not modelled: lines, points, sample-rate shading (shading is once per pixel),
//! centroid/noperspective interpolation, llvmpipe's linear fast path for shader-less
//! B8G8R8A8 single-sample draws.
//!
//! ```
//! use reference::*;
//! let mut target = Target::new(64, 64, Samples::X1).unwrap();
//! let mut pipeline = Pipeline::new(Viewport::full(64, 64));
//! pipeline.blend = BlendMode::Additive;
//! target.enable_hit_counting();
//! let tri = [
//!     ClipVertex::new([-1.0, -1.0, 0.5, 1.0], []),
//!     ClipVertex::new([-1.0, 1.0, 0.5, 1.0], []),
//!     ClipVertex::new([1.0, -1.0, 0.5, 1.0], []),
//! ];
//! let shader = |f: &Fragment<0>| Some([f.primitive_id as f32 / 255.0, 0.0, 0.0, 1.0]);
//! let stats = draw(&mut target, &pipeline, &tri, None, &shader).unwrap();
//! assert_eq!(stats.rasterized, 1);
//! assert_eq!(target.covered_samples(0, 0), 1);
//! assert_eq!(target.covered_samples(63, 63), 0);
//! ```

// The only `unsafe`: calling the AVX2/FMA build of the tile rasteriser after run-time
// feature detection (`raster::raster_bin`), and the host's `rsqrtps` (`cpu::host_rsqrtps`).
#![deny(unsafe_code)]
#![warn(missing_docs)]

pub mod clip;
pub mod color;
pub mod cpu;
mod error;
pub mod fixed;
pub mod gpu_math;
pub mod interp;
pub mod pipeline;
pub mod raster;
pub mod shadow;
pub mod target;
pub mod texture;

pub use clip::{ClipVertex, WindowVertex};
pub use color::BlendMode;
pub use error::Error;
pub use pipeline::{
    CompareOp, CullMode, DepthBias, DepthState, FrontFace, Pipeline, Rect, Viewport,
};
pub use raster::{
    draw, draw_with_vertex_shader, DepthOnly, DrawStats, FlatColor, Fragment, FragmentShader,
    IdColor, InterpolatedColor,
};
pub use target::{DepthFormat, Samples, Target};
pub use texture::{CubeMap, Filter, Sampler, Texture2D, Wrap};
