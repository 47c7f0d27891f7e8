//! Cameras and lights, shared by every technique and both backends: a [`View`] (view
//! and projection with Vulkan's clip conventions, and the eye), lights placed in the
//! world ([`SceneLight`]), a scene's own lights and a default rig for scenes without.

use engine::glam::{Mat4, Vec3};
use engine::scene::{LightKind, Placed, Scene};

/// A camera: where it is and what it projects.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    /// View from world.
    pub view: Mat4,
    /// Clip from view, Vulkan conventions (y down, depth 0..1).
    pub proj: Mat4,
    /// Eye position in world space.
    pub eye: Vec3,
}

/// Clip y points down in Vulkan; glam's projections point it up. This flip, applied to
/// every projection here, is the one place the engine's samples reconcile the two.
pub fn vulkan_projection(proj_gl_like: Mat4) -> Mat4 {
    Mat4::from_scale(Vec3::new(1.0, -1.0, 1.0)) * proj_gl_like
}

impl View {
    /// Looks from `eye` at `target` (+Y up) with a vertical field of view `fov_y`.
    pub fn look_at(eye: Vec3, target: Vec3, fov_y: f32, aspect: f32, near: f32, far: f32) -> View {
        View {
            view: Mat4::look_at_rh(eye, target, Vec3::Y),
            proj: vulkan_projection(Mat4::perspective_rh(fov_y, aspect, near, far)),
            eye,
        }
    }

    /// Frames `scene`'s bounds: from the front (+Z) and a little above, at a distance
    /// that fits the bounding sphere in a 40-degree vertical field of view, orbited by
    /// `yaw` and `pitch` (radians) and scaled by `zoom` (1: fit).
    pub fn framing(scene: &Scene, aspect: f32, yaw: f32, pitch: f32, zoom: f32) -> View {
        let b = scene.bounds();
        let (center, radius) = if b.is_empty() {
            (Vec3::ZERO, 1.0)
        } else {
            (b.center(), ((b.max - b.min).length() * 0.5).max(1e-3))
        };
        let fov = 40f32.to_radians();
        let fit = radius / (fov * 0.5).sin() / aspect.clamp(0.25, 1.0);
        let dist = fit * zoom;
        let dir = Vec3::new(
            pitch.cos() * yaw.sin(),
            pitch.sin(),
            pitch.cos() * yaw.cos(),
        );
        let eye = center + dir * dist;
        View::look_at(
            eye,
            center,
            fov,
            aspect,
            (dist - radius * 1.5).max(dist * 0.01),
            dist + radius * 1.5,
        )
    }

    /// The file's first camera, if it has one.
    pub fn from_scene_camera(scene: &Scene, aspect: f32) -> Option<View> {
        let placed = scene.placed_cameras().into_iter().next()?;
        let camera = scene.cameras.get(placed.index)?;
        let view = placed.world.inverse();
        let proj = match camera.projection {
            engine::scene::Projection::Perspective {
                yfov,
                aspect: a,
                znear,
                zfar,
            } => {
                let a = a.unwrap_or(aspect);
                match zfar {
                    Some(f) => Mat4::perspective_rh(yfov, a, znear, f),
                    None => Mat4::perspective_infinite_rh(yfov, a, znear),
                }
            }
            engine::scene::Projection::Orthographic {
                xmag,
                ymag,
                znear,
                zfar,
            } => Mat4::orthographic_rh(-xmag, xmag, -ymag, ymag, znear, zfar),
        };
        Some(View {
            view,
            proj: vulkan_projection(proj),
            eye: placed.world.w_axis.truncate(),
        })
    }

    /// Clip from world.
    pub fn view_proj(&self) -> Mat4 {
        self.proj * self.view
    }
}

/// A light with its world placement.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneLight {
    /// The light.
    pub light: engine::scene::Light,
    /// World from light (it shines along -Z).
    pub world: Mat4,
}

impl SceneLight {
    /// A light `name` of `kind`, linear `color` times `intensity`, no range limit,
    /// placed by `world` (it shines along the transform's -Z).
    pub fn new(
        name: &str,
        kind: LightKind,
        color: [f32; 3],
        intensity: f32,
        world: Mat4,
    ) -> SceneLight {
        let light = engine::scene::Light {
            name: name.into(),
            kind,
            color,
            intensity,
            range: None,
        };
        SceneLight { light, world }
    }

    /// Like [`SceneLight::new`], at `from` and shining toward `to`.
    pub fn aimed(
        name: &str,
        kind: LightKind,
        color: [f32; 3],
        intensity: f32,
        from: Vec3,
        to: Vec3,
    ) -> SceneLight {
        let d = to - from;
        let up = if d.cross(Vec3::Y).length() < 1e-4 * d.length() {
            Vec3::Z
        } else {
            Vec3::Y
        };
        SceneLight::new(
            name,
            kind,
            color,
            intensity,
            Mat4::look_at_rh(from, to, up).inverse(),
        )
    }

    /// With a range of influence (glTF's smooth falloff to zero at `range`).
    pub fn with_range(mut self, range: f32) -> SceneLight {
        self.light.range = Some(range);
        self
    }
}

/// The scene's lights placed in the world.
pub fn scene_lights(scene: &Scene) -> Vec<SceneLight> {
    scene
        .placed_lights()
        .iter()
        .filter_map(|p: &Placed| {
            Some(SceneLight {
                light: scene.lights.get(p.index)?.clone(),
                world: p.world,
            })
        })
        .collect()
}

/// The default light rig when a file brings none: four lights of the three kinds (a warm
/// directional key, a cool point fill, a spot rim from behind, a dim directional from
/// below), placed around `scene`'s bounds.
pub fn default_lights(scene: &Scene) -> Vec<SceneLight> {
    let b = scene.bounds();
    let (c, r) = if b.is_empty() {
        (Vec3::ZERO, 1.0)
    } else {
        (b.center(), (b.max - b.min).length() * 0.5)
    };
    let at = |offset: Vec3| c + offset * r;
    let spot = LightKind::Spot {
        inner_cone: 0.35,
        outer_cone: 0.6,
    };
    vec![
        SceneLight::aimed(
            "key",
            LightKind::Directional,
            [1.0, 0.95, 0.85],
            2.2,
            at(Vec3::new(1.0, 1.5, 2.0)),
            c,
        ),
        SceneLight::aimed(
            "fill",
            LightKind::Point,
            [0.6, 0.7, 1.0],
            2.0 * r * r,
            at(Vec3::new(-2.0, 0.5, 1.5)),
            c,
        ),
        SceneLight::aimed(
            "rim",
            spot,
            [1.0, 1.0, 1.0],
            6.0 * r * r,
            at(Vec3::new(0.5, 1.5, -2.0)),
            c,
        ),
        SceneLight::aimed(
            "bounce",
            LightKind::Directional,
            [0.3, 0.25, 0.2],
            0.6,
            at(Vec3::new(0.0, -2.0, 0.5)),
            c,
        ),
    ]
}
