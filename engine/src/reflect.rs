//! SPIR-V reflection: what a shader binds, read from its compiled words, so bindings are
//! written once (in the GLSL) rather than again in layout tuples.
//!
//! [`ShaderReflection::new`] lists one shader's descriptor bindings (set, binding, type,
//! count, GLSL name) and its push-constant block; [`ReflectedLayout::merge`] merges the
//! stages of a pipeline (a binding two stages share must agree on type and count; its
//! stage flags become the union). From a [`ReflectedLayout`] come the descriptor-set
//! layouts ([`DescriptorSetLayout::from_reflection`](crate::descriptors::DescriptorSetLayout::from_reflection))
//! and, with [`GraphicsPipelineDesc::reflect_layout`](crate::pipeline::GraphicsPipelineDesc::reflect_layout),
//! a pipeline's whole layout; the binds of a pass are then checked against it
//! ([`Commands::bind_set`](crate::commands::Commands::bind_set)).
//!
//! The reflection uses the `spirq` crate: it reflects per entry point (only the resources
//! the entry point uses, with its execution model, so the stage comes from the shader
//! itself), reports descriptor counts of arrays and the layout of push-constant blocks,
//! and is maintained against current SPIR-V (shaderc here emits SPIR-V 1.6).
//! `rspirv-reflect` was the other candidate: it reports module-wide variables without a
//! stage and a single push-constant range, so the stage would have to be passed in.

use ash::vk;
use std::collections::BTreeMap;
use std::fmt;

/// What reflection could not do, naming the shader.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ReflectError {
    /// `spirq` could not parse or reflect the words.
    #[error("shader `{shader}`: SPIR-V reflection failed: {message}")]
    Parse {
        /// The shader's name (as given to reflection).
        shader: String,
        /// `spirq`'s message.
        message: String,
    },
    /// The module has no `main` entry point of a stage the engine builds pipelines from.
    #[error(
        "shader `{shader}`: no `main` entry point of a vertex, fragment, geometry or compute stage"
    )]
    NoEntryPoint {
        /// The shader's name.
        shader: String,
    },
    /// A descriptor of a kind the engine does not bind (acceleration structures,
    /// runtime-sized arrays).
    #[error("shader `{shader}`: set {set} binding {binding} (`{name}`): {reason}")]
    Unsupported {
        /// The shader's name.
        shader: String,
        /// Descriptor set.
        set: u32,
        /// Binding number.
        binding: u32,
        /// GLSL name (empty when the SPIR-V has no debug names).
        name: String,
        /// What is unsupported.
        reason: &'static str,
    },
    /// Two stages of a pipeline declare the same set and binding differently.
    #[error(
        "set {set} binding {binding}: `{first_shader}` declares {first} but `{second_shader}` declares {second}"
    )]
    Conflict {
        /// Descriptor set.
        set: u32,
        /// Binding number.
        binding: u32,
        /// The shader that declared it first.
        first_shader: String,
        /// Its declaration (type and count).
        first: String,
        /// The shader that disagrees.
        second_shader: String,
        /// Its declaration.
        second: String,
    },
    /// Two shaders of one pipeline are of the same stage.
    #[error("shaders `{first}` and `{second}` are both {stage:?} shaders")]
    DuplicateStage {
        /// The stage.
        stage: vk::ShaderStageFlags,
        /// The first shader.
        first: String,
        /// The second shader.
        second: String,
    },
}

/// One descriptor binding a shader (or, merged, a pipeline) declares.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct ReflectedBinding {
    /// Descriptor set index.
    pub set: u32,
    /// Binding number in the set.
    pub binding: u32,
    /// Descriptor type (`COMBINED_IMAGE_SAMPLER` for GLSL `sampler2D`, ...).
    pub ty: vk::DescriptorType,
    /// Descriptor count: 1, or the length of a GLSL array of descriptors.
    pub count: u32,
    /// The stages that use it.
    pub stages: vk::ShaderStageFlags,
    /// The GLSL variable (or block instance) name; empty without debug names.
    pub name: String,
}

impl ReflectedBinding {
    /// `COMBINED_IMAGE_SAMPLER x1` style text for messages.
    pub fn declaration(&self) -> String {
        format!("{} x{}", descriptor_type_name(self.ty), self.count)
    }
}

