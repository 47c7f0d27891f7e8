//! Compiles every shader in `../shaders` to SPIR-V and embeds it (see src/shaders.rs).
//! A compile error fails the build with the file, line and compiler message.

#[path = "shader_build.rs"]
mod shader_build;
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
    let mut table = String::from("/// (file name, SPIR-V bytes) of every shader in shaders/.\npub static EMBEDDED: &[(&str, &[u8])] = &[\n");
    for f in shader_build::compile_dir(&shader_dir, &out_dir) {
        if let Some(spv) = f.spirv {
            let spv = spv.display().to_string();
            writeln!(table, "    ({:?}, include_bytes!({spv:?})),", f.name).unwrap();
        }
    }
    table.push_str("];\n");
    std::fs::write(out_dir.join("embedded_shaders.rs"), table).unwrap();
}
