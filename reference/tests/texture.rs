//! Texture sampling helpers.

use reference::texture::cube_face_uv;
use reference::*;

fn checker() -> Texture2D {
    // 2x2: red, green / blue, white.
    Texture2D::new(
        2,
        2,
        vec![
            [1.0, 0.0, 0.0, 1.0],
            [0.0, 1.0, 0.0, 1.0],
            [0.0, 0.0, 1.0, 1.0],
            [1.0, 1.0, 1.0, 1.0],
        ],
    )
    .unwrap()
}

#[test]
fn nearest_and_wrap() {
    let t = checker();
    let s = Sampler::default();
    assert_eq!(t.sample([0.25, 0.25], &s), [1.0, 0.0, 0.0, 1.0]);
    assert_eq!(t.sample([0.75, 0.25], &s), [0.0, 1.0, 0.0, 1.0]);
    assert_eq!(t.sample([0.25, 0.75], &s), [0.0, 0.0, 1.0, 1.0]);
    // Repeat: 1.25 wraps to 0.25.
    assert_eq!(t.sample([1.25, 0.25], &s), [1.0, 0.0, 0.0, 1.0]);
    // Clamp: far right stays on the right column.
    let c = Sampler {
        wrap_u: Wrap::ClampToEdge,
        ..s
    };
    assert_eq!(t.sample([7.0, 0.25], &c), [0.0, 1.0, 0.0, 1.0]);
    // Mirrored: 1.25 mirrors to 0.75.
    let m = Sampler {
        wrap_u: Wrap::MirroredRepeat,
        ..s
    };
    assert_eq!(t.sample([1.25, 0.25], &m), [0.0, 1.0, 0.0, 1.0]);
}

#[test]
fn bilinear_centre_is_average() {
    let t = checker();
    let s = Sampler {
        mag: Filter::Linear,
        wrap_u: Wrap::ClampToEdge,
        wrap_v: Wrap::ClampToEdge,
        ..Sampler::default()
    };
    assert_eq!(t.sample([0.5, 0.5], &s), [0.5, 0.5, 0.5, 1.0]);
    // At a texel centre bilinear returns the texel.
    assert_eq!(t.sample([0.25, 0.25], &s), [1.0, 0.0, 0.0, 1.0]);
    // Halfway between red and green along the top row.
    assert_eq!(t.sample([0.5, 0.25], &s), [0.5, 0.5, 0.0, 1.0]);
}

#[test]
fn mipmaps() {
    let mut t = checker();
    t.generate_mipmaps();
    assert_eq!(t.level_count(), 2);
    assert_eq!(t.level_size(1), Some((1, 1)));
    let s = Sampler {
        min: Filter::Nearest,
        mipmap: Filter::Linear,
        ..Sampler::default()
    };
    assert_eq!(t.sample_lod([0.1, 0.1], 1.0, &s), [0.5, 0.5, 0.5, 1.0]);
    // Halfway between level 0 (red) and level 1 (grey).
    assert_eq!(t.sample_lod([0.1, 0.1], 0.5, &s), [0.75, 0.25, 0.25, 1.0]);
    // Derivatives of one texel per pixel -> lod 0; of two texels -> lod 1.
    assert_eq!(
        t.sample_grad([0.1, 0.1], [0.5, 0.0], [0.0, 0.5], &s),
        [1.0, 0.0, 0.0, 1.0]
    );
    assert_eq!(
        t.sample_grad([0.1, 0.1], [1.0, 0.0], [0.0, 1.0], &s),
        [0.5, 0.5, 0.5, 1.0]
    );
    let t = Texture2D::from_rgba8(1, 1, &[[255, 0, 51, 255]]).unwrap();
    // 51 * f32(1/255) is one ulp above 0.2 (Mesa decodes with a multiply).
    assert_eq!(
        t.sample([0.5, 0.5], &s),
        [1.0, 0.0, 51.0 * (1.0 / 255.0), 1.0]
    );
    assert!(Texture2D::new(2, 2, vec![[0.0; 4]; 3]).is_err());
}

#[test]
fn cube_faces() {
    assert_eq!(cube_face_uv([1.0, 0.0, 0.0]), Some((0, [0.5, 0.5])));
    assert_eq!(cube_face_uv([-1.0, 0.0, 0.0]), Some((1, [0.5, 0.5])));
    assert_eq!(cube_face_uv([0.0, 1.0, 0.0]), Some((2, [0.5, 0.5])));
    assert_eq!(cube_face_uv([0.0, -1.0, 0.0]), Some((3, [0.5, 0.5])));
    assert_eq!(cube_face_uv([0.0, 0.0, 1.0]), Some((4, [0.5, 0.5])));
    assert_eq!(cube_face_uv([0.0, 0.0, -1.0]), Some((5, [0.5, 0.5])));
    // +X face: sc = -z, tc = -y.
    assert_eq!(cube_face_uv([1.0, 0.5, 0.5]), Some((0, [0.25, 0.25])));
    // +Y face: sc = x, tc = z.
    assert_eq!(cube_face_uv([0.5, 1.0, 0.5]), Some((2, [0.75, 0.75])));
    assert_eq!(cube_face_uv([0.0, 0.0, 0.0]), None);
    let faces =
        std::array::from_fn(|i| Texture2D::new(1, 1, vec![[i as f32, 0.0, 0.0, 1.0]]).unwrap());
    let cube = CubeMap::new(faces).unwrap();
    assert_eq!(cube.sample([0.0, -2.0, 0.1], &Sampler::default())[0], 3.0);
}
