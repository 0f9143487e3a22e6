//! The general Phong model ([`LightRig::shade`]: any lights, a viewer at infinity or at
//! the eye) at [`LANES`] pixels at once, for per-pixel Phong where the one-light model
//! ([`super::one_light`]) does not apply: perspective cameras, point lights, several
//! lights. Per pixel, for the interpolated normal `N` (renormalized) and view-space
//! position `P`:
//!
//! `C = C_s·k_a·A + Σ_l [N·L_l > 0]·(E_l ⊙ C_s·k_d·min(N·L_l, 1) + E_l ⊙ C_spec·k_s·clamp(R_l·V)^n)`
//!
//! with `R_l = 2(N·L_l)N − L_l`, `V = unit(eye − P)` (or `+Z` for a viewer at infinity)
//! and `L_l` the light's direction (or `unit(position − P)` for a point light). The
//! colour products are folded once per entity and frame, the power chosen once
//! (`with_rig_lanes!`, as the one-light model does), and every loop below runs over the
//! lanes, so it compiles to SIMD.
//!
//! It differs from [`LightRig::shade`] only in rounding: the products associate
//! differently, and an integer exponent is taken by squaring instead of `powf`
//! ([`super::power`]); the tests below bound the difference.
//!
//! Design notes (two threads, alternating runs against the per-pixel shader of 2820cb2,
//! 5 rounds each, medians of the per-round ratios, a machine shared with a compiling
//! helper):
//! - the per-pixel [`PixelShader`](crate::raster::PixelShader) path this replaces
//!   shaded one pixel at a time with `powf` (a library call) per light, 26–40 ns a pixel
//!   above Gouraud on one thread;
//! - lanes for every triangle: the seed sphere in Phong with `--perspective 40` at
//!   1920x1080 0.69x the time, `assets/scenes/teapot.toml` at 1920x1080 0.53x, but the
//!   seed at 640x480 1.06x and `field.toml` in Phong 1.10x: triangles of a few pixels
//!   waste most lanes of their chunks;
//! - so a triangle below 8 pixels of area is shaded a pixel at a time (the same
//!   numbers, one lane): seed 1080p 0.62x, seed 640x480 0.79x, field 0.76x, teapot
//!   0.54x; a threshold of 16 measured the same (0.99–1.01x);
//! - the bad lanes masked off after the square roots and divisions rather than
//!   branched around ([`keep`]: the compiler had turned each lane of
//!   `if ok { 1.0 / len2.sqrt() } else { 0.0 }` into branches and scalar `sqrtss` and
//!   `divss`): the seed sphere 32x16 in Phong with `--perspective 40` at 1920x1080, one
//!   thread, 1.50 → 1.07 ms (0.71x, five alternating rounds on an AMD EPYC VM; the
//!   128x64 sphere 0.76x on a loaded machine), the same images bit for bit.

use super::power::Power;
use super::{LightRig, Material};
use crate::raster::masked::RowChunks;
use crate::raster::span::{clamp, keep, pixel_offsets, to_byte, Chunk};
use crate::raster::Setup;

/// Pixels shaded together (the one-light model's width).
pub const LANES: usize = super::one_light::LANES;

/// The most lights the lanes evaluate; a rig with more takes the per-pixel shader.
pub const MAX_LIGHTS: usize = 8;

/// One light with its colour products folded.
#[derive(Debug, Clone, Copy, Default)]
struct Folded {
    /// The unit direction towards a directional light, or a point light's position.
    at: [f32; 3],
    /// A point light.
    point: bool,
    /// `E ⊙ C_s · k_d`.
    diffuse: [f32; 3],
    /// `E ⊙ C_spec · k_s`.
    specular: [f32; 3],
}