impl fmt::Display for ReflectedBinding {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "set {} binding {} `{}`: {} ({:?})",
            self.set,
            self.binding,
            self.name,
            self.declaration(),
            self.stages
        )
    }
}

/// A short name of a descriptor type as GLSL programmers know it.
pub fn descriptor_type_name(ty: vk::DescriptorType) -> &'static str {
    match ty {
        vk::DescriptorType::SAMPLER => "sampler",
        vk::DescriptorType::COMBINED_IMAGE_SAMPLER => "combined image sampler",
        vk::DescriptorType::SAMPLED_IMAGE => "sampled image",
        vk::DescriptorType::STORAGE_IMAGE => "storage image",
        vk::DescriptorType::UNIFORM_TEXEL_BUFFER => "uniform texel buffer",
        vk::DescriptorType::STORAGE_TEXEL_BUFFER => "storage texel buffer",
        vk::DescriptorType::UNIFORM_BUFFER => "uniform buffer",
        vk::DescriptorType::STORAGE_BUFFER => "storage buffer",
        vk::DescriptorType::INPUT_ATTACHMENT => "input attachment",
        _ => "descriptor",
    }
}

/// A push-constant range: `size` bytes at `offset`, for `stages`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct PushRange {
    /// The stages that see it.
    pub stages: vk::ShaderStageFlags,
    /// First byte.
    pub offset: u32,
    /// Bytes.
    pub size: u32,
}

impl PushRange {
    /// The range as Vulkan takes it.
    pub fn to_vk(self) -> vk::PushConstantRange {
        vk::PushConstantRange {
            stage_flags: self.stages,
            offset: self.offset,
            size: self.size,
        }
    }
}

/// What one shader declares.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ShaderReflection {
    /// The name given to [`ShaderReflection::new`] (for messages).
    pub shader: String,
    /// The stage of its `main` entry point.
    pub stage: vk::ShaderStageFlags,
    /// Its descriptor bindings, sorted by set then binding.
    pub bindings: Vec<ReflectedBinding>,
    /// Its push-constant block as a range (`stages` = this stage), if it has one.
    pub push_constants: Option<PushRange>,
}

fn stage_of(model: spirq::spirv::ExecutionModel) -> Option<vk::ShaderStageFlags> {
    use spirq::spirv::ExecutionModel as M;
    Some(match model {
        M::Vertex => vk::ShaderStageFlags::VERTEX,
        M::Fragment => vk::ShaderStageFlags::FRAGMENT,
        M::Geometry => vk::ShaderStageFlags::GEOMETRY,
        M::GLCompute => vk::ShaderStageFlags::COMPUTE,
        M::TessellationControl => vk::ShaderStageFlags::TESSELLATION_CONTROL,
        M::TessellationEvaluation => vk::ShaderStageFlags::TESSELLATION_EVALUATION,
        _ => return None,
    })
}

