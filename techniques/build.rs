//! Compiles the techniques' own shaders (`techniques/shaders/`) to SPIR-V and embeds
//! them (see src/shaders.rs), with the engine's compile options so both crates compile
//! GLSL alike, and `phong.frag` once per variant of src/phong/variants.rs with its
//! defines. A compile error fails the build with the file, line and compiler message.

// The engine's options, shared by its build script and its runtime compiler; included
// by path so this crate compiles shaders exactly as the engine does without a build
// dependency on the engine (which would build it a second time, for the host).
#[path = "../engine/src/shader_options.rs"]
mod shader_options;
// The compile loop, shared with the engine's build script the same way.
#[path = "../engine/shader_build.rs"]
mod shader_build;
// The Phong variant table, shared with `Effects::shader` the same way.
#[path = "src/phong/variants.rs"]
mod variants;

use std::fmt::Write as _;
use std::path::PathBuf;

fn main() {
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap());
    let shader_dir = manifest.join("shaders");
    let out_dir = PathBuf::from(std::env::var("OUT_DIR").unwrap());
    println!("cargo:rerun-if-changed={}", shader_dir.display());
    println!("cargo:rerun-if-changed=../engine/src/shader_options.rs");
    println!("cargo:rerun-if-changed=../engine/shader_build.rs");
    println!("cargo:rerun-if-changed=src/phong/variants.rs");
    let mut table = String::new();
    let mut consts = String::new();
    let files = shader_build::compile_dir(&shader_dir, &out_dir);
    for f in &files {
        let name = &f.name;
        // Every file's source is embedded too (includes as well), for tools that show or
        // recompile it without the checkout.
        writeln!(table, "    ({name:?}, {:?}),", f.source).unwrap();
        if let Some(spv) = &f.spirv {
            let ident = name.replace('.', "_").to_uppercase();
            writeln!(
                consts,
                "/// `shaders/{name}`, compiled.\npub static {ident}: Shader = {};",
                shader_literal(name, &[], &spv.display().to_string(), &f.source)
            )
            .unwrap();
        }
    }

    // The variants: the plain one is compile_dir's; the others are compiled here.
    let stage = files
        .iter()
        .find(|f| f.name == variants::STAGE)
        .expect("the Phong stage is in shaders/");
    let compiler = shaderc::Compiler::new().expect("shaderc compiler unavailable");
    let mut list = String::new();
    let mut failed = false;
    for defines in variants::VARIANTS {
        let spv = if defines.is_empty() {
            stage.spirv.clone().unwrap()
        } else {
            let spv = out_dir.join(format!("{}.{}.spv", variants::STAGE, defines.join(".")));
            let path = shader_dir.join(variants::STAGE);
            failed |= !shader_build::compile_stage(
                &compiler,
                &shader_dir,
                &path,
                &stage.source,
                defines,
                &spv,
            );
            spv
        };
        writeln!(
            list,
            "    {},",
            shader_literal(
                variants::STAGE,
                defines,
                &spv.display().to_string(),
                &stage.source
            )
        )
        .unwrap();
    }
    if failed {
        std::process::exit(1);
    }

    let out = format!(
        "{consts}\n/// `shaders/{stage}` compiled once per entry of `phong::variants::VARIANTS`, in \
         its order, with that entry's defines.\npub static PHONG_FRAG_VARIANTS: &[Shader] = &[\n{list}];\n\n\
         /// (file name, GLSL source) of every file in `shaders/`.\npub static SOURCES: &[(&str, &str)] = &[\n{table}];\n",
        stage = variants::STAGE
    );
    std::fs::write(out_dir.join("technique_shaders.rs"), out).unwrap();
}

/// A `Shader { .. }` expression for the generated file.
fn shader_literal(name: &str, defines: &[&str], spv: &str, glsl: &str) -> String {
    format!(
        "Shader {{ name: {name:?}, spirv: include_bytes!({spv:?}), glsl: {glsl:?}, defines: &{defines:?} }}"
    )
}
