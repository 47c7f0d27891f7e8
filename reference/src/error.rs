//! Error type for the reference rasteriser.

use std::fmt;

/// Everything that can go wrong when configuring or submitting a draw.
///
/// The rasteriser never panics on bad input; it reports one of these instead.
#[derive(Debug, Clone, PartialEq)]
pub enum Error {
    /// A target dimension is zero or too large for the fixed-point rasteriser.
    BadTargetSize {
        /// Requested width.
        width: u32,
        /// Requested height.
        height: u32,
    },
    /// An index points past the end of the vertex list.
    IndexOutOfRange {
        /// Position of the offending entry in the index list.
        position: usize,
        /// The index value found there.
        index: u32,
        /// Number of vertices supplied.
        vertex_count: usize,
    },
    /// The vertex or index count is not a multiple of three.
    IncompleteTriangle {
        /// The count that was supplied.
        count: usize,
    },
    /// The pipeline's sample count differs from the target's.
    SampleCountMismatch {
        /// Samples requested by the pipeline.
        pipeline: u32,
        /// Samples stored by the target.
        target: u32,
    },
    /// The viewport is not finite or exceeds lavapipe's limits (|coord| <= 32768).
    BadViewport,
    /// The pipeline's [`crate::fixed::RasterRules`] are out of range.
    BadRules {
        /// The sub-pixel bits given (1..=8 allowed).
        subpixel_bits: u32,
        /// The sample offset given, in 1/256 pixel (each in 0..32 allowed).
        sample_offset: (i32, i32),
    },
    /// A texture was constructed with inconsistent dimensions or data.
    BadTexture(&'static str),
    /// A recording of a CPU's behaviour (a fixture file) is malformed or incomplete.
    BadRecording {
        /// 1-based line where the problem was found.
        line: usize,
        /// What is wrong there.
        why: String,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::BadTargetSize { width, height } => {
                write!(f, "bad target size {width}x{height}")
            }
            Error::IndexOutOfRange {
                position,
                index,
                vertex_count,
            } => write!(
                f,
                "index {index} at position {position} is out of range for {vertex_count} vertices"
            ),
            Error::IncompleteTriangle { count } => {
                write!(f, "{count} vertices/indices do not form whole triangles")
            }
            Error::SampleCountMismatch { pipeline, target } => write!(
                f,
                "pipeline uses {pipeline} samples but the target stores {target}"
            ),
            Error::BadViewport => write!(f, "viewport is not finite or out of range"),
            Error::BadRules {
                subpixel_bits,
                sample_offset: (x, y),
            } => write!(
                f,
                "raster rules out of range: {subpixel_bits} sub-pixel bits (1..=8) and \
                 sample offset ({x}, {y})/256 px (each 0..32)"
            ),
            Error::BadTexture(why) => write!(f, "bad texture: {why}"),
            Error::BadRecording { line, why } => write!(f, "bad recording, line {line}: {why}"),
        }
    }
}

impl std::error::Error for Error {}