impl ShaderReflection {
    /// Reflects the `main` entry point of the SPIR-V `words`; `shader` names it in errors.
    pub fn new(shader: &str, words: &[u32]) -> Result<Self, ReflectError> {
        use spirq::ty::DescriptorType as D;
        // spirq reads any words; the magic number and the five-word header come first.
        if words.len() < 5 || words[0] != 0x0723_0203 {
            return Err(ReflectError::Parse {
                shader: shader.into(),
                message: format!(
                    "not SPIR-V ({} words, first {:#010x})",
                    words.len(),
                    words.first().copied().unwrap_or(0)
                ),
            });
        }
        let entries = spirq::ReflectConfig::new()
            .spv(words)
            .combine_img_samplers(true)
            .reflect()
            .map_err(|e| ReflectError::Parse {
                shader: shader.into(),
                message: e.to_string(),
            })?;
        let (entry, stage) = entries
            .iter()
            .filter(|e| e.name == "main")
            .find_map(|e| stage_of(e.exec_model).map(|s| (e, s)))
            .ok_or_else(|| ReflectError::NoEntryPoint {
                shader: shader.into(),
            })?;
        let mut bindings = Vec::new();
        let mut push_constants = None;
        for var in &entry.vars {
            match var {
                spirq::var::Variable::Descriptor {
                    name,
                    desc_bind,
                    desc_ty,
                    nbind,
                    ..
                } => {
                    let (set, binding) = (desc_bind.set(), desc_bind.bind());
                    let name = name.clone().unwrap_or_default();
                    let unsupported = |reason| ReflectError::Unsupported {
                        shader: shader.into(),
                        set,
                        binding,
                        name: name.clone(),
                        reason,
                    };
                    let ty = match desc_ty {
                        D::Sampler() => vk::DescriptorType::SAMPLER,
                        D::CombinedImageSampler() => vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
                        D::SampledImage() => vk::DescriptorType::SAMPLED_IMAGE,
                        D::StorageImage(_) => vk::DescriptorType::STORAGE_IMAGE,
                        D::UniformTexelBuffer() => vk::DescriptorType::UNIFORM_TEXEL_BUFFER,
                        D::StorageTexelBuffer(_) => vk::DescriptorType::STORAGE_TEXEL_BUFFER,
                        D::UniformBuffer() => vk::DescriptorType::UNIFORM_BUFFER,
                        D::StorageBuffer(_) => vk::DescriptorType::STORAGE_BUFFER,
                        D::InputAttachment(_) => vk::DescriptorType::INPUT_ATTACHMENT,
                        D::AccelStruct() => {
                            return Err(unsupported("acceleration structures are not bound"))
                        }
                    };
                    if *nbind == 0 {
                        return Err(unsupported("runtime-sized descriptor arrays are not bound"));
                    }
                    bindings.push(ReflectedBinding {
                        set,
                        binding,
                        ty,
                        count: *nbind,
                        stages: stage,
                        name,
                    });
                }
                spirq::var::Variable::PushConstant { ty, .. } => {
                    let (offset, end) = match ty {
                        spirq::ty::Type::Struct(s) => (
                            s.members.iter().filter_map(|m| m.offset).min().unwrap_or(0),
                            ty.nbyte().unwrap_or(0),
                        ),
                        other => (0, other.nbyte().unwrap_or(0)),
                    };
                    // Vulkan wants offsets and sizes in multiples of 4.
                    let offset = (offset as u32) & !3;
                    let size = (end as u32).saturating_sub(offset).next_multiple_of(4);
                    push_constants = Some(PushRange {
                        stages: stage,
                        offset,
                        size,
                    });
                }
                _ => {}
            }
        }
        bindings.sort_by_key(|b| (b.set, b.binding));
        Ok(Self {
            shader: shader.into(),
            stage,
            bindings,
            push_constants,
        })
    }
}

/// The bindings of one descriptor set of a pipeline, by binding number.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ReflectedSet {
    /// The set's index.
    pub index: u32,
    /// Its bindings, sorted by binding number.
    pub bindings: Vec<ReflectedBinding>,
}

impl ReflectedSet {
    /// The binding numbered `binding`, if the shaders declare it.
    pub fn binding(&self, binding: u32) -> Option<&ReflectedBinding> {
        self.bindings.iter().find(|b| b.binding == binding)
    }

    /// Whether `other` has the same bindings, types, counts and stages (GLSL names
    /// aside): Vulkan's "identically defined" set layouts, so a set made for one binds
    /// where the other is declared.
    pub fn same_layout(&self, other: &ReflectedSet) -> bool {
        self.bindings.len() == other.bindings.len()
            && self.bindings.iter().zip(&other.bindings).all(|(x, y)| {
                (x.binding, x.ty, x.count, x.stages) == (y.binding, y.ty, y.count, y.stages)
            })
    }
}

/// The merged layout of a pipeline's shaders: every descriptor set (`sets[i].index == i`,
/// sets no shader uses are empty) and one push-constant range covering every stage's
/// block, visible to every stage that has one (so one `vkCmdPushConstants` with those
/// stages writes it).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ReflectedLayout {
    /// The shaders merged, in order (for messages).
    pub shaders: Vec<String>,
    /// Every stage merged.
    pub stages: vk::ShaderStageFlags,
    /// Sets 0 up to the highest one any shader uses.
    pub sets: Vec<ReflectedSet>,
    /// The push-constant range, if any stage has a block.
    pub push_constants: Option<PushRange>,
}

impl ReflectedLayout {
    /// Reflects each `(name, words)` shader and merges them ([`ReflectedLayout::merge`]).
    pub fn from_spirv(shaders: &[(&str, &[u32])]) -> Result<Self, ReflectError> {
        let reflected = shaders
            .iter()
            .map(|(name, words)| ShaderReflection::new(name, words))
            .collect::<Result<Vec<_>, _>>()?;
        Self::merge(&reflected)
    }

