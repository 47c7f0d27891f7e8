//! Compiles the techniques' own shaders (`techniques/shaders/`) to SPIR-V and embeds
//! them (see src/shaders.rs), with the engine's compile options so both crates compile
//! GLSL alike. A compile error fails the build with the file, line and compiler message.

// The engine's options, shared by its build script and its runtime compiler; included
// by path so this crate compiles shaders exactly as the engine does without a build
// dependency on the engine (which would build it a second time, for the host).
#[path = "../engine/src/shader_options.rs"]
mod shader_options;

use std::fmt::Write as _;
use std::path::PathBuf;

fn main() {
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap());
    let shader_dir = manifest.join("shaders");
    let out_dir = PathBuf::from(std::env::var("OUT_DIR").unwrap());
    println!("cargo:rerun-if-changed={}", shader_dir.display());
    println!("cargo:rerun-if-changed=../engine/src/shader_options.rs");

    let mut entries: Vec<PathBuf> = std::fs::read_dir(&shader_dir)
        .map(|d| d.filter_map(|e| e.ok().map(|e| e.path())).collect())
        .unwrap_or_default();
    entries.sort();
    let compiler = shaderc::Compiler::new().expect("shaderc compiler unavailable");
    let mut table = String::new();
    let mut consts = String::new();
    let mut failed = false;
    for path in &entries {
        println!("cargo:rerun-if-changed={}", path.display());
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let source =
            std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        // Every file's source is embedded too (includes as well), for tools that show or
        // recompile it without the checkout.
        writeln!(table, "    ({name:?}, {source:?}),").unwrap();
        let Some(kind) = shader_options::shader_kind(path) else {
            continue;
        };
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
                let ident = name.replace('.', "_").to_uppercase();
                writeln!(
                    consts,
                    "/// `shaders/{name}`, compiled.\npub static {ident}: Shader = Shader {{ name: {name:?}, spirv: include_bytes!({:?}) }};",
                    spv.display().to_string()
                )
                .unwrap();
            }
            Err(e) => {
                failed = true;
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
    let out = format!(
        "{consts}\n/// (file name, GLSL source) of every file in `shaders/`.\npub static SOURCES: &[(&str, &str)] = &[\n{table}];\n"
    );
    std::fs::write(out_dir.join("technique_shaders.rs"), out).unwrap();
    if failed {
        std::process::exit(1);
    }
}
