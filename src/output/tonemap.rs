//! Tone mapping for display (PNG output and the preview window): linear scene RGB, already
//! scaled by 2^exposure, to display-linear RGB in [0, 1], which the sRGB transfer function then
//! encodes. EXR output stays linear and never goes through here. WGSL twin (the preview's
//! display pass): shaders/output/tonemap.wgsl; tests/tonemap.rs checks both agree.
//!
//! - `neutral` (the default): the Khronos PBR Neutral tone mapper (Khronos 3D Commerce, 2024),
//!   the glTF ecosystem's choice for showing base colours as authored: colours whose largest
//!   component is below 0.76 pass unchanged but for a small toe near black (an offset of at most
//!   0.04), and brighter ones are compressed toward 1 along their hue and desaturated toward
//!   white. It is the default because pathlab's main use on real glTF files is to show them as
//!   viewers do, and a white-lit base colour of 0.8 then shows as 0.8.
//! - `agx`: Troy Sobotka's AgX, in the common polynomial fit of its default contrast curve (log2
//!   range −12.47 … +4.03 stops around 0.18, inset and outset matrices, display gamma 2.2): a
//!   filmic curve that rolls bright saturated colours off to white.
//! - `aces`: Krzysztof Narkowicz's fit of the ACES filmic curve, x(2.51x + 0.03) /
//!   (x(2.43x + 0.59) + 0.14), per channel.
//! - `clamp`: no curve, each channel clamped to [0, 1]: values in range stay exactly linear, the
//!   laboratory's faithful picture of the estimate (what `figures` writes).

use clap::ValueEnum;

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, ValueEnum)]
pub enum Tonemap {
    #[default]
    Neutral,
    Agx,
    Aces,
    Clamp,
}

impl Tonemap {
    pub const ALL: [Tonemap; 4] = [
        Tonemap::Neutral,
        Tonemap::Agx,
        Tonemap::Aces,
        Tonemap::Clamp,
    ];

    /// The index the WGSL twin switches on.
    pub fn index(self) -> u32 {
        self as u32
    }

    pub fn name(self) -> &'static str {
        match self {
            Tonemap::Neutral => "neutral",
            Tonemap::Agx => "agx",
            Tonemap::Aces => "aces",
            Tonemap::Clamp => "clamp",
        }
    }

    /// Display-linear RGB in [0, 1] of linear `c` (already exposed). Negative components and
    /// NaN count as 0; components beyond 10¹⁸ (+∞ included) as 10¹⁸, which every curve shows
    /// as its white.
    pub fn apply(self, c: [f32; 3]) -> [f32; 3] {
        let c = c.map(|v| if v.is_nan() { 0.0 } else { v.clamp(0.0, 1e18) });
        let out = match self {
            Tonemap::Clamp => c,
            Tonemap::Aces => c.map(aces),
            Tonemap::Neutral => neutral(c),
            Tonemap::Agx => agx(c),
        };
        out.map(|v| v.clamp(0.0, 1.0))
    }
}

fn aces(x: f32) -> f32 {
    (x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14)
}

/// Khronos PBR Neutral.
fn neutral(c: [f32; 3]) -> [f32; 3] {
    const START_COMPRESSION: f32 = 0.8 - 0.04;
    const DESATURATION: f32 = 0.15;
    let x = c[0].min(c[1]).min(c[2]);
    let offset = if x < 0.08 { x - 6.25 * x * x } else { 0.04 };
    let mut c = c.map(|v| v - offset);
    let peak = c[0].max(c[1]).max(c[2]);
    if peak < START_COMPRESSION {
        return c;
    }
    let d = 1.0 - START_COMPRESSION;
    let new_peak = 1.0 - d * d / (peak + d - START_COMPRESSION);
    c = c.map(|v| v * (new_peak / peak));
    let g = 1.0 - 1.0 / (DESATURATION * (peak - new_peak) + 1.0);
    c.map(|v| v * (1.0 - g) + new_peak * g)
}

