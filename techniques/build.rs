//! Compiles the techniques' own shaders (`techniques/shaders/`) to SPIR-V and embeds
//! them (see src/shaders.rs), with the engine's compile options so both crates compile
//! GLSL alike. A compile error fails the build with the file, line and compiler message.

// The engine's options, shared by its build script and its runtime compiler; included
// by path so this crate compiles shaders exactly as the engine does without a build
// dependency on the engine (which would build it a second time, for the host).
#[path = "../engine/src/shader_options.rs"]
mod shader_options;
// The compile loop, shared with the engine's build script the same way.
#[path = "../engine/shader_build.rs"]
mod shader_build;

use std::fmt::Write as _;
use std::path::PathBuf;

fn main() {
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap());
    let shader_dir = manifest.join("shaders");
    let out_dir = PathBuf::from(std::env::var("OUT_DIR").unwrap());
    println!("cargo:rerun-if-changed={}", shader_dir.display());
    println!("cargo:rerun-if-changed=../engine/src/shader_options.rs");
    println!("cargo:rerun-if-changed=../engine/shader_build.rs");
    let mut table = String::new();
    let mut consts = String::new();
    for f in shader_build::compile_dir(&shader_dir, &out_dir) {
        let name = &f.name;
        // Every file's source is embedded too (includes as well), for tools that show or
        // recompile it without the checkout.
        writeln!(table, "    ({name:?}, {:?}),", f.source).unwrap();
        if let Some(spv) = f.spirv {
            let ident = name.replace('.', "_").to_uppercase();
            writeln!(
                consts,
                "/// `shaders/{name}`, compiled.\npub static {ident}: Shader = Shader {{ name: {name:?}, spirv: include_bytes!({:?}), glsl: {:?} }};",
                spv.display().to_string(),
                f.source
            )
            .unwrap();
        }
    }
    let out = format!(
        "{consts}\n/// (file name, GLSL source) of every file in `shaders/`.\npub static SOURCES: &[(&str, &str)] = &[\n{table}];\n"
    );
    std::fs::write(out_dir.join("technique_shaders.rs"), out).unwrap();
}
