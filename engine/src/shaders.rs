//! Shaders: the [`Shader`] type every crate's build script instantiates for the stages it
//! embeds (each crate compiles its own `shaders/` folder through `engine/shader_build.rs`
//! and exposes typed constants such as `probekit::shaders::AGREE_VERT`), and a runtime
//! compiler with the same options (for hot reload and for tests of compile errors).
//!
//! The engine embeds no shader of its own and bakes no source path in: a runtime compile
//! resolves `#include` against the root its caller passes to [`ShaderCompiler::new`]
//! (an application takes it from its command line or from `ENGINE_SHADER_ROOT`, see
//! [`SHADER_ROOT_VAR`]).

#[path = "shader_options.rs"]
mod shader_options;

use crate::error::{EngineError, Result};
use std::path::{Path, PathBuf};

/// The environment variable applications read a shader source root from for hot reload
/// (see [`root_from_env`]).
pub const SHADER_ROOT_VAR: &str = "ENGINE_SHADER_ROOT";

/// The shader source root named by `ENGINE_SHADER_ROOT`, for applications that recompile
/// shaders at run time; an error naming the variable when it is unset or empty.
pub fn root_from_env() -> Result<PathBuf> {
    match std::env::var_os(SHADER_ROOT_VAR) {
        Some(v) if !v.is_empty() => Ok(PathBuf::from(v)),
        _ => Err(EngineError::ShaderRootUnset(SHADER_ROOT_VAR)),
    }
}

/// One compiled shader stage, embedded by a crate's build script: the generated
/// `shaders` module of each crate holds one `static` of this type per stage.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shader {
    /// File name in the crate's `shaders/` folder (its extension is the stage).
    pub name: &'static str,
    /// SPIR-V as compiled by the build script (little-endian words).
    pub spirv: &'static [u8],
    /// The GLSL the SPIR-V was compiled from (includes not expanded).
    pub glsl: &'static str,
    /// The defines it was compiled with, in order (a variant of a stage; empty for most).
    pub defines: &'static [&'static str],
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

    /// The GLSL source the embedded SPIR-V was compiled from (before its defines).
    pub fn source(&self) -> &'static str {
        self.glsl
    }

    /// The file name and defines, for pipeline names and messages
    /// (`phong.frag FX_SHADOW_2D FX_ENV`).
    pub fn label(&self) -> String {
        std::iter::once(self.name)
            .chain(self.defines.iter().copied())
            .collect::<Vec<_>>()
            .join(" ")
    }

    /// Compiles this stage again from `root/<name>` (includes resolved against `root`),
    /// with the options and defines of the build: for hot reload from a source tree the
    /// application chooses, never from a path baked in at build time.
    pub fn compile_from(&self, root: &Path) -> Result<Vec<u32>> {
        ShaderCompiler::new(root)?.compile_file_with(&root.join(self.name), self.defines)
    }
}

/// Compiles GLSL at run time with the build's options.
pub struct ShaderCompiler {
    compiler: shaderc::Compiler,
    include_dir: PathBuf,
}

impl ShaderCompiler {
    /// A compiler resolving `#include` against `include_dir`: a shader source root the
    /// caller chooses (e.g. from [`root_from_env`]); `"."` where sources include nothing.
    pub fn new(include_dir: impl Into<PathBuf>) -> Result<Self> {
        let compiler = shaderc::Compiler::new().map_err(|e| EngineError::ShaderCompile {
            file: String::new(),
            line: 0,
            message: format!("shaderc compiler could not be created: {e}"),
        })?;
        Ok(Self {
            compiler,
            include_dir: include_dir.into(),
        })
    }

    /// Compiles the file at `path`; its stage comes from the extension (.vert, .frag, .comp).
    pub fn compile_file(&self, path: &Path) -> Result<Vec<u32>> {
        self.compile_file_with(path, &[])
    }

    /// [`ShaderCompiler::compile_file`] with `defines` (`NAME` or `NAME=VALUE`, in order,
    /// as the build script passes them): one variant of a stage built from one source.
    pub fn compile_file_with(&self, path: &Path, defines: &[&str]) -> Result<Vec<u32>> {
        let source = std::fs::read_to_string(path).map_err(|source| EngineError::Io {
            path: path.to_owned(),
            source,
        })?;
        self.compile_source_with(&source, path, defines)
    }

    /// Compiles `source` as if it were the file `path`.
    pub fn compile_source(&self, source: &str, path: &Path) -> Result<Vec<u32>> {
        self.compile_source_with(source, path, &[])
    }

