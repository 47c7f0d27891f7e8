//! `driver_report`: every Vulkan device and the software reference, probed and measured.
//!
//! - [`model`]: the report as data (`report.json`);
//! - [`probes`]: the rendered experiments, each with a known answer;
//! - [`shaders`]: the report's own GLSL (`driver_report/shaders/`), as typed constants;
//! - [`images`]: pictures, difference images, FLIP maps and statistics;
//! - [`html`]: `index.html`, a static page with no scripts beyond one that counts loaded
//!   images for the browser test;
//! - [`baseline`]: comparison with an earlier report (new, fixed, regressed, changed),
//!   merging reports from several machines, and expectations of known differences.

#![forbid(unsafe_code)]

pub mod baseline;
pub mod html;
pub mod images;
pub mod model;
pub mod probes;
pub mod shaders;