/// The general model of a material under a rig, folded for [`LANES`] pixels at once.
#[derive(Debug, Clone, Copy)]
pub struct RigLanes<P: Power> {
    /// `C_s·k_a·A`.
    base: [f32; 3],
    lights: [Folded; MAX_LIGHTS],
    count: usize,
    /// The viewer's position, or `None` at infinity (`V = +Z`).
    eye: Option<[f32; 3]>,
    /// Whether any light has a specular term.
    specular: bool,
    power: P,
}

impl<P: Power> RigLanes<P> {
    /// The folded model, or `None` when the rig has more than [`MAX_LIGHTS`] lights.
    pub fn new(material: &Material, rig: &LightRig, power: P) -> Option<Self> {
        let count = rig.directional.len() + rig.point.len();
        if count > MAX_LIGHTS {
            return None;
        }
        let mut lights = [Folded::default(); MAX_LIGHTS];
        let fold = |at: glam::Vec3, point: bool, radiance: glam::Vec3| Folded {
            at: at.to_array(),
            point,
            diffuse: (radiance * (material.color * material.kd)).to_array(),
            specular: (radiance * (material.specular * material.ks)).to_array(),
        };
        let all = rig
            .directional
            .iter()
            .map(|l| fold(l.to_light, false, l.radiance))
            .chain(rig.point.iter().map(|l| fold(l.position, true, l.radiance)));
        for (slot, l) in lights.iter_mut().zip(all) {
            *slot = l;
        }
        Some(RigLanes {
            base: (material.color * (material.ka * rig.ambient)).to_array(),
            lights,
            count,
            eye: rig.eye.map(|e| e.to_array()),
            specular: material.ks > 0.0,
            power,
        })
    }

    /// The packed colours (`0x00RRGGBB`, each channel `round(255·clamp(c, 0, 1))`) at
    /// `L` points with interpolated (unnormalized) normals `n` and view-space
    /// positions `p`, as arrays of lanes. A zero or non-finite normal lights nothing (the
    /// ambient term only), as [`crate::math::unit`] makes it. `L` is [`LANES`] for the
    /// rows of larger triangles and 1 for the pixels of small ones (the same numbers,
    /// lane by lane).
    #[inline(always)]
    pub fn colors<const L: usize>(&self, n: [[f32; L]; 3], p: [[f32; L]; 3]) -> [u32; L] {
        let mut out: [[f32; L]; 3] = self.base.map(|b| [b; L]);
        self.each_light(n, p, |l, d, s| {
            for c in 0..3 {
                for k in 0..L {
                    out[c][k] += l.diffuse[c] * d[k] + l.specular[c] * s[k];
                }
            }
        });
        let q = |c: usize, k: usize| to_byte(clamp(out[c][k], 0.0, 1.0) * 255.0);
        std::array::from_fn(|k| (q(0, k) << 16) | (q(1, k) << 8) | q(2, k))
    }

    /// The model split for a textured surface, `C = texel ⊙ M + S` (as
    /// [`LightRig::shade_parts`]): `M` the ambient and diffuse terms with the material's
    /// colour, `S` the specular terms, unclamped, each `[r, g, b]` of lanes.
    #[inline(always)]
    pub fn parts<const L: usize>(
        &self,
        n: [[f32; L]; 3],
        p: [[f32; L]; 3],
    ) -> ([[f32; L]; 3], [[f32; L]; 3]) {
        let mut m: [[f32; L]; 3] = self.base.map(|b| [b; L]);
        let mut a = [[0.0f32; L]; 3];
        self.each_light(n, p, |l, d, s| {
            for c in 0..3 {
                for k in 0..L {
                    m[c][k] += l.diffuse[c] * d[k];
                    a[c][k] += l.specular[c] * s[k];
                }
            }
        });
        (m, a)
    }

