//! The techniques' pictures: each technique called through the `techniques` library, once
//! on the device under test (its Vulkan half) and once on the reference rasteriser (its
//! software half), with the same scene and the same parameters. No sample binary is run:
//! the device half runs in a process of the report's own (`--technique ID`), so that a
//! driver that crashes on one technique fails that probe alone.

use anyhow::Result;
use engine::glam::{Mat4, Vec3};
use engine::scene::procedural::{self as proc, SceneBuilder};
use engine::scene::{LightKind, Material};
use engine::{vk, Context};
use techniques::lit::{self, LitParams, Shadows, SoftLitParams, SoftShadows};
use techniques::phong::{Effects, PhongPass, COLOR_FORMAT};
use techniques::shadow::{self, CubeShadowParams, ShadowParams};
use techniques::sky::{self, twin::SkyCube, SkyPass};
use techniques::{msaa, offscreen::Offscreen};
use techniques::{LitScene, SceneLight, SoftLitScene, View, VkLitScene};

/// One technique picture.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Technique {
    /// A spot light's 2D shadow map, 3x3 PCF with linear comparisons.
    SpotShadow,
    /// A directional light's 2D shadow map (orthographic, fitted to the scene).
    DirectionalShadow,
    /// A point light's cube shadow map (six face passes).
    PointShadow,
    /// The sky box behind a lit, shadowed scene, in one pass.
    SkyAndShadow,
    /// The spot shadow scene at 4x MSAA, resolved at the end of the pass.
    Msaa4,
}

/// Every technique picture, in report order.
pub const ALL: [Technique; 5] = [
    Technique::SpotShadow,
    Technique::DirectionalShadow,
    Technique::PointShadow,
    Technique::SkyAndShadow,
    Technique::Msaa4,
];

/// The pictures' size.
pub const SIZE: (u32, u32) = (160, 90);

/// Sky cube faces' size.
const SKY_SIZE: u32 = 64;

impl Technique {
    /// The probe's name under `techniques/`.
    pub fn id(self) -> &'static str {
        match self {
            Technique::SpotShadow => "spot_shadow",
            Technique::DirectionalShadow => "directional_shadow",
            Technique::PointShadow => "point_shadow",
            Technique::SkyAndShadow => "sky_and_shadow",
            Technique::Msaa4 => "msaa_4x",
        }
    }

    /// What the picture shows and which library calls make it.
    pub fn describe(self) -> &'static str {
        match self {
            Technique::SpotShadow => {
                "a box above a plane under a tilted spot light: shadow::add_spot_shadow \
                 (2048² D16, bias 1.25/1.75, 3x3 PCF, linear comparisons) and \
                 lit::add_lit_pass, at 1x"
            }
            Technique::DirectionalShadow => {
                "the same box under a sun shining the same way: \
                 shadow::add_directional_shadow and lit::add_lit_pass, at 1x"
            }
            Technique::PointShadow => {
                "a closed room lit by a point light with six occluders, one per axis: \
                 shadow::add_point_shadow (six 512² D16 faces) and lit::add_lit_pass, at 1x"
            }
            Technique::SkyAndShadow => {
                "the spot-shadowed box seen from low down, the sky box drawn first in the \
                 same pass (LitParams::sky), at 1x"
            }
            Technique::Msaa4 => {
                "the spot-shadowed box at 4x MSAA, resolved into the single-sample target \
                 at the end of the pass (msaa::add_pass; the reference's msaa::resolve_srgb)"
            }
        }
    }

    fn samples(self) -> u32 {
        if self == Technique::Msaa4 {
            4
        } else {
            1
        }
    }

    fn effects(self) -> Effects {
        Effects {
            shadow_2d: self != Technique::PointShadow,
            shadow_cube: self == Technique::PointShadow,
            ..Effects::NONE
        }
    }

    fn scene(self) -> LitScene {
        let t = shadow::TEST_TILTED;
        match self {
            Technique::PointShadow => point_room(),
            Technique::DirectionalShadow => LitScene::new(t.scene(), vec![t.light(true)], [0.1; 3]),
            _ => LitScene::new(t.scene(), vec![t.light(false)], [0.1; 3]),
        }
    }

    fn view(self, width: u32, height: u32) -> View {
        let aspect = width as f32 / height as f32;
        let (eye, at, fov) = match self {
            Technique::PointShadow => (Vec3::new(1.2, 1.9, 2.4), Vec3::new(0.0, 1.2, 0.0), 75.0),
            Technique::SkyAndShadow => (Vec3::new(2.6, 0.9, 2.6), Vec3::new(0.0, 0.6, 0.0), 60.0),
            _ => (Vec3::new(2.4, 3.2, 3.4), Vec3::new(0.2, 0.2, -0.2), 45.0),
        };
        View::look_at(eye, at, f32::to_radians(fov), aspect, 0.05, 30.0)
    }
}