/// AgX's inset matrix (rows applied to RGB column vectors).
const AGX_INSET: [[f32; 3]; 3] = [
    [0.842_479_06, 0.078_433_6, 0.079_223_745],
    [0.042_328_242, 0.878_468_64, 0.079_166_13],
    [0.042_375_655, 0.078_433_6, 0.879_143],
];
/// Its inverse-like outset matrix.
const AGX_OUTSET: [[f32; 3]; 3] = [
    [1.196_879, -0.098_020_88, -0.099_029_74],
    [-0.052_896_85, 1.151_903_1, -0.098_961_18],
    [-0.052_971_635, -0.098_043_45, 1.151_073_7],
];
const AGX_MIN_EV: f32 = -12.473_931;
const AGX_MAX_EV: f32 = 4.026_069;

fn mul(m: &[[f32; 3]; 3], c: [f32; 3]) -> [f32; 3] {
    [0, 1, 2].map(|r| m[r][0] * c[0] + m[r][1] * c[1] + m[r][2] * c[2])
}

/// The 6th-order polynomial fit of AgX's default contrast curve on [0, 1].
fn agx_contrast(x: f32) -> f32 {
    let x2 = x * x;
    let x4 = x2 * x2;
    15.5 * x4 * x2 - 40.14 * x4 * x + 31.96 * x4 - 6.868 * x2 * x + 0.4298 * x2 + 0.1191 * x
        - 0.00232
}

fn agx(c: [f32; 3]) -> [f32; 3] {
    let v = mul(&AGX_INSET, c).map(|v| {
        let ev = v.max(1e-10).log2().clamp(AGX_MIN_EV, AGX_MAX_EV);
        agx_contrast((ev - AGX_MIN_EV) / (AGX_MAX_EV - AGX_MIN_EV))
    });
    mul(&AGX_OUTSET, v).map(|v| v.max(0.0).powf(2.2))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn curves_meet_their_defining_values() {
        // Neutral: a mid colour passes but for no toe (min ≥ 0.08 gives offset 0.04 exactly).
        let c = Tonemap::Neutral.apply([0.5, 0.3, 0.1]);
        for (got, want) in c.iter().zip([0.46, 0.26, 0.06]) {
            assert!((got - want).abs() < 1e-6, "{c:?}");
        }
        // Black stays black, and bright white approaches 1 from below.
        assert_eq!(Tonemap::Neutral.apply([0.0; 3]), [0.0; 3]);
        let w = Tonemap::Neutral.apply([100.0; 3]);
        assert!(w[0] > 0.99 && w[0] <= 1.0, "{w:?}");
        // ACES fit: f(1) = 2.54 / 3.16.
        assert!((Tonemap::Aces.apply([1.0; 3])[0] - 2.54 / 3.16).abs() < 1e-6);
        // AgX: middle grey 0.18 maps near the curve's middle, and the curve is monotone.
        let g = Tonemap::Agx.apply([0.18; 3])[0];
        assert!(g > 0.1 && g < 0.3, "{g}");
        let mut last = 0.0;
        for i in 0..200 {
            let v = Tonemap::Agx.apply([(i as f32 / 10.0).exp2() * 1e-4; 3])[1];
            assert!(v >= last - 1e-6, "AgX is not monotone at step {i}");
            last = v;
        }
        // Clamp is the identity in range; NaN is black and +∞ white under every curve.
        assert_eq!(Tonemap::Clamp.apply([0.25, 0.5, 2.0]), [0.25, 0.5, 1.0]);
        for t in Tonemap::ALL {
            assert_eq!(t.apply([f32::NAN; 3]), [0.0; 3], "{t:?}");
            let w = t.apply([f32::INFINITY; 3]);
            assert!(w.iter().all(|&v| v > 0.98), "{t:?}: {w:?}");
        }
    }
}
