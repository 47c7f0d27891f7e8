//! Shaders: SPIR-V embedded at build time from `shaders/`, and a runtime compiler with the
//! same options (for hot reload and for tests of compile errors).

#[path = "shader_options.rs"]
mod shader_options;

use crate::error::{EngineError, Result};
use std::path::{Path, PathBuf};

include!(concat!(env!("OUT_DIR"), "/embedded_shaders.rs"));

/// SPIR-V words of the embedded shader `name` (e.g. `"triangle.vert"`).
pub fn spirv(name: &str) -> Result<Vec<u32>> {
    let bytes = EMBEDDED
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, b)| *b)
        .ok_or_else(|| EngineError::UnknownShader(name.to_owned()))?;
    words(bytes).ok_or_else(|| EngineError::UnknownShader(format!("{name} (not valid SPIR-V)")))
}

/// Converts SPIR-V bytes to words, checking length and magic number.
fn words(bytes: &[u8]) -> Option<Vec<u32>> {
    if bytes.len() % 4 != 0 {
        return None;
    }
    let words: Vec<u32> = bytes
        .chunks_exact(4)
        .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    (words.first() == Some(&0x0723_0203)).then_some(words)
}

/// The directory holding the GLSL sources in this checkout.
pub fn source_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join("shaders")
}

/// Compiles GLSL at run time with the build's options.
pub struct ShaderCompiler {
    compiler: shaderc::Compiler,
    include_dir: PathBuf,
}

impl ShaderCompiler {
    /// A compiler resolving `#include` against `include_dir` (usually [`source_dir`]).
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

    #[test]
    fn embedded_shaders_are_spirv() {
        let v = spirv("triangle.vert").unwrap();
        assert_eq!(v[0], 0x0723_0203);
        assert!(matches!(
            spirv("nope.frag"),
            Err(EngineError::UnknownShader(_))
        ));
    }

    #[test]
    fn runtime_compile_reports_file_and_line() {
        let c = ShaderCompiler::new(source_dir()).unwrap();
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
        let c = ShaderCompiler::new(source_dir()).unwrap();
        let src = "#version 450\n#if !defined(A) || B != 2\n#error needs A and B equal to 2\n#endif\nvoid main() {}\n";
        let path = Path::new("defines.frag");
        assert!(c.compile_source_with(src, path, &["A", "B=2"]).is_ok());
        let err = c.compile_source(src, path).unwrap_err().to_string();
        assert!(err.contains("needs A and B equal to 2"), "{err}");
    }

    #[test]
    fn runtime_compile_resolves_common_include() {
        let c = ShaderCompiler::new(source_dir()).unwrap();
        let words = c.compile_file(&source_dir().join("triangle.frag")).unwrap();
        assert_eq!(words[0], 0x0723_0203);
    }
}
