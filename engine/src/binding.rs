//! Bindings written once: a pass's declared read is the only thing it can bind, and what
//! it binds is checked against what the shaders declare.
//!
//! (The older [`Commands::bind_resources`](crate::commands::Commands::bind_resources)
//! with [`Bind`](crate::commands::Bind), a hand-written layout and separate
//! `PassBuilder::read` calls still works; only its tests use it.)
//!
//! 1. Build the pipeline with its layout reflected from the SPIR-V
//!    ([`GraphicsPipelineDesc::reflected`](crate::pipeline::GraphicsPipelineDesc::reflected)).
//! 2. Declare each shader read on the pass with a method that returns a token:
//!    [`Pass::sampled`](crate::renderer::Pass::sampled) gives a [`SampledImage`],
//!    [`Pass::storage_image_write`](crate::renderer::Pass::storage_image_write) a
//!    [`StorageImage`], and so on. Tokens have private fields, so the only way to get
//!    one is to declare the access: reading without declaring does not compile.
//! 3. Bind the tokens with [`Commands::bind_set`](crate::commands::Commands::bind_set)
//!    and [`ShaderBind`]. The set is checked against the pipeline's reflected set: a
//!    binding the shaders declare but the pass does not give, one the pass gives but the
//!    shaders do not declare, or one given with the wrong descriptor type is a
//!    [`BindError`] naming the pass, the pipeline, the set and the binding.
//! 4. A token bound where the shaders use the binding in a stage the pass did not
//!    declare the resource for is [`BindError::StageNotDeclared`]: the graph's barrier
//!    would not reach that stage. [`Pass::uniform_in`](crate::renderer::Pass::uniform_in)
//!    declares a block for every stage of a reflected binding, with one token.
//! 5. When the pass's recording ends, every token it declared must have been bound, or
//!    the frame fails with [`BindError::DeclaredNotBound`] naming the pass and the
//!    resource.
//! 6. A set written once outside the graph (a material's block and textures) is a
//!    [`StaticSet`](crate::descriptors::StaticSet): made for a reflected set and checked
//!    like `bind_set` when it is made, then bound with
//!    [`Commands::bind_static_set`](crate::commands::Commands::bind_static_set), which
//!    checks that the pipeline declares the same set.
//!
//! ```no_run
//! # use engine::{vk, Context};
//! # use engine::graph::{ShaderStage, ImageHandle, ClearValue};
//! # use engine::renderer::Graph;
//! # use engine::binding::ShaderBind;
//! # use engine::pipeline::Pipeline;
//! # use engine::descriptors::Sampler;
//! # fn f<'cb>(g: &mut Graph<'cb>, shadow: ImageHandle, out: ImageHandle, lit: &'cb Pipeline,
//! #          sampler: &'cb Sampler) -> engine::Result<()> {
//! let mut pass = g.add_pass("lit");
//! let shadow_map = pass.sampled(shadow, ShaderStage::Fragment)?;
//! pass.color_attachment(out, Some(ClearValue::Color([0.0; 4])))?;
//! pass.render(move |cmd| {
//!     cmd.bind_graphics_pipeline(lit);
//!     cmd.bind_set(lit, 0, &[ShaderBind::Sampled(1, shadow_map, sampler)])?;
//!     cmd.draw(3, 1, 0, 0);
//!     Ok(())
//! });
//! # Ok(()) }
//! ```

use crate::descriptors::Sampler;
use crate::graph::{AccessType, PassId};
use crate::reflect::{descriptor_type_name, ReflectedSet};
use crate::resources::{Buffer, Image};
use ash::vk;
use std::sync::atomic::{AtomicU64, Ordering};

/// Where a token came from: the graph (by serial), the pass and the access's index in the
/// pass's declared accesses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(crate) struct TokenOrigin {
    pub graph: u64,
    pub pass: PassId,
    pub access: usize,
}

static GRAPH_SERIAL: AtomicU64 = AtomicU64::new(1);

/// A fresh serial for a graph, so tokens of one graph cannot be bound in another.
pub(crate) fn next_graph_serial() -> u64 {
    GRAPH_SERIAL.fetch_add(1, Ordering::Relaxed)
}

macro_rules! token {
    ($(#[$doc:meta])* $name:ident) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        pub struct $name {
            pub(crate) origin: TokenOrigin,
        }
    };
}