    /// Calls `f(light, diffuse, specular)` for every light with the lanes' diffuse
    /// factors `min(N·L, 1)` and specular factors `clamp(R·V)^n` (both 0 where `N·L ≤ 0`
    /// or NaN): whole arrays of lanes, so that the caller's loops over them stay SIMD.
    #[inline(always)]
    fn each_light<const L: usize>(
        &self,
        n: [[f32; L]; 3],
        p: [[f32; L]; 3],
        mut f: impl FnMut(&Folded, &[f32; L], &[f32; L]),
    ) {
        let n = normalized(n);
        let v = match self.eye {
            Some(e) => normalized(std::array::from_fn(|c| std::array::from_fn(|k| e[c] - p[c][k]))),
            None => [[0.0; L], [0.0; L], [1.0; L]],
        };
        for l in &self.lights[..self.count] {
            let to: [[f32; L]; 3] = if l.point {
                normalized(std::array::from_fn(|c| {
                    std::array::from_fn(|k| l.at[c] - p[c][k])
                }))
            } else {
                l.at.map(|a| [a; L])
            };
            let mut nl = [0.0f32; L];
            for k in 0..L {
                nl[k] = n[0][k] * to[0][k] + n[1][k] * to[1][k] + n[2][k] * to[2][k];
            }
            let mut spec = [0.0f32; L];
            if self.specular {
                for k in 0..L {
                    let t = 2.0 * nl[k];
                    let r = [
                        t * n[0][k] - to[0][k],
                        t * n[1][k] - to[1][k],
                        t * n[2][k] - to[2][k],
                    ];
                    spec[k] = r[0] * v[0][k] + r[1] * v[1][k] + r[2] * v[2][k];
                }
                self.power.pow_lanes(&mut spec);
            }
            // NaN fails the test: unlit.
            let d: [f32; L] = std::array::from_fn(|k| keep(nl[k].min(1.0), nl[k] > 0.0));
            let s: [f32; L] = std::array::from_fn(|k| keep(spec[k], nl[k] > 0.0));
            f(l, &d, &s);
        }
    }
}

/// `v / |v|` lane by lane, and 0 where `|v|` is 0 or not finite.
///
/// Every lane computes the square root and the quotient, and the bad lanes are then
/// masked off bit by bit ([`keep`]): written as `if ok { … } else { 0.0 }` the compiler
/// turns each lane into branches around a scalar square root and division.
#[inline(always)]
fn normalized<const L: usize>(v: [[f32; L]; 3]) -> [[f32; L]; 3] {
    let len2: [f32; L] = std::array::from_fn(|k| v[0][k] * v[0][k] + v[1][k] * v[1][k] + v[2][k] * v[2][k]);
    // `len2` is NaN or infinite for a non-finite vector: both fail.
    let ok: [bool; L] = std::array::from_fn(|k| len2[k] > 0.0 && len2[k] < f32::INFINITY);
    let inv: [f32; L] = std::array::from_fn(|k| 1.0 / len2[k].sqrt());
    std::array::from_fn(|c| std::array::from_fn(|k| keep(v[c][k] * inv[k], ok[k])))
}

/// The rows of a triangle shaded with [`RigLanes`]: attributes `N = 3` (the normal) or
/// `N = 6` (the normal, then the view-space position), perspective-correct with `PERSP`
/// (the attributes are premultiplied by `1/w` and divided by the interpolated `1/w`).
#[derive(Debug, Clone, Copy)]
pub struct RigRows<'a, const PERSP: bool, P: Power>(pub &'a RigLanes<P>);

/// One row of [`RigRows`].
#[derive(Debug, Clone, Copy)]
pub struct RigRow<'a, const N: usize, const PERSP: bool, P: Power> {
    lanes: &'a RigLanes<P>,
    ar: [f32; N],
    d: [f32; N],
    wr: f32,
    dw: f32,
    x0: f32,
}

impl<'a, const N: usize, const PERSP: bool, P: Power> RowChunks<N, LANES> for RigRows<'a, PERSP, P> {
    type Row = RigRow<'a, N, PERSP, P>;
    #[inline(always)]
    fn row(&self, setup: &Setup<N>, j: usize) -> Self::Row {
        RigRow {
            lanes: self.0,
            ar: setup.row_attrs(j),
            d: setup.dadx,
            wr: setup.row_plane(setup.inv_w, j),
            dw: setup.inv_w[1],
            x0: setup.x0,
        }
    }
}

