//! The compile loop every crate's build script shares (each crate compiles its own
//! `shaders/` folder: techniques, probekit, integration, driver_report, samples), included
//! by path as `src/shader_options.rs` is, so every crate compiles GLSL alike without a
//! build dependency on the engine: every file of a folder, sorted, with its source; each
//! stage compiled with the engine's options into `OUT_DIR/<name>.spv`; every compile error
//! printed with its file and line, and then the build fails. [`embed_crate_shaders`] then
//! writes the typed `engine::shaders::Shader` constants a crate's `shaders` module includes;
//! [`compile_stage`] compiles one stage with a list of defines, for the variants of a stage
//! built from one source.

use crate::shader_options;
use std::path::{Path, PathBuf};

/// One file of a shader folder.
pub struct ShaderFile {
    /// File name (its extension is the stage; includes have none of a stage).
    pub name: String,
    /// The GLSL.
    pub source: String,
    /// The compiled SPIR-V's path, for stages (`None` for includes).
    pub spirv: Option<PathBuf>,
}

/// Compiles the stage `source` (the file `path`, includes resolved against `dir`) with
/// `defines` (`NAME` or `NAME=VALUE`, in order) into `spv`. A compile error is printed
/// with its file, line and defines, and gives `false`, so a build reports every error
/// before it fails.
pub fn compile_stage(
    compiler: &shaderc::Compiler,
    dir: &Path,
    path: &Path,
    source: &str,
    defines: &[&str],
    spv: &Path,
) -> bool {
    let file = path.display().to_string();
    let kind = shader_options::shader_kind(path)
        .unwrap_or_else(|| panic!("{file}: not a shader stage (.vert, .frag, .comp, .geom)"));
    let options =
        shader_options::compile_options_with(dir.to_path_buf(), defines).expect("shaderc options");
    match compiler.compile_into_spirv(source, kind, &file, "main", Some(&options)) {
        Ok(artifact) => {
            std::fs::write(spv, artifact.as_binary_u8()).unwrap();
            true
        }
        Err(e) => {
            // The message already carries file:line: prefixes from glslang.
            let text = e.to_string();
            let first = text
                .lines()
                .find(|l| l.contains("error:"))
                .unwrap_or("compile error");
            let line = shader_options::first_error_line(&text);
            let with = if defines.is_empty() {
                String::new()
            } else {
                format!(" with {}", defines.join(" "))
            };
            eprintln!("error: shader {file}{with} failed to compile (line {line}):\n{text}");
            println!("cargo:warning={first}{with}");
            false
        }
    }
}

/// Compiles every stage in `dir` into `out_dir` and returns every file, or exits the
/// build with status 1 once all errors are printed.
pub fn compile_dir(dir: &Path, out_dir: &Path) -> Vec<ShaderFile> {
    println!("cargo:rerun-if-changed={}", dir.display());
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|d| d.filter_map(|e| e.ok().map(|e| e.path())).collect())
        .unwrap_or_default();
    entries.sort();
    let compiler = shaderc::Compiler::new().expect("shaderc compiler unavailable");
    let mut files = Vec::new();
    let mut failed = false;
    for path in entries {
        println!("cargo:rerun-if-changed={}", path.display());
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let source =
            std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let mut spirv = None;
        if shader_options::shader_kind(&path).is_some() {
            let spv = out_dir.join(format!("{name}.spv"));
            if compile_stage(&compiler, dir, &path, &source, &[], &spv) {
                spirv = Some(spv);
            } else {
                failed = true;
            }
        }
        files.push(ShaderFile {
            name,
            source,
            spirv,
        });
    }
    if failed {
        std::process::exit(1);
    }
    files
}

/// The whole build script of a crate that embeds its `shaders/` folder: compiles it and
/// writes `OUT_DIR/shaders.rs`, for the crate's `shaders` module to `include!`, with one
/// `engine::shaders::Shader` static per stage (`probe_math.frag` gives `PROBE_MATH_FRAG`),
/// `ALL` (every stage) and `SOURCES` (every file's GLSL, includes too).
/// `crate_dir` names the crate's folder in the constants' docs. Returns the folder's
/// files, for build scripts that compile more from them (the techniques' variants).
pub fn embed_crate_shaders(crate_dir: &str) -> Vec<ShaderFile> {
    use std::fmt::Write as _;
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap());
    let out_dir = PathBuf::from(std::env::var("OUT_DIR").unwrap());
    println!("cargo:rerun-if-changed=../engine/src/shader_options.rs");
    println!("cargo:rerun-if-changed=../engine/shader_build.rs");
    let (mut consts, mut all, mut sources) = (String::new(), String::new(), String::new());
    let files = compile_dir(&manifest.join("shaders"), &out_dir);
    for f in &files {
        let name = &f.name;
        writeln!(sources, "    ({name:?}, {:?}),", f.source).unwrap();
        if let Some(spv) = &f.spirv {
            let ident = name.replace('.', "_").to_uppercase();
            let shader = shader_literal(name, &[], spv, &f.source);
            writeln!(
                consts,
                "/// `{crate_dir}/shaders/{name}`, compiled.\npub static {ident}: engine::shaders::Shader = {shader};"
            )
            .unwrap();
            writeln!(all, "    &{ident},").unwrap();
        }
    }
    let out = format!(
        "{consts}\n/// Every stage in `{crate_dir}/shaders/`.\npub static ALL: &[&engine::shaders::Shader] = &[\n{all}];\n\n/// (file name, GLSL source) of every file in `{crate_dir}/shaders/`.\npub static SOURCES: &[(&str, &str)] = &[\n{sources}];\n"
    );
    std::fs::write(out_dir.join("shaders.rs"), out).unwrap();
    files
}

/// An `engine::shaders::Shader { .. }` expression for a generated file: the stage `name`
/// compiled with `defines` into `spv`, from `glsl`.
pub fn shader_literal(name: &str, defines: &[&str], spv: &Path, glsl: &str) -> String {
    format!(
        "engine::shaders::Shader {{ name: {name:?}, spirv: include_bytes!({:?}), glsl: {glsl:?}, defines: &{defines:?} }}",
        spv.display().to_string()
    )
}
