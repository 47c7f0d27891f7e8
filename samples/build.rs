//! Compiles this crate's own shaders (`samples/shaders/`) into typed constants (see
//! src/shaders.rs); a compile error fails the build with the file, line and message.

// The engine's compile options and the shared compile loop, by path (no build
// dependency on the engine).
#[path = "../engine/shader_build.rs"]
mod shader_build;
#[path = "../engine/src/shader_options.rs"]
mod shader_options;

fn main() {
    shader_build::embed_crate_shaders("samples");
}