    /// [`ShaderCompiler::compile_source`] with `defines`, as [`ShaderCompiler::compile_file_with`].
    pub fn compile_source_with(
        &self,
        source: &str,
        path: &Path,
        defines: &[&str],
    ) -> Result<Vec<u32>> {
        let file = path.display().to_string();
        let kind = shader_options::shader_kind(path).ok_or_else(|| EngineError::ShaderCompile {
            file: file.clone(),
            line: 0,
            message: "unknown shader stage (use .vert, .frag, .comp or .geom)".into(),
        })?;
        let options = shader_options::compile_options_with(self.include_dir.clone(), defines)
            .ok_or_else(|| EngineError::ShaderCompile {
                file: file.clone(),
                line: 0,
                message: "shaderc options could not be created".into(),
            })?;
        self.compiler
            .compile_into_spirv(source, kind, &file, "main", Some(&options))
            .map(|a| a.as_binary().to_vec())
            .map_err(|e| {
                let message = e.to_string();
                EngineError::ShaderCompile {
                    line: shader_options::first_error_line(&message),
                    file,
                    message,
                }
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh directory for one test's sources.
    fn scratch(test: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("engine-{test}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn a_shader_constant_gives_words_and_source() {
        let c = ShaderCompiler::new(".").unwrap();
        let glsl = "#version 450\nvoid main() { gl_Position = vec4(0.0); }\n";
        let words = c.compile_source(glsl, Path::new("t.vert")).unwrap();
        let bytes: Vec<u8> = words.iter().flat_map(|w| w.to_le_bytes()).collect();
        let shader = Shader {
            name: "t.vert",
            spirv: Box::leak(bytes.into_boxed_slice()),
            glsl,
            defines: &[],
        };
        assert_eq!(shader.words(), words);
        assert_eq!(shader.words()[0], 0x0723_0203);
        assert_eq!(shader.source(), glsl);
        // Recompiled from a root the caller names, not from the embedded code.
        let dir = scratch("constant");
        std::fs::write(dir.join("t.vert"), glsl).unwrap();
        assert_eq!(shader.compile_from(&dir).unwrap()[0], 0x0723_0203);
        std::fs::write(dir.join("t.vert"), "#version 450\nvoid main() { x }\n").unwrap();
        let err = shader.compile_from(&dir).unwrap_err().to_string();
        assert!(err.contains("t.vert"), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn runtime_compile_reports_file_and_line() {
        let c = ShaderCompiler::new(".").unwrap();
        let src = "#version 450\nvoid main() {\n  gl_Position = vec4(1.0)\n}\n";
        match c.compile_source(src, Path::new("broken.vert")) {
            Err(EngineError::ShaderCompile {
                file,
                line,
                message,
            }) => {
                assert_eq!(file, "broken.vert");
                assert_eq!(line, 4, "{message}");
                assert!(message.contains("broken.vert"), "{message}");
            }
            other => panic!("expected a compile error, got {other:?}"),
        }
    }

    #[test]
    fn runtime_compile_passes_defines_in_order() {
        let c = ShaderCompiler::new(".").unwrap();
        let src = "#version 450\n#if !defined(A) || B != 2\n#error needs A and B equal to 2\n#endif\nvoid main() {}\n";
        let path = Path::new("defines.frag");
        assert!(c.compile_source_with(src, path, &["A", "B=2"]).is_ok());
        let err = c.compile_source(src, path).unwrap_err().to_string();
        assert!(err.contains("needs A and B equal to 2"), "{err}");
    }

    #[test]
    fn runtime_compile_resolves_an_include_against_the_root() {
        let dir = scratch("include");
        std::fs::write(dir.join("common.glsl"), "const float HALF = 0.5;\n").unwrap();
        let frag = "#version 450\n#include \"common.glsl\"\nlayout(location = 0) out vec4 c;\nvoid main() { c = vec4(HALF); }\n";
        std::fs::write(dir.join("t.frag"), frag).unwrap();
        let c = ShaderCompiler::new(&dir).unwrap();
        let words = c.compile_file(&dir.join("t.frag")).unwrap();
        assert_eq!(words[0], 0x0723_0203);
        // Compiled from source elsewhere, the include still resolves against the root.
        assert!(c.compile_source(frag, Path::new("elsewhere.frag")).is_ok());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_root_variable_is_named_when_unset() {
        // Only the unset case: setting the variable would race other tests' threads.
        if std::env::var_os(SHADER_ROOT_VAR).is_none() {
            let err = root_from_env().unwrap_err().to_string();
            assert!(err.contains("ENGINE_SHADER_ROOT"), "{err}");
        }
    }
}
