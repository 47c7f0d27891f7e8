// Shared by build.rs (via #[path]) and the runtime compiler, so both compile GLSL the same way.

/// Compile options used for every shader: Vulkan 1.3 / SPIR-V 1.6, `#include` resolved
/// against `include_dir` (and relative to the including file), debug info kept so
/// validation messages can name source lines, performance optimisation.
pub fn compile_options(
    include_dir: std::path::PathBuf,
) -> Option<shaderc::CompileOptions<'static>> {
    let mut options = shaderc::CompileOptions::new().ok()?;
    options.set_target_env(
        shaderc::TargetEnv::Vulkan,
        shaderc::EnvVersion::Vulkan1_3 as u32,
    );
    options.set_target_spirv(shaderc::SpirvVersion::V1_6);
    options.set_source_language(shaderc::SourceLanguage::GLSL);
    options.set_optimization_level(shaderc::OptimizationLevel::Performance);
    options.set_generate_debug_info();
    options.set_warnings_as_errors();
    options.set_include_callback(move |requested, kind, requesting, _depth| {
        let base = match kind {
            shaderc::IncludeType::Relative => std::path::Path::new(requesting)
                .parent()
                .map(|p| p.to_path_buf())
                .unwrap_or_else(|| include_dir.clone()),
            shaderc::IncludeType::Standard => include_dir.clone(),
        };
        let mut path = base.join(requested);
        if !path.exists() {
            path = include_dir.join(requested);
        }
        match std::fs::read_to_string(&path) {
            Ok(content) => Ok(shaderc::ResolvedInclude {
                resolved_name: path.display().to_string(),
                content,
            }),
            Err(e) => Err(format!(
                "cannot include '{requested}' (looked at {}): {e}",
                path.display()
            )),
        }
    });
    Some(options)
}

/// [`compile_options`] with `defines` (`NAME` or `NAME=VALUE`), in order, as if each were
/// a `#define` after the `#version` line: one source builds every variant of a stage.
pub fn compile_options_with(
    include_dir: std::path::PathBuf,
    defines: &[&str],
) -> Option<shaderc::CompileOptions<'static>> {
    let mut options = compile_options(include_dir)?;
    for d in defines {
        match d.split_once('=') {
            Some((name, value)) => options.add_macro_definition(name, Some(value)),
            None => options.add_macro_definition(d, None),
        }
    }
    Some(options)
}

/// Shader stage from a file extension.
pub fn shader_kind(path: &std::path::Path) -> Option<shaderc::ShaderKind> {
    match path.extension()?.to_str()? {
        "vert" => Some(shaderc::ShaderKind::Vertex),
        "frag" => Some(shaderc::ShaderKind::Fragment),
        "comp" => Some(shaderc::ShaderKind::Compute),
        "geom" => Some(shaderc::ShaderKind::Geometry),
        _ => None,
    }
}

/// First `file:line:` position in a glslang message, for error reports.
pub fn first_error_line(message: &str) -> u32 {
    message
        .lines()
        .find_map(|l| l.split(':').nth(1).and_then(|n| n.trim().parse().ok()))
        .unwrap_or(0)
}