const CUBE: CubeShadowParams = CubeShadowParams {
    light: 0,
    size: 512,
    format: shadow::ShadowFormat::D16,
    bias: shadow::Bias {
        constant: 2.0,
        slope: 2.0,
    },
    near: 0.05,
    far: Some(7.0),
};

/// A closed 5 x 3 x 5 room (seen from inside: double-sided) with a point light and six
/// small occluders around it, each off its axis in its own way (`shadow::OMNI_*`).
fn point_room() -> LitScene {
    let mut b = SceneBuilder::new("point shadow room");
    let walls = b.material(Material {
        double_sided: true,
        ..proc::material("walls", None, None, 0.9)
    });
    let room = Vec3::new(5.0, 3.0, 5.0);
    let centre = Mat4::from_translation(Vec3::new(0.0, room.y * 0.5, 0.0));
    b.object("room", proc::cuboid(room, [1.0, 1.0], walls), centre);
    let blocks = b.material(Material {
        base_color_factor: [0.8, 0.3, 0.2, 1.0],
        ..proc::material("occluders", None, None, 0.5)
    });
    for (i, o) in shadow::OMNI_OCCLUDERS.iter().enumerate() {
        let at = Mat4::from_translation(shadow::OMNI_LIGHT + *o);
        let name = format!("occluder {}", shadow::FACE_NAMES[i]);
        b.object(
            &name,
            proc::cuboid(Vec3::splat(0.22), [1.0, 1.0], blocks),
            at,
        );
    }
    let at = Mat4::from_translation(shadow::OMNI_LIGHT);
    let bulb = SceneLight::new("bulb", LightKind::Point, [1.0, 0.9, 0.75], 5.0, at);
    LitScene::new(b.scene, vec![bulb], [0.05, 0.05, 0.06])
}

/// The picture on `ctx`'s device: RGBA8, rows top to bottom.
pub fn render_device(ctx: &Context, t: Technique, width: u32, height: u32) -> Result<Vec<u8>> {
    let scene = VkLitScene::new(ctx, t.scene())?;
    let samples = t.samples();
    let ccw = vk::FrontFace::COUNTER_CLOCKWISE;
    let phong = PhongPass::with_effects(ctx, COLOR_FORMAT, &[samples], t.effects(), ccw)?;
    let sky = match t {
        Technique::SkyAndShadow => {
            let faces = sky::sky_faces(SKY_SIZE);
            Some(SkyPass::new(
                ctx,
                COLOR_FORMAT,
                &[samples],
                SKY_SIZE,
                &faces,
            )?)
        }
        _ => None,
    };
    let out = Offscreen::new(ctx, t.id(), width, height, COLOR_FORMAT)?;
    let mut graph = engine::executor::Graph::new();
    let target = out.target(&mut graph, samples);
    let (map, cube);
    let shadows = if t == Technique::PointShadow {
        cube = shadow::add_point_shadow(&mut graph, &scene, &CUBE)?;
        Shadows {
            map_2d: None,
            cube: Some(&cube),
        }
    } else {
        map = shadow::add_light_shadow(&mut graph, &scene, &ShadowParams::default())?;
        Shadows {
            map_2d: Some(&map),
            cube: None,
        }
    };
    let params = LitParams {
        sky: sky.as_ref(),
        name: "technique",
        ..LitParams::new(target, t.view(width, height))
    };
    let image = lit::add_lit_pass(&mut graph, &scene, &phong, &params, shadows)?;
    out.finish(ctx, graph, image)
}

/// The picture on the reference rasteriser, through the techniques' software halves.
pub fn render_reference(t: Technique, width: u32, height: u32) -> Result<Vec<u8>> {
    let scene = SoftLitScene::new(t.scene())?;
    let sky = (t == Technique::SkyAndShadow).then(|| SkyCube {
        size: SKY_SIZE,
        faces: sky::sky_faces(SKY_SIZE),
    });
    let (map, cube);
    let shadows = if t == Technique::PointShadow {
        cube = shadow::point_shadow_soft(&scene, &CUBE)?;
        SoftShadows {
            map_2d: None,
            cube: Some(&cube),
        }
    } else {
        map = shadow::light_shadow_soft(&scene, &ShadowParams::default())?;
        SoftShadows {
            map_2d: Some(&map),
            cube: None,
        }
    };
    let params = SoftLitParams {
        sky: sky.as_ref(),
        ..SoftLitParams::new(width, height, t.samples(), t.view(width, height))
    };
    let target = lit::draw_lit_soft(&scene, &params, shadows)?;
    Ok(msaa::resolve_srgb(&target))
}