    /// Merges the stages of one pipeline. A set and binding declared by several stages
    /// must have the same type and count in each ([`ReflectError::Conflict`]); its stage
    /// flags become their union. Two shaders of the same stage are an error.
    pub fn merge(shaders: &[ShaderReflection]) -> Result<Self, ReflectError> {
        let mut merged: BTreeMap<(u32, u32), (ReflectedBinding, String)> = BTreeMap::new();
        let mut stages = vk::ShaderStageFlags::empty();
        let mut push: Option<PushRange> = None;
        for (i, s) in shaders.iter().enumerate() {
            if let Some(first) = shaders[..i].iter().find(|o| o.stage == s.stage) {
                return Err(ReflectError::DuplicateStage {
                    stage: s.stage,
                    first: first.shader.clone(),
                    second: s.shader.clone(),
                });
            }
            stages |= s.stage;
            for b in &s.bindings {
                match merged.get_mut(&(b.set, b.binding)) {
                    Some((have, first_shader)) => {
                        if have.ty != b.ty || have.count != b.count {
                            return Err(ReflectError::Conflict {
                                set: b.set,
                                binding: b.binding,
                                first_shader: first_shader.clone(),
                                first: format!("`{}` as {}", have.name, have.declaration()),
                                second_shader: s.shader.clone(),
                                second: format!("`{}` as {}", b.name, b.declaration()),
                            });
                        }
                        have.stages |= b.stages;
                        if have.name.is_empty() {
                            have.name = b.name.clone();
                        }
                    }
                    None => {
                        merged.insert((b.set, b.binding), (b.clone(), s.shader.clone()));
                    }
                }
            }
            if let Some(p) = s.push_constants {
                push = Some(match push {
                    None => p,
                    Some(q) => {
                        let start = q.offset.min(p.offset);
                        let end = (q.offset + q.size).max(p.offset + p.size);
                        PushRange {
                            stages: q.stages | p.stages,
                            offset: start,
                            size: end - start,
                        }
                    }
                });
            }
        }
        let set_count = merged.keys().map(|&(s, _)| s + 1).max().unwrap_or(0);
        let mut sets: Vec<ReflectedSet> = (0..set_count)
            .map(|index| ReflectedSet {
                index,
                bindings: Vec::new(),
            })
            .collect();
        for ((set, _), (b, _)) in merged {
            sets[set as usize].bindings.push(b);
        }
        Ok(Self {
            shaders: shaders.iter().map(|s| s.shader.clone()).collect(),
            stages,
            sets,
            push_constants: push,
        })
    }

    /// Set `index`, if the shaders use a set at or above it.
    pub fn set(&self, index: u32) -> Option<&ReflectedSet> {
        self.sets.get(index as usize)
    }

    /// The push-constant ranges for a pipeline layout (none or one).
    pub fn push_constant_ranges(&self) -> Vec<vk::PushConstantRange> {
        self.push_constants.iter().map(|p| p.to_vk()).collect()
    }

