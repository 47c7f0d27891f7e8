//! The report's own shaders, compiled from `driver_report/shaders/` at build time and
//! embedded as typed [`Shader`](engine::shaders::Shader) constants ([`REPORT_COLOR_VERT`],
//! [`REPORT_PCF_FRAG`], ...); the probes it shares with the tests come from
//! [`probekit::shaders`]. [`ALL`] lists every stage, [`SOURCES`] holds every file's GLSL.

include!(concat!(env!("OUT_DIR"), "/shaders.rs"));

#[cfg(test)]
mod tests {
    #[test]
    fn every_report_stage_is_spirv_and_reflects() {
        for shader in super::ALL {
            let words = shader.words();
            let r = engine::reflect::ShaderReflection::new(shader.name, &words).unwrap();
            assert!(!r.stage.is_empty(), "{}", shader.name);
        }
    }
}
