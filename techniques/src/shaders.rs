//! The techniques' shaders, compiled from `techniques/shaders/` at build time and
//! embedded: one typed constant per stage ([`PHONG_VERT`], [`SHADOW_VERT`], ...), so a
//! pipeline names its shader by a constant rather than a string, and nothing is read
//! from the checkout at run time. The Phong fragment stage is built once per variant of
//! [`crate::phong::variants::VARIANTS`] with that variant's defines
//! ([`PHONG_FRAG_VARIANTS`], looked up by [`crate::phong::Effects::shader`]).
//! [`SOURCES`] holds the GLSL of every file (includes too); [`Shader::compile_from`]
//! recompiles a stage from a directory the caller names (hot reload), with the engine's
//! compile options and the stage's defines.

// The one shader type every crate's generated constants instantiate.
pub use engine::shaders::Shader;

include!(concat!(env!("OUT_DIR"), "/shaders.rs"));
include!(concat!(env!("OUT_DIR"), "/phong_variants.rs"));

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    #[test]
    fn every_stage_is_embedded_as_spirv_with_its_source() {
        for s in [
            PHONG_VERT,
            PHONG_FRAG,
            PHONG_FRAG_VARIANTS[6],
            SHADOW_VERT,
            SKYBOX_VERT,
            SKYBOX_FRAG,
            ENVMAP_VERT,
            ENVMAP_FRAG,
        ] {
            assert_eq!(s.words()[0], 0x0723_0203, "{}", s.name);
            // The variants' `main` is in an include (phong_main.glsl), so check the header.
            assert!(s.source().starts_with("#version 450"), "{}", s.name);
        }
        let source = |name: &str| SOURCES.iter().find(|(n, _)| *n == name).map(|(_, s)| *s);
        assert!(source("phong_main.glsl").is_some_and(|s| s.contains("void main")));
        assert!(source("phong_fx.glsl").is_some());
    }

    #[test]
    fn every_phong_variant_is_built_with_its_defines_and_recompiles_alike() {
        use crate::phong::variants::{STAGE, VARIANTS};
        assert_eq!(PHONG_FRAG_VARIANTS.len(), VARIANTS.len());
        assert_eq!(PHONG_FRAG_VARIANTS[0], PHONG_FRAG);
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
        for (i, (s, defines)) in PHONG_FRAG_VARIANTS.iter().zip(VARIANTS).enumerate() {
            assert_eq!((s.name, s.defines), (STAGE, *defines));
            // Hot reload passes the same defines: the same source gives the same words.
            assert_eq!(s.compile_from(&root).unwrap(), s.words(), "{}", s.label());
            for other in &PHONG_FRAG_VARIANTS[..i] {
                assert_ne!(s.spirv, other.spirv, "{} = {}", s.label(), other.label());
            }
        }
        assert_eq!(
            PHONG_FRAG_VARIANTS[6].label(),
            "phong.frag FX_SHADOW_2D FX_SHADOW_CUBE FX_ENV"
        );
    }

    #[test]
    fn a_stage_recompiles_from_a_source_root_the_caller_names() {
        let dir = std::env::temp_dir().join(format!("techniques-shaders-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for (name, text) in SOURCES {
            std::fs::write(dir.join(name), text).unwrap();
        }
        assert_eq!(SHADOW_VERT.compile_from(&dir).unwrap()[0], 0x0723_0203);
        // A broken copy fails with the file and line, not with the embedded code.
        std::fs::write(dir.join("shadow.vert"), "#version 450\nvoid main() { x }\n").unwrap();
        let err = SHADOW_VERT.compile_from(&dir).unwrap_err().to_string();
        assert!(err.contains("shadow.vert"), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