impl<const N: usize, const L: usize, const PERSP: bool, P: Power> Chunk<L> for RigRow<'_, N, PERSP, P> {
    #[inline(always)]
    fn colors(&self, p: usize) -> [u32; L] {
        let x = pixel_offsets::<L>(p, self.x0);
        let mut a: [[f32; L]; N] =
            std::array::from_fn(|n| std::array::from_fn(|k| self.ar[n] + self.d[n] * x[k]));
        if PERSP {
            let q: [f32; L] = std::array::from_fn(|k| 1.0 / (self.wr + self.dw * x[k]));
            for ch in &mut a {
                for k in 0..L {
                    ch[k] *= q[k];
                }
            }
        }
        let n = [a[0], a[1], a[2]];
        let pos = if N >= 6 { [a[3], a[4], a[5]] } else { [[0.0; L]; 3] };
        self.lanes.colors(n, pos)
    }
}

/// [`RigRow`]'s colours at the interpolated attributes of [`crate::raster::tiny`]'s
/// batches: the normal, then (`N = 6`) the view-space position, zero otherwise, as
/// [`RigRow`] takes them.
impl<const N: usize, P: Power> crate::raster::tiny::PointColors<N> for RigLanes<P> {
    #[inline(always)]
    fn point_colors(&self, a: &[[f32; crate::raster::tiny::LANES]; N]) -> [u32; crate::raster::tiny::LANES] {
        let n = [a[0], a[1], a[2]];
        let pos = if N >= 6 {
            [a[3], a[4], a[5]]
        } else {
            [[0.0; crate::raster::tiny::LANES]; 3]
        };
        self.colors(n, pos)
    }
}

