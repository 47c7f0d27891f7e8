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
/// (`reference::gpu_math::linear_to_srgb8`, within one step of [`encode`] rounded).
pub fn store(c: f32) -> u8 {
    if c.is_nan() || c <= 0.0 {
        return 0;
    }
    if c >= 1.0 {
        return 255;
    }
    // The same count of thresholds <= c as `linear_to_srgb8`, without its binary search:
    // a table of the code at the start of each 2^12-ulp bucket, then a step or two.
    let (thresholds, buckets) = store_tables();
    let bits = c.to_bits();
    let mut k = match bits.checked_sub(BUCKET_BASE) {
        Some(d) => buckets[(d >> BUCKET_SHIFT) as usize],
        None => 0,
    } as usize;
    while k < 255 && thresholds[k] <= c {
        k += 1;
    }
    k as u8
}

/// Smallest positive input the bucket table covers (2^-24); below it every code is 0.
const BUCKET_BASE: u32 = 0x3380_0000;
const BUCKET_SHIFT: u32 = 12;

fn store_tables() -> &'static ([f32; 255], Vec<u8>) {
    static TABLES: std::sync::OnceLock<([f32; 255], Vec<u8>)> = std::sync::OnceLock::new();
    TABLES.get_or_init(|| {
        let thresholds = reference::gpu_math::srgb_encode_thresholds();
        let n = ((1.0f32.to_bits() - BUCKET_BASE) >> BUCKET_SHIFT) as usize + 1;
        let buckets = (0..n)
            .map(|i| {
                let start = f32::from_bits(BUCKET_BASE + ((i as u32) << BUCKET_SHIFT));
                reference::gpu_math::linear_to_srgb8(start)
            })
            .collect();
        (thresholds, buckets)
    })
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
    fn store_is_linear_to_srgb8() {
        // Every threshold, its neighbours, and a sweep of the range.
        let mut xs: Vec<f32> = reference::gpu_math::srgb_encode_thresholds()
            .iter()
            .flat_map(|t| {
                [
                    f32::from_bits(t.to_bits() - 1),
                    *t,
                    f32::from_bits(t.to_bits() + 1),
                ]
            })
            .collect();
        xs.extend((0..200_000).map(|i| i as f32 / 199_999.0));
        xs.extend([0.0, -0.0, 1e-30, 1.0, 1.5, f32::NAN, f32::INFINITY, -1.0]);
        for x in xs {
            assert_eq!(
                super::store(x),
                reference::gpu_math::linear_to_srgb8(x),
                "{x:e}"
            );
        }
    }
}
