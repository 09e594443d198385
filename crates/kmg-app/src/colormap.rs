//! The perceptual colour map used for q, identical to the one in `shaders/triangles.wgsl`.

use egui::Color32;

/// Polynomial coefficients of the viridis fit, lowest order first (gamma-encoded sRGB).
const VIRIDIS: [[f64; 3]; 7] = [
    [
        0.277_727_327_223_417_7,
        0.005_407_344_544_966_578,
        0.334_099_805_335_306_1,
    ],
    [
        0.105_093_043_108_577_4,
        1.404_613_529_898_575,
        1.384_590_162_594_685,
    ],
    [
        -0.330_861_828_725_556_3,
        0.214_847_559_468_213,
        0.095_095_163_028_236_59,
    ],
    [
        -4.634_230_498_983_486,
        -5.799_100_973_351_585,
        -19.332_440_956_279_87,
    ],
    [
        6.228_269_936_347_081,
        14.179_933_366_805_09,
        56.690_552_600_681_05,
    ],
    [
        4.776_384_997_670_288,
        -13.745_145_377_746_01,
        -65.353_032_633_372_34,
    ],
    [
        -5.435_455_855_934_631,
        4.645_852_612_178_535,
        26.312_435_249_583_2,
    ],
];

/// The viridis-like colour of `t` (clamped to `[0, 1]`) as gamma-encoded RGB in `[0, 1]`.
pub fn viridis(t: f64) -> [f64; 3] {
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    let mut out = [0.0; 3];
    for (k, c) in out.iter_mut().enumerate() {
        let mut v = 0.0;
        for coeffs in VIRIDIS.iter().rev() {
            v = v * t + coeffs[k];
        }
        *c = v.clamp(0.0, 1.0);
    }
    out
}

/// [`viridis`] as an egui colour.
pub fn viridis_color(t: f64) -> Color32 {
    let [r, g, b] = viridis(t);
    Color32::from_rgb(
        (r * 255.0).round() as u8,
        (g * 255.0).round() as u8,
        (b * 255.0).round() as u8,
    )
}

/// The colour of triangles below q_min (the stripes alternate it with a pale red).
pub const BAD_RED: Color32 = Color32::from_rgb(219, 13, 13);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ends_match_matplotlib_viridis() {
        // matplotlib's viridis: (0.267, 0.005, 0.329) at 0 and (0.993, 0.906, 0.144) at 1.
        let lo = viridis(0.0);
        let hi = viridis(1.0);
        for (a, b) in lo.iter().zip([0.267, 0.005, 0.329]) {
            assert!((a - b).abs() < 0.015, "{lo:?}");
        }
        for (a, b) in hi.iter().zip([0.993, 0.906, 0.144]) {
            assert!((a - b).abs() < 0.015, "{hi:?}");
        }
        // Perceptual maps grow in lightness: green rises monotonically.
        let mut last = -1.0;
        for i in 0..=100 {
            let g = viridis(f64::from(i) / 100.0)[1];
            assert!(g > last);
            last = g;
        }
        assert_eq!(viridis(f64::NAN), viridis(0.0));
    }
}