/// Runs `$body` with `$lanes` bound to `Option<RigLanes<_>>` for `$material` under
/// `$rig`, the specular power chosen once as `with_one_light!` chooses it (none when
/// `ks = 0`, repeated squaring for an integer exponent up to 1024, `powf` otherwise).
macro_rules! with_rig_lanes {
    ($material:expr, $rig:expr, |$lanes:ident| $body:block) => {{
        use $crate::optics::power::{IntPower, NoSpecular, RealPower};
        use $crate::optics::rig_lanes::RigLanes;
        let (material, rig) = ($material, $rig);
        let n = material.shininess;
        if material.ks == 0.0 {
            let $lanes = RigLanes::new(material, rig, NoSpecular);
            $body
        } else if n.fract() == 0.0 && (0.0..=1024.0).contains(&n) {
            let $lanes = RigLanes::new(material, rig, IntPower(n as u32));
            $body
        } else {
            let $lanes = RigLanes::new(material, rig, RealPower(n));
            $body
        }
    }};
}
pub(crate) use with_rig_lanes;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::unit;
    use crate::optics::power::{IntPower, RealPower};
    use crate::optics::{pack, DirectionalLight, PointLight};
    use crate::raster::test_floats::float_in;
    use glam::Vec3;
    use proptest::prelude::*;

    fn rig(eye: Option<Vec3>, points: usize) -> LightRig {
        LightRig {
            ambient: Vec3::new(0.5, 0.45, 0.4),
            directional: vec![
                DirectionalLight {
                    to_light: unit(Vec3::new(-1.0, 1.0, 1.0)),
                    radiance: Vec3::new(0.9, 0.8, 1.0),
                },
                DirectionalLight {
                    to_light: unit(Vec3::new(0.3, -0.2, 1.0)),
                    radiance: Vec3::splat(0.3),
                },
            ],
            point: (0..points)
                .map(|i| PointLight {
                    position: Vec3::new(2.0 - i as f32, 1.5, 0.5 + i as f32),
                    radiance: Vec3::new(0.4, 0.5, 0.2),
                })
                .collect(),
            eye,
        }
    }

    /// Each lane against [`LightRig::shade`] then [`pack`]: within one step per channel
    /// (the rounding of the folded products, and of squaring against `powf`, can move a
    /// value across a rounding boundary; nothing more).
    fn agrees<P: Power>(
        lanes: &RigLanes<P>,
        m: &Material,
        rig: &LightRig,
        n: [Vec3; LANES],
        p: [Vec3; LANES],
    ) {
        let got = lanes.colors::<LANES>(
            std::array::from_fn(|c| std::array::from_fn(|k| n[k][c])),
            std::array::from_fn(|c| std::array::from_fn(|k| p[k][c])),
        );
        for k in 0..LANES {
            // One lane at a time (the small triangles' path) gives the same bits.
            let one = lanes.colors::<1>(n[k].to_array().map(|v| [v]), p[k].to_array().map(|v| [v]));
            assert_eq!(one[0], got[k], "lane {k}");
            let want = pack(rig.shade(m, unit(n[k]), p[k]));
            for s in [16, 8, 0] {
                let (a, b) = ((got[k] >> s) & 0xFF, (want >> s) & 0xFF);
                assert!(
                    a.abs_diff(b) <= 1,
                    "lane {k}: {:06x} against {:06x}, n {} p {}",
                    got[k],
                    want,
                    n[k],
                    p[k]
                );
            }
        }
    }

    proptest! {
        #[test]
        fn lanes_agree_with_the_general_model(
            n in prop::collection::vec((float_in(-1.0, 1.0), float_in(-1.0, 1.0), float_in(-1.0, 1.0)), LANES),
            p in prop::collection::vec((float_in(-2.0, 2.0), float_in(-2.0, 2.0), float_in(-9.0, -1.0)), LANES),
            perspective in any::<bool>(),
            points in 0usize..3,
            shininess in prop::sample::select(vec![1.0f32, 4.0, 9.0, 64.0, 2.5]),
        ) {
            let m = Material { shininess, ..Material::default() };
            let rig = rig(perspective.then_some(Vec3::ZERO), points);
            let n: [Vec3; LANES] = std::array::from_fn(|k| Vec3::new(n[k].0, n[k].1, n[k].2));
            let p: [Vec3; LANES] = std::array::from_fn(|k| Vec3::new(p[k].0, p[k].1, p[k].2));
            if shininess.fract() == 0.0 {
                agrees(&RigLanes::new(&m, &rig, IntPower(shininess as u32)).unwrap(), &m, &rig, n, p);
            } else {
                agrees(&RigLanes::new(&m, &rig, RealPower(shininess)).unwrap(), &m, &rig, n, p);
            }
        }
    }

    #[test]
    fn degenerate_normals_and_positions_light_nothing_and_never_panic() {
        let m = Material::default();
        let rig = rig(Some(Vec3::ZERO), 2);
        let lanes = RigLanes::new(&m, &rig, IntPower(4)).unwrap();
        let ambient = pack(m.color * (m.ka * rig.ambient));
        let bad = [0.0, f32::NAN, f32::INFINITY, f32::NEG_INFINITY];
        for (k, &b) in bad.iter().enumerate() {
            let n = [[b; LANES]; 3];
            // The position at the eye and beyond: the view vector is zero or NaN.
            let p = [[bad[(k + 1) % 4]; LANES]; 3];
            let c = lanes.colors::<LANES>(n, p);
            assert_eq!(c, [ambient; LANES], "normal {b}");
        }
    }

    #[test]
    fn too_many_lights_are_left_to_the_per_pixel_shader() {
        let mut r = rig(None, 0);
        r.point = vec![
            PointLight {
                position: Vec3::Z,
                radiance: Vec3::ONE
            };
            MAX_LIGHTS - 1
        ];
        assert!(RigLanes::new(&Material::default(), &r, IntPower(4)).is_none());
        r.point.pop();
        assert!(RigLanes::new(&Material::default(), &r, IntPower(4)).is_some());
    }
}