token!(
    /// A sampled read of a graph image declared by [`Pass::sampled`](crate::renderer::Pass::sampled):
    /// bind it as a combined image sampler with [`ShaderBind::Sampled`].
    SampledImage
);
token!(
    /// A storage-image access declared by
    /// [`Pass::storage_image_read`](crate::renderer::Pass::storage_image_read) or
    /// [`Pass::storage_image_write`](crate::renderer::Pass::storage_image_write).
    StorageImage
);
token!(
    /// A storage-buffer access declared by
    /// [`Pass::storage_buffer_read`](crate::renderer::Pass::storage_buffer_read) or
    /// [`Pass::storage_buffer_write`](crate::renderer::Pass::storage_buffer_write).
    StorageBuffer
);
token!(
    /// A uniform-buffer read declared by [`Pass::uniform`](crate::renderer::Pass::uniform).
    UniformBuffer
);

/// One token a pass declared, as the renderer keeps it until the pass records.
#[derive(Debug, Clone, Copy)]
pub(crate) struct DeclaredToken {
    pub access: usize,
    pub resource: u32,
    pub kind: AccessType,
}

/// One descriptor of a set bound by [`Commands::bind_set`](crate::commands::Commands::bind_set):
/// `(binding number, what)`.
#[derive(Clone, Copy)]
pub enum ShaderBind<'a> {
    /// A declared sampled read, with a sampler (`COMBINED_IMAGE_SAMPLER`), in the layout
    /// and through the view of the declared range the graph chose.
    Sampled(u32, SampledImage, &'a Sampler),
    /// A declared storage-image access (`STORAGE_IMAGE`, `GENERAL` layout).
    StorageImage(u32, StorageImage),
    /// A declared storage-buffer access (`STORAGE_BUFFER`).
    StorageBuffer(u32, StorageBuffer),
    /// A declared uniform read (`UNIFORM_BUFFER`).
    UniformBuffer(u32, UniformBuffer),
    /// An engine image outside the graph (a static texture in `SHADER_READ_ONLY_OPTIMAL`),
    /// with a sampler (`COMBINED_IMAGE_SAMPLER`).
    Texture(u32, &'a Image, &'a Sampler),
    /// An engine buffer outside the graph, as a uniform buffer (`UNIFORM_BUFFER`).
    Uniform(u32, &'a Buffer),
    /// An engine buffer outside the graph, as a storage buffer (`STORAGE_BUFFER`).
    Storage(u32, &'a Buffer),
}

impl ShaderBind<'_> {
    /// The binding number.
    pub fn binding(&self) -> u32 {
        match *self {
            ShaderBind::Sampled(b, ..)
            | ShaderBind::StorageImage(b, _)
            | ShaderBind::StorageBuffer(b, _)
            | ShaderBind::UniformBuffer(b, _)
            | ShaderBind::Texture(b, ..)
            | ShaderBind::Uniform(b, _)
            | ShaderBind::Storage(b, _) => b,
        }
    }

    /// The descriptor type it writes.
    pub fn descriptor_type(&self) -> vk::DescriptorType {
        match self {
            ShaderBind::Sampled(..) | ShaderBind::Texture(..) => {
                vk::DescriptorType::COMBINED_IMAGE_SAMPLER
            }
            ShaderBind::StorageImage(..) => vk::DescriptorType::STORAGE_IMAGE,
            ShaderBind::StorageBuffer(..) | ShaderBind::Storage(..) => {
                vk::DescriptorType::STORAGE_BUFFER
            }
            ShaderBind::UniformBuffer(..) | ShaderBind::Uniform(..) => {
                vk::DescriptorType::UNIFORM_BUFFER
            }
        }
    }
}

/// A bind that does not match the shaders, or a declared read that was never bound.
/// Every variant names the pass; those about a set name the pipeline, set and binding.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum BindError {
    /// The shaders declare (and use) the binding, but the pass does not give it.
    #[error(
        "pass `{pass}`: pipeline `{pipeline}` set {set} binding {binding} (`{name}`, {declared}) is declared in the shaders but not given"
    )]
    Missing {
        /// The recording pass.
        pass: String,
        /// The pipeline's name.
        pipeline: String,
        /// Descriptor set.
        set: u32,
        /// Binding number.
        binding: u32,
        /// The GLSL name.
        name: String,
        /// The declared descriptor type.
        declared: &'static str,
    },
    /// The pass gives a binding the shaders do not declare.
    #[error(
        "pass `{pass}`: pipeline `{pipeline}` set {set} binding {binding} is given ({given}) but not declared in the shaders"
    )]
    Undeclared {
        /// The recording pass.
        pass: String,
        /// The pipeline's name.
        pipeline: String,
        /// Descriptor set.
        set: u32,
        /// Binding number.
        binding: u32,
        /// The descriptor type given.
        given: &'static str,
    },
    /// The pass gives the binding with another descriptor type than the shaders declare.
    #[error(
        "pass `{pass}`: pipeline `{pipeline}` set {set} binding {binding} (`{name}`) is declared as {declared} but given as {given}"
    )]
    WrongType {
        /// The recording pass.
        pass: String,
        /// The pipeline's name.
        pipeline: String,
        /// Descriptor set.
        set: u32,
        /// Binding number.
        binding: u32,
        /// The GLSL name.
        name: String,
        /// The declared type.
        declared: &'static str,
        /// The type given.
        given: &'static str,
    },
    /// The same binding is given twice in one set.
    #[error("pass `{pass}`: pipeline `{pipeline}` set {set} binding {binding} is given twice")]
    GivenTwice {
        /// The recording pass.
        pass: String,
        /// The pipeline's name.
        pipeline: String,
        /// Descriptor set.
        set: u32,
        /// Binding number.
        binding: u32,
    },
    /// The binding is an array of descriptors, which `bind_set` does not fill.
    #[error(
        "pass `{pass}`: pipeline `{pipeline}` set {set} binding {binding} (`{name}`) is an array of {count}; bind_set gives one descriptor per binding"
    )]
    Array {
        /// The recording pass.
        pass: String,
        /// The pipeline's name.
        pipeline: String,
        /// Descriptor set.
        set: u32,
        /// Binding number.
        binding: u32,
        /// The GLSL name.
        name: String,
        /// The declared count.
        count: u32,
    },
    /// The pipeline's shaders use no set of that index.
    #[error("pass `{pass}`: pipeline `{pipeline}` has no set {set} (its shaders use {sets} sets)")]
    NoSuchSet {
        /// The recording pass.
        pass: String,
        /// The pipeline's name.
        pipeline: String,
        /// The set asked for.
        set: u32,
        /// How many sets the shaders use.
        sets: u32,
    },
    /// The pipeline's layout was written by hand, so there is nothing to check against.
    #[error(
        "pass `{pass}`: pipeline `{pipeline}` has a hand-written layout; bind_set needs one reflected from its shaders (GraphicsPipelineDesc::reflect_layout)"
    )]
    NotReflected {
        /// The recording pass.
        pass: String,
        /// The pipeline's name.
        pipeline: String,
    },
    /// A token declared by another pass (or graph) was bound.
    #[error("pass `{pass}` binds `{resource}` with a token it did not declare (declared by {declared_by})")]
    ForeignToken {
        /// The recording pass.
        pass: String,
        /// The resource the token names, as far as this pass can tell.
        resource: String,
        /// Who declared it.
        declared_by: String,
    },
    /// A shader stage uses the binding, but the pass declared the token's resource for
    /// other stages only, so no barrier makes the resource visible to that stage.
    #[error(
        "pass `{pass}`: pipeline `{pipeline}` set {set} binding {binding} (`{name}`) is used by the {} stage(s), but `{resource}` is declared for {}",
        stage_words(*.used),
        stage_words(*.declared)
    )]
    StageNotDeclared {
        /// The recording pass.
        pass: String,
        /// The pipeline's name.
        pipeline: String,
        /// Descriptor set.
        set: u32,
        /// Binding number.
        binding: u32,
        /// The GLSL name.
        name: String,
        /// The resource the token names.
        resource: String,
        /// The stages that use the binding, from reflection.
        used: vk::ShaderStageFlags,
        /// The stages the pass declared the resource for.
        declared: vk::ShaderStageFlags,
    },
    /// A static set ([`StaticSet`](crate::descriptors::StaticSet)) does not match the set
    /// the shaders declare.
    #[error("static set `{set_name}` for `{shaders}` set {set}: {problem}")]
    StaticSet {
        /// The static set's name.
        set_name: String,
        /// The shaders it was made for (`phong.vert+phong.frag`).
        shaders: String,
        /// Descriptor set index.
        set: u32,
        /// What is wrong, naming the binding.
        problem: String,
    },
    /// A static set bound to a pipeline whose set of that index is declared differently.
    #[error(
        "pass `{pass}`: pipeline `{pipeline}` set {set} is declared as [{declared}] but static set `{set_name}` was made for [{made_for}]"
    )]
    IncompatibleSet {
        /// The recording pass.
        pass: String,
        /// The pipeline's name.
        pipeline: String,
        /// Descriptor set index.
        set: u32,
        /// The static set's name.
        set_name: String,
        /// The pipeline's bindings of that set, in words (boxed: errors stay small).
        declared: Box<str>,
        /// The static set's bindings, in words.
        made_for: Box<str>,
    },
    /// The pass declared a shader access (got a token) but its recording bound it to no
    /// set.
    #[error("pass `{pass}` declared {access} of `{resource}` but bound it to no set")]
    DeclaredNotBound {
        /// The pass.
        pass: String,
        /// The resource declared.
        resource: String,
        /// The access, in words (`a sampled read`, `a storage-image write`, ...).
        access: &'static str,
    },
}

