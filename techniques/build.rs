//! Compiles the techniques' own shaders (`techniques/shaders/`) to SPIR-V and embeds
//! them as every crate does (`shader_build::embed_crate_shaders`, see src/shaders.rs), and
//! `phong.frag` once more per variant of src/phong/variants.rs with its defines. A
//! compile error fails the build with the file, line and compiler message.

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
    let shader_dir = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap()).join("shaders");
    let out_dir = PathBuf::from(std::env::var("OUT_DIR").unwrap());
    println!("cargo:rerun-if-changed=src/phong/variants.rs");
    let files = shader_build::embed_crate_shaders("techniques");

    // The variants: the plain one is the folder's; the others are compiled here.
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
        let shader = shader_build::shader_literal(variants::STAGE, defines, &spv, &stage.source);
        writeln!(list, "    {shader},").unwrap();
    }
    if failed {
        std::process::exit(1);
    }
    let out = format!(
        "/// `techniques/shaders/{stage}` compiled once per entry of \
         `phong::variants::VARIANTS`, in its order, with that entry's defines.\n\
         pub static PHONG_FRAG_VARIANTS: &[Shader] = &[\n{list}];\n",
        stage = variants::STAGE
    );
    std::fs::write(out_dir.join("phong_variants.rs"), out).unwrap();
}