    /// The shaders' names joined with `+` (`phong.vert+phong.frag`), for messages.
    pub fn shader_names(&self) -> String {
        self.shaders.join("+")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shaders::ShaderCompiler;
    use std::path::Path;

    fn compile(name: &str, src: &str) -> Vec<u32> {
        let c = ShaderCompiler::new(".").unwrap();
        c.compile_source(src, Path::new(name)).unwrap()
    }

    const FRAG: &str = "#version 450
layout(set = 0, binding = 0) uniform sampler2D albedo;
layout(set = 0, binding = 2) uniform Light { vec4 colour; } light;
layout(set = 1, binding = 0, rgba8) uniform readonly image2D mask;
layout(set = 1, binding = 1) buffer Out { vec4 v[]; } outs;
layout(set = 1, binding = 3) uniform sampler2D layers[3];
layout(push_constant) uniform Push { layout(offset = 16) vec4 tint; } pc;
layout(location = 0) out vec4 o;
void main() {
    o = texture(albedo, vec2(0.5)) * light.colour * imageLoad(mask, ivec2(0)) * pc.tint
        + texture(layers[2], vec2(0.25));
    outs.v[0] = o;
}
";

    const VERT: &str = "#version 450
layout(set = 0, binding = 2) uniform Light { vec4 colour; } light;
layout(set = 0, binding = 1) uniform Camera { mat4 view_proj; } camera;
layout(push_constant) uniform Push { vec4 offset; } pc;
void main() { gl_Position = camera.view_proj * (light.colour + pc.offset); }
";

    #[test]
    fn a_fragment_shader_lists_its_bindings_and_push_block() {
        let r = ShaderReflection::new("t.frag", &compile("t.frag", FRAG)).unwrap();
        assert_eq!(r.stage, vk::ShaderStageFlags::FRAGMENT);
        let got: Vec<_> = r
            .bindings
            .iter()
            .map(|b| (b.set, b.binding, b.ty, b.count, b.name.as_str()))
            .collect();
        use vk::DescriptorType as T;
        assert_eq!(
            got,
            [
                (0, 0, T::COMBINED_IMAGE_SAMPLER, 1, "albedo"),
                (0, 2, T::UNIFORM_BUFFER, 1, "light"),
                (1, 0, T::STORAGE_IMAGE, 1, "mask"),
                (1, 1, T::STORAGE_BUFFER, 1, "outs"),
                (1, 3, T::COMBINED_IMAGE_SAMPLER, 3, "layers"),
            ]
        );
        let p = r.push_constants.unwrap();
        assert_eq!((p.offset, p.size), (16, 16));
        assert_eq!(p.stages, vk::ShaderStageFlags::FRAGMENT);
    }

    #[test]
    fn merging_stages_unions_flags_and_push_ranges() {
        let fs = ShaderReflection::new("t.frag", &compile("t.frag", FRAG)).unwrap();
        let vs = ShaderReflection::new("t.vert", &compile("t.vert", VERT)).unwrap();
        assert_eq!(vs.stage, vk::ShaderStageFlags::VERTEX);
        let m = ReflectedLayout::merge(&[vs, fs]).unwrap();
        let both = vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT;
        assert_eq!(m.stages, both);
        assert_eq!(m.sets.len(), 2);
        let set0: Vec<_> = m.sets[0]
            .bindings
            .iter()
            .map(|b| (b.binding, b.stages, b.name.as_str()))
            .collect();
        assert_eq!(
            set0,
            [
                (0, vk::ShaderStageFlags::FRAGMENT, "albedo"),
                (1, vk::ShaderStageFlags::VERTEX, "camera"),
                (2, both, "light"),
            ]
        );
        let p = m.push_constants.unwrap();
        assert_eq!((p.offset, p.size, p.stages), (0, 32, both));
        assert_eq!(m.shader_names(), "t.vert+t.frag");
    }

    #[test]
    fn stages_that_disagree_on_a_binding_are_an_error() {
        let vs = "#version 450
layout(set = 0, binding = 0) buffer B { vec4 v[]; } b;
void main() { gl_Position = b.v[0]; }
";
        let fs = "#version 450
layout(set = 0, binding = 0) uniform sampler2D t;
layout(location = 0) out vec4 o;
void main() { o = texture(t, vec2(0.5)); }
";
        let err = ReflectedLayout::from_spirv(&[
            ("c.vert", &compile("c.vert", vs)),
            ("c.frag", &compile("c.frag", fs)),
        ])
        .unwrap_err();
        assert_eq!(
            err.to_string(),
            "set 0 binding 0: `c.vert` declares `b` as storage buffer x1 but `c.frag` declares `t` as combined image sampler x1"
        );
        let twice = ReflectedLayout::from_spirv(&[
            ("a.frag", &compile("c.frag", fs)),
            ("b.frag", &compile("c.frag", fs)),
        ])
        .unwrap_err();
        assert_eq!(
            twice.to_string(),
            "shaders `a.frag` and `b.frag` are both FRAGMENT shaders"
        );
    }

    #[test]
    fn words_that_are_not_spirv_are_a_parse_error() {
        let err = ShaderReflection::new("junk.frag", &[1, 2, 3, 4, 5]).unwrap_err();
        assert_eq!(
            err.to_string(),
            "shader `junk.frag`: SPIR-V reflection failed: not SPIR-V (5 words, first 0x00000001)"
        );
        // A valid header and no entry point.
        let err =
            ShaderReflection::new("empty.spv", &[0x0723_0203, 0x0001_0600, 0, 1, 0]).unwrap_err();
        assert_eq!(
            err,
            ReflectError::NoEntryPoint {
                shader: "empty.spv".into()
            }
        );
    }
}
