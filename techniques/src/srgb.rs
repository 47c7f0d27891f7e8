//! sRGB transfer functions: the exact curves (IEC 61966-2-1) and lavapipe's versions.

/// Linear to sRGB-encoded, what an `_SRGB` colour attachment applies on store.
pub fn encode(c: f32) -> f32 {
    if c.is_nan() || c <= 0.0 {
        0.0
    } else if c <= 0.003_130_8 {
        c * 12.92
    } else if c >= 1.0 {
        1.0
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// sRGB-encoded to linear, what sampling an `_SRGB` texture applies to each texel.
pub fn decode(c: f32) -> f32 {
    if c <= 0.040_45 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// Decodes an sRGB byte (the table a texture unit uses).
pub fn decode_u8(b: u8) -> f32 {
    decode(b as f32 / 255.0)
}

/// Encodes linear `c` to an sRGB byte as lavapipe's `_SRGB` colour attachments store it
/// on this host (`reference::gpu_math::linear_to_srgb8`: Mesa's closed form with the
/// host CPU's `rsqrtps`; within one step of [`encode`] rounded).
pub fn store(c: f32) -> u8 {
    reference::gpu_math::linear_to_srgb8(c)
}

/// [`store`] for four channels at once (one `rsqrtps` per step for all four).
pub fn store4(c: [f32; 4]) -> [u8; 4] {
    reference::gpu_math::linear_to_srgb8_x4(c)
}

/// Decodes an sRGB byte as lavapipe's texture unit does
/// (`reference::gpu_math::srgb8_to_linear`, within 1.2e-3 of [`decode_u8`]).
pub fn fetch(k: u8) -> f32 {
    reference::gpu_math::srgb8_to_linear(k)
}

#[cfg(test)]
mod tests {
    #[test]
    fn round_trips_bytes() {
        for b in 0..=255u8 {
            let back = (super::encode(super::decode_u8(b)) * 255.0).round() as u8;
            assert_eq!(back, b);
        }
        assert_eq!(super::encode(-1.0), 0.0);
        assert_eq!(super::encode(2.0), 1.0);
    }

    #[test]
    fn store_is_within_one_step_of_the_exact_curve() {
        let mut off = 0;
        for i in 0..=100_000 {
            let x = i as f32 / 100_000.0;
            let exact = (super::encode(x) * 255.0).round() as i32;
            let got = super::store(x) as i32;
            assert!((got - exact).abs() <= 1, "{x}: {got} vs {exact}");
            off += (got != exact) as usize;
            assert_eq!(
                super::store4([x, 0.0, 1.0, x]),
                [got as u8, 0, 255, got as u8]
            );
        }
        // Mesa's approximation (up to 0.17 of a step) rounds to the other neighbour for
        // about 6.5% of inputs (6,459 of these on AMD Zen 4; the count depends on rsqrtps).
        assert!(off > 0 && off < 10_000, "{off}");
        for (x, want) in [(f32::NAN, 0), (-1.0, 0), (0.0, 0), (1.0, 255), (7.0, 255)] {
            assert_eq!(super::store(x), want, "{x}");
        }
    }
}
