//! Compiles every shader in `../shaders` to SPIR-V and embeds it (see src/shaders.rs).
//! A compile error fails the build with the file, line and compiler message.

#[path = "src/shader_options.rs"]
mod shader_options;

use std::fmt::Write as _;
use std::path::PathBuf;

fn main() {
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap());
    let shader_dir = manifest.join("..").join("shaders");
    // Canonical, so error messages show `.../shaders/x.frag` rather than `engine/../`.
    let shader_dir = shader_dir.canonicalize().unwrap_or(shader_dir);
    let out_dir = PathBuf::from(std::env::var("OUT_DIR").unwrap());
    println!("cargo:rerun-if-changed={}", shader_dir.display());

    let mut entries: Vec<PathBuf> = std::fs::read_dir(&shader_dir)
        .map(|d| d.filter_map(|e| e.ok().map(|e| e.path())).collect())
        .unwrap_or_default();
    entries.sort();
    let compiler = shaderc::Compiler::new().expect("shaderc compiler unavailable");
    let mut table = String::from("/// (file name, SPIR-V bytes) of every shader in shaders/.\npub static EMBEDDED: &[(&str, &[u8])] = &[\n");
    let mut failed = false;
    for path in &entries {
        println!("cargo:rerun-if-changed={}", path.display());
        let Some(kind) = shader_options::shader_kind(path) else {
            continue;
        };
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let source =
            std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let options = shader_options::compile_options(shader_dir.clone()).expect("shaderc options");
        match compiler.compile_into_spirv(
            &source,
            kind,
            &path.display().to_string(),
            "main",
            Some(&options),
        ) {
            Ok(artifact) => {
                let spv = out_dir.join(format!("{name}.spv"));
                std::fs::write(&spv, artifact.as_binary_u8()).unwrap();
                writeln!(
                    table,
                    "    ({name:?}, include_bytes!({:?})),",
                    spv.display().to_string()
                )
                .unwrap();
            }
            Err(e) => {
                failed = true;
                // The message already carries file:line: prefixes from glslang.
                let text = e.to_string();
                let first = text
                    .lines()
                    .find(|l| l.contains("error:"))
                    .unwrap_or("compile error");
                eprintln!(
                    "error: shader {} failed to compile (line {}):\n{text}",
                    path.display(),
                    shader_options::first_error_line(&text)
                );
                println!("cargo:warning={first}");
            }
        }
    }
    table.push_str("];\n");
    std::fs::write(out_dir.join("embedded_shaders.rs"), table).unwrap();
    if failed {
        std::process::exit(1);
    }
}
