//! The techniques' shaders, compiled from `techniques/shaders/` at build time and
//! embedded: one typed constant per stage ([`PHONG_VERT`], [`SHADOW_VERT`], ...), so a
//! pipeline names its shader by a constant rather than a string, and nothing is read
//! from the checkout at run time. The Phong fragment stage is built once per variant of
//! [`crate::phong::variants::VARIANTS`] with that variant's defines
//! ([`PHONG_FRAG_VARIANTS`], looked up by [`crate::phong::Effects::shader`]).
//! [`SOURCES`] holds the GLSL of every file (includes too); [`Shader::compile_from`]
//! recompiles a stage from a directory the caller names (hot reload), with the engine's
//! compile options and the stage's defines.

use engine::shaders::ShaderCompiler;
use std::path::Path;

/// One compiled shader stage.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shader {
    /// File name in `techniques/shaders/` (its extension is the stage).
    pub name: &'static str,
    /// The defines it was compiled with, in order (a variant of a stage; empty for most).
    pub defines: &'static [&'static str],
    /// SPIR-V as compiled by the build script (little-endian words).
    pub spirv: &'static [u8],
}

impl Shader {
    /// The SPIR-V words (the embedded bytes are not 4-aligned, so they are copied).
    pub fn words(&self) -> Vec<u32> {
        let words: Vec<u32> = self
            .spirv
            .chunks_exact(4)
            .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect();
        // The build script wrote shaderc's output as is: the magic number is always there.
        debug_assert_eq!(words.first(), Some(&0x0723_0203), "{}", self.name);
        words
    }

    /// The file name and defines, for pipeline names and messages
    /// (`phong.frag FX_SHADOW_2D FX_ENV`).
    pub fn label(&self) -> String {
        std::iter::once(self.name)
            .chain(self.defines.iter().copied())
            .collect::<Vec<_>>()
            .join(" ")
    }

    /// The GLSL source the embedded SPIR-V was compiled from (before its defines).
    pub fn source(&self) -> &'static str {
        SOURCES
            .iter()
            .find(|(n, _)| *n == self.name)
            .map_or("", |(_, s)| s)
    }

    /// Compiles this stage again from `root/<name>` (includes resolved against `root`),
    /// with the options and defines of the build: for hot reload from a source tree the
    /// application chooses, never from a path baked in at build time.
    pub fn compile_from(&self, root: &Path) -> engine::Result<Vec<u32>> {
        ShaderCompiler::new(root)?.compile_file_with(&root.join(self.name), self.defines)
    }
}

include!(concat!(env!("OUT_DIR"), "/technique_shaders.rs"));

#[cfg(test)]
mod tests {
    use super::*;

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