/// `a sampled read`, `a storage-buffer write`, ... for messages.
pub(crate) fn access_words(a: AccessType) -> &'static str {
    match a {
        AccessType::Sampled(_) => "a sampled read",
        AccessType::StorageRead(_) => "a storage read",
        AccessType::StorageWrite(_) => "a storage write",
        AccessType::Uniform(_) => "a uniform read",
        _ => "an access",
    }
}

/// Checks `binds` against the reflected `set` of `pipeline`, as recorded by `pass`:
/// every binding the shaders declare is given once with its declared type, and nothing
/// else is given.
pub fn check_set(
    pass: &str,
    pipeline: &str,
    set: &ReflectedSet,
    binds: &[ShaderBind<'_>],
) -> Result<(), BindError> {
    let mut seen: Vec<u32> = Vec::with_capacity(binds.len());
    for b in binds {
        let binding = b.binding();
        let given = descriptor_type_name(b.descriptor_type());
        if seen.contains(&binding) {
            return Err(BindError::GivenTwice {
                pass: pass.into(),
                pipeline: pipeline.into(),
                set: set.index,
                binding,
            });
        }
        seen.push(binding);
        let Some(declared) = set.binding(binding) else {
            return Err(BindError::Undeclared {
                pass: pass.into(),
                pipeline: pipeline.into(),
                set: set.index,
                binding,
                given,
            });
        };
        if declared.ty != b.descriptor_type() {
            return Err(BindError::WrongType {
                pass: pass.into(),
                pipeline: pipeline.into(),
                set: set.index,
                binding,
                name: declared.name.clone(),
                declared: descriptor_type_name(declared.ty),
                given,
            });
        }
        if declared.count != 1 {
            return Err(BindError::Array {
                pass: pass.into(),
                pipeline: pipeline.into(),
                set: set.index,
                binding,
                name: declared.name.clone(),
                count: declared.count,
            });
        }
    }
    if let Some(missing) = set.bindings.iter().find(|d| !seen.contains(&d.binding)) {
        return Err(BindError::Missing {
            pass: pass.into(),
            pipeline: pipeline.into(),
            set: set.index,
            binding: missing.binding,
            name: missing.name.clone(),
            declared: descriptor_type_name(missing.ty),
        });
    }
    Ok(())
}

/// `vertex+fragment` for messages.
pub(crate) fn stage_words(stages: vk::ShaderStageFlags) -> String {
    let names = [
        (vk::ShaderStageFlags::VERTEX, "vertex"),
        (vk::ShaderStageFlags::FRAGMENT, "fragment"),
        (vk::ShaderStageFlags::GEOMETRY, "geometry"),
        (vk::ShaderStageFlags::COMPUTE, "compute"),
        (
            vk::ShaderStageFlags::TESSELLATION_CONTROL,
            "tessellation control",
        ),
        (
            vk::ShaderStageFlags::TESSELLATION_EVALUATION,
            "tessellation evaluation",
        ),
    ];
    let words: Vec<&str> = names
        .iter()
        .filter(|(f, _)| stages.contains(*f))
        .map(|(_, n)| *n)
        .collect();
    if words.is_empty() {
        "no stage".into()
    } else {
        words.join("+")
    }
}

/// A set's bindings in words (`0: uniform buffer (vertex+fragment), 1: ...`), for
/// messages about sets that differ.
pub(crate) fn set_words(set: &ReflectedSet) -> String {
    set.bindings
        .iter()
        .map(|b| {
            format!(
                "{}: {} ({})",
                b.binding,
                b.declaration(),
                stage_words(b.stages)
            )
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// Checks the binds of a static set (made once, outside any pass) against the reflected
/// `set` of `shaders`: as [`check_set`], and only engine resources, since a graph token
/// lives for one frame.
pub(crate) fn check_static_set(
    set_name: &str,
    shaders: &str,
    set: &ReflectedSet,
    binds: &[ShaderBind<'_>],
) -> Result<(), BindError> {
    let problem = |problem: String| BindError::StaticSet {
        set_name: set_name.into(),
        shaders: shaders.into(),
        set: set.index,
        problem,
    };
    if let Some(b) = binds.iter().find(|b| {
        matches!(
            b,
            ShaderBind::Sampled(..)
                | ShaderBind::StorageImage(..)
                | ShaderBind::StorageBuffer(..)
                | ShaderBind::UniformBuffer(..)
        )
    }) {
        return Err(problem(format!(
            "binding {} is given a graph token, which lives for one frame; a static set takes engine images and buffers",
            b.binding()
        )));
    }
    check_set("", shaders, set, binds).map_err(|e| {
        // The same checks as a pass's set; the message drops the empty pass name.
        let text = e.to_string();
        let detail = text
            .split_once(&format!("set {} ", set.index))
            .map_or(text.as_str(), |(_, rest)| rest);
        problem(detail.to_string())
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reflect::ReflectedBinding;

    fn set() -> ReflectedSet {
        let b = |binding, ty, name: &str| ReflectedBinding {
            set: 1,
            binding,
            ty,
            count: 1,
            stages: vk::ShaderStageFlags::FRAGMENT,
            name: name.into(),
        };
        ReflectedSet {
            index: 1,
            bindings: vec![
                b(0, vk::DescriptorType::STORAGE_IMAGE, "mask"),
                b(2, vk::DescriptorType::STORAGE_BUFFER, "outs"),
            ],
        }
    }

    fn storage(b: u32) -> ShaderBind<'static> {
        ShaderBind::StorageImage(
            b,
            StorageImage {
                origin: TokenOrigin {
                    graph: 0,
                    pass: PassId(0),
                    access: 0,
                },
            },
        )
    }

    fn buffer(b: u32) -> ShaderBind<'static> {
        ShaderBind::StorageBuffer(
            b,
            StorageBuffer {
                origin: TokenOrigin {
                    graph: 0,
                    pass: PassId(0),
                    access: 1,
                },
            },
        )
    }

    #[test]
    fn a_matching_set_passes() {
        assert_eq!(
            check_set("p", "pipe", &set(), &[buffer(2), storage(0)]),
            Ok(())
        );
    }

    #[test]
    fn each_mismatch_names_pass_pipeline_set_and_binding() {
        let s = set();
        let text =
            |binds: &[ShaderBind<'_>]| check_set("p", "pipe", &s, binds).unwrap_err().to_string();
        assert_eq!(
            text(&[storage(0)]),
            "pass `p`: pipeline `pipe` set 1 binding 2 (`outs`, storage buffer) is declared in the shaders but not given"
        );
        assert_eq!(
            text(&[storage(0), buffer(2), buffer(5)]),
            "pass `p`: pipeline `pipe` set 1 binding 5 is given (storage buffer) but not declared in the shaders"
        );
        assert_eq!(
            text(&[buffer(0), buffer(2)]),
            "pass `p`: pipeline `pipe` set 1 binding 0 (`mask`) is declared as storage image but given as storage buffer"
        );
        assert_eq!(
            text(&[storage(0), storage(0)]),
            "pass `p`: pipeline `pipe` set 1 binding 0 is given twice"
        );
    }
}
