//! The Phong model folded for the common case, the seed scene's: one directional light
//! and a viewer at infinity (`V = +Z` in view space). Then `R·V = 2(N·L)N_z − L_z`, and
//! every product of colours is folded once per frame and entity:
//! `C = C_s·k_a·A + [N·L > 0]·(C_s·k_d·E·(N·L) + C_spec·k_s·E·clamp(R·V)^n)`.
//!
//! One model, three users: [`PhongOneLight::color`] gives the flat face colours and the
//! Gouraud vertex colours (the shading system), [`PhongRow`] evaluates it at
//! [`LANES`] pixels at once for per-pixel Phong, written by the span writer
//! [`PhongOneLight::span`] or by the masked AVX2 row writers
//! ([`crate::raster::masked`], through [`RowChunks`]). `with_one_light!` picks the
//! specular power ([`super::power`]) once per entity, and [`applies`] says when the
//! model may be used.
//!
//! Design: the general model is [`LightRig::shade`] (any lights, any viewer), one light
//! at a time with vector maths per pixel. The folded model is the same formula with the
//! constant products taken out of the pixel loop and the power chosen per entity
//! (517b9ab), `N·L` capped at 1 as in the general one (e2b9c3c); the per-pixel rows are
//! plain scalar arrays of [`LANES`] lanes, which the compiler turns into SIMD registers
//! (52b7557), and 4 lanes beat 8 there because a pixel costs enough that wider chunks
//! lose on short spans (c2275f1). The Gouraud vertex colours (7da8dc0) and the flat face
//! colours (e62a5a9) go through it too. It differs from the general model only in
//! rounding (the products associate differently, `R·V` takes the capped `N·L`, and an
//! integer power is taken by squaring): the tests below bound the difference.

use super::power::Power;
use super::{LightRig, Material};
use crate::raster::masked::RowChunks;
use crate::raster::span::{keep, Chunk};
use crate::raster::Setup;
use glam::Vec3;

/// How many pixels the Phong span shades together (a width the compiler turns into
/// SIMD registers).
pub const LANES: usize = 4;

/// Whether the folded model applies to the rig: one directional light, no point light,
/// and a viewer at infinity (an orthographic camera).
#[inline]
pub fn applies(rig: &LightRig) -> bool {
    rig.eye.is_none() && rig.point.is_empty() && rig.directional.len() == 1
}

/// Per-pixel Phong for the common case: one directional light and a viewer at
/// infinity (`V = +Z` in view space), so `R·V = 2(N·L)N_z − L_z` and every product of
/// colours is folded per frame:
/// `C = C_s·k_a·A + [N·L > 0]·(C_s·k_d·E·(N·L) + C_spec·k_s·E·clamp(R·V)^n)`.
#[derive(Debug, Clone, Copy)]
pub struct PhongOneLight<P: Power> {
    l: Vec3,
    base: Vec3,
    diffuse: Vec3,
    specular: Vec3,
    power: P,
}

impl<P: Power> PhongOneLight<P> {
    /// The folded constants for `material` under the rig's single directional light.
    pub fn new(material: &Material, rig: &LightRig, power: P) -> Self {
        let light = rig.directional[0];
        PhongOneLight {
            l: light.to_light,
            base: material.color * material.ka * rig.ambient,
            diffuse: material.color * material.kd * light.radiance,
            specular: material.specular * material.ks * light.radiance,
            power,
        }
    }
}

impl<P: Power> PhongOneLight<P> {
    /// The unclamped colour at unit normal `n` (a Gouraud vertex colour): the model of
    /// [`LightRig::shade`] with the folded constants, `N·L` capped at 1 and
    /// `R·V = 2(N·L)N_z − L_z`.
    #[inline(always)]
    pub fn color(&self, n: Vec3) -> Vec3 {
        let nl = n.dot(self.l);
        if !(nl > 0.0) {
            return self.base;
        }
        let l = if nl < 1.0 { nl } else { 1.0 };
        let rv = 2.0 * l * n.z - self.l.z;
        self.base + self.diffuse * l + self.specular * self.power.pow(rv)
    }

    /// [`PhongOneLight::color`] at `W` unit normals at once (structure of arrays,
    /// `[x, y, z]` of lanes; `[r, g, b]` of lanes out): the same operations in the same
    /// order lane by lane, so the same bits, with the unlit lanes (`!(N·L > 0)`, NaN
    /// included) selected rather than branched on.
    #[inline(always)]
    pub fn colors_lanes<const W: usize>(&self, n: [[f32; W]; 3]) -> [[f32; W]; 3] {
        let [lx, ly, lz] = self.l.to_array();
        let (base, dif, spe) = (
            self.base.to_array(),
            self.diffuse.to_array(),
            self.specular.to_array(),
        );
        let mut lit = [false; W];
        let mut nl = [0.0f32; W];
        let mut rv = [0.0f32; W];
        for k in 0..W {
            let d = n[0][k] * lx + n[1][k] * ly + n[2][k] * lz;
            lit[k] = d > 0.0;
            let l = if d < 1.0 { d } else { 1.0 };
            nl[k] = l;
            rv[k] = 2.0 * l * n[2][k] - lz;
        }
        self.power.pow_lanes(&mut rv);
        let mut out = [[0.0f32; W]; 3];
        for ch in 0..3 {
            for k in 0..W {
                let c = base[ch] + dif[ch] * nl[k] + spe[ch] * rv[k];
                out[ch][k] = if lit[k] { c } else { base[ch] };
            }
        }
        out
    }

    /// [`PhongOneLight::color`] split for a textured surface (see
    /// [`LightRig::shade_parts`]): the ambient and diffuse part, which the texel
    /// multiplies, and the specular part, added.
    #[inline(always)]
    pub fn parts(&self, n: Vec3) -> (Vec3, Vec3) {
        let nl = n.dot(self.l);
        if !(nl > 0.0) {
            return (self.base, Vec3::ZERO);
        }
        let l = if nl < 1.0 { nl } else { 1.0 };
        let rv = 2.0 * l * n.z - self.l.z;
        (self.base + self.diffuse * l, self.specular * self.power.pow(rv))
    }

    /// At `W` unnormalized normals `n` (renormalized here): `N·L` capped at 1, and
    /// the specular factor `clamp(R·V)^n` with `R·V = 2(N·L)N_z − L_z` (both still to
    /// be zeroed where `N·L ≤ 0`): the per-pixel part of [`PhongRow`] and of
    /// [`PhongOneLight::parts_lanes`].
    #[inline(always)]
    fn cosines<const W: usize>(&self, n: [[f32; W]; 3]) -> ([f32; W], [f32; W]) {
        let [lx, ly, lz] = self.l.to_array();
        let mut nl = [0.0f32; W];
        let mut rv = [0.0f32; W];
        for k in 0..W {
            let (nx, ny, nz) = (n[0][k], n[1][k], n[2][k]);
            let len2 = nx * nx + ny * ny + nz * nz;
            // Masked rather than branched on, as in `rig_lanes::normalized`.
            let inv = keep(1.0 / len2.sqrt(), len2 > 0.0);
            let l = (nx * lx + ny * ly + nz * lz) * inv;
            let l = if l < 1.0 { l } else { 1.0 };
            nl[k] = l;
            rv[k] = 2.0 * l * (nz * inv) - lz;
        }
        self.power.pow_lanes(&mut rv);
        (nl, rv)
    }

    /// [`PhongOneLight::parts`] at `W` unnormalized normals at once (structure
    /// of arrays, renormalized here as [`PhongRow`] does): `(M, S)`, each `[r, g, b]`
    /// of lanes.
    #[inline(always)]
    pub fn parts_lanes<const W: usize>(&self, n: [[f32; W]; 3]) -> ([[f32; W]; 3], [[f32; W]; 3]) {
        let (base, dif, spe) = (
            self.base.to_array(),
            self.diffuse.to_array(),
            self.specular.to_array(),
        );
        let (nl, rv) = self.cosines(n);
        let mut m = [[0.0f32; W]; 3];
        let mut s = [[0.0f32; W]; 3];
        for k in 0..W {
            let lit = nl[k] > 0.0;
            let (dn, sp) = (keep(nl[k], lit), keep(rv[k], lit));
            for ch in 0..3 {
                m[ch][k] = base[ch] + dif[ch] * dn;
                s[ch][k] = spe[ch] * sp;
            }
        }
        (m, s)
    }

    /// [`PhongOneLight::parts_lanes`] at 16 lanes in AVX-512 registers: the operations
    /// of [`PhongOneLight::cosines`] and `parts_lanes` lane by lane, in the same order
    /// (a square root and an IEEE division for `1/|N|`; `min` for `N·L < 1 ? N·L : 1`,
    /// which x86 evaluates so; the power through [`Power::pow_lanes`]), so the same bits.
    ///
    /// # Safety
    ///
    /// AVX-512 F enabled in the caller.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    pub(crate) unsafe fn parts_zmm(
        &self,
        n: [std::arch::x86_64::__m512; 3],
    ) -> ([std::arch::x86_64::__m512; 3], [std::arch::x86_64::__m512; 3]) {
        use std::arch::x86_64::*;
        // SAFETY (whole block): the caller's AVX-512 F; the load and store are of 16 lanes.
        unsafe {
            let (lx, ly, lz) = (
                _mm512_set1_ps(self.l.x),
                _mm512_set1_ps(self.l.y),
                _mm512_set1_ps(self.l.z),
            );
            let [nx, ny, nz] = n;
            let zero = _mm512_setzero_ps();
            let len2 = _mm512_add_ps(
                _mm512_add_ps(_mm512_mul_ps(nx, nx), _mm512_mul_ps(ny, ny)),
                _mm512_mul_ps(nz, nz),
            );
            let inv = _mm512_maskz_mov_ps(
                _mm512_cmp_ps_mask::<_CMP_GT_OQ>(len2, zero),
                _mm512_div_ps(_mm512_set1_ps(1.0), _mm512_sqrt_ps(len2)),
            );
            let l = _mm512_mul_ps(
                _mm512_add_ps(
                    _mm512_add_ps(_mm512_mul_ps(nx, lx), _mm512_mul_ps(ny, ly)),
                    _mm512_mul_ps(nz, lz),
                ),
                inv,
            );
            let l = _mm512_min_ps(l, _mm512_set1_ps(1.0));
            let rv = _mm512_sub_ps(
                _mm512_mul_ps(_mm512_mul_ps(_mm512_set1_ps(2.0), l), _mm512_mul_ps(nz, inv)),
                lz,
            );
            let mut lanes = [0.0f32; 16];
            _mm512_storeu_ps(lanes.as_mut_ptr(), rv);
            self.power.pow_lanes(&mut lanes);
            let rv = _mm512_loadu_ps(lanes.as_ptr());
            let lit = _mm512_cmp_ps_mask::<_CMP_GT_OQ>(l, zero);
            let (dn, sp) = (_mm512_maskz_mov_ps(lit, l), _mm512_maskz_mov_ps(lit, rv));
            let (base, dif, spe) = (
                self.base.to_array(),
                self.diffuse.to_array(),
                self.specular.to_array(),
            );
            let mut m = [zero; 3];
            let mut s = [zero; 3];
            for ch in 0..3 {
                m[ch] = _mm512_add_ps(
                    _mm512_set1_ps(base[ch]),
                    _mm512_mul_ps(_mm512_set1_ps(dif[ch]), dn),
                );
                s[ch] = _mm512_mul_ps(_mm512_set1_ps(spe[ch]), sp);
            }
            (m, s)
        }
    }

    /// Row `j` of a triangle whose normals have the plane equations `setup`.
    #[inline(always)]
    pub fn row(&self, setup: &Setup<3>, j: usize) -> PhongRow<P> {
        PhongRow {
            shader: *self,
            ar: setup.row_attrs(j),
            d: setup.dadx,
            x0: setup.x0,
        }
    }

    /// Shades and writes pixels `i0..i1` of row `j` (orthographic; `color` and `depth`
    /// are the whole row), [`LANES`] at a time and branch-free, so the lane loops become
    /// SIMD; with `DEPTH` each pixel is also depth-tested (by selection). Returns the
    /// pixels written.
    #[inline(always)]
    pub fn span<const DEPTH: bool>(
        &self,
        setup: &Setup<3>,
        j: usize,
        span: [usize; 2],
        color: &mut [u32],
        depth: &mut [f32],
    ) -> u32 {
        use crate::raster::span::{depth_span, write_span};
        let row = self.row(setup, j);
        if !DEPTH {
            write_span::<LANES, _>(color, span, &row);
            return (span[1] - span[0]) as u32;
        }
        let zr = setup.row_plane(setup.z, j);
        depth_span(color, depth, span, &row, [zr, setup.z[1], setup.x0])
    }
}

/// One row of a [`PhongOneLight`] span: the normal `ar + d·(i + ½ − x0)` at pixel `i`.
#[derive(Debug, Clone, Copy)]
pub struct PhongRow<P: Power> {
    shader: PhongOneLight<P>,
    ar: [f32; 3],
    d: [f32; 3],
    x0: f32,
}

impl<P: Power, const W: usize> Chunk<W> for PhongRow<P> {
    /// The model at `W` pixels at once, as plain arrays of scalars (structure of
    /// arrays), so each loop below is one SIMD loop.
    #[inline(always)]
    fn colors(&self, p: usize) -> [u32; W] {
        let (ar, d) = (self.ar, self.d);
        let xs = crate::raster::span::pixel_offsets::<W>(p, self.x0);
        let n: [[f32; W]; 3] = std::array::from_fn(|c| std::array::from_fn(|k| ar[c] + d[c] * xs[k]));
        self.shader.colors_at(n)
    }
}

impl<P: Power> PhongOneLight<P> {
    /// The packed colours (`0x00RRGGBB`, each channel `round(255·clamp(c, 0, 1))`) at
    /// `W` unnormalized normals `n` (renormalized here): the per-pixel part of
    /// [`PhongRow`], and the same bits lane by lane for any `W`.
    #[inline(always)]
    pub fn colors_at<const W: usize>(&self, n: [[f32; W]; 3]) -> [u32; W] {
        use crate::raster::span::{clamp, to_byte};
        let (base, dif, spe) = (
            self.base.to_array(),
            self.diffuse.to_array(),
            self.specular.to_array(),
        );
        let (nl, rv) = self.cosines(n);
        // A plain loop: `array::from_fn` with this body is not always inlined.
        let mut out = [0u32; W];
        for k in 0..W {
            let lit = nl[k] > 0.0;
            let (dn, sp) = (keep(nl[k], lit), keep(rv[k], lit));
            let q = |ch: usize| to_byte(clamp(base[ch] + dif[ch] * dn + spe[ch] * sp, 0.0, 1.0) * 255.0);
            out[k] = (q(0) << 16) | (q(1) << 8) | q(2);
        }
        out
    }
}

/// The one-light model in 16-lane packed chunks ([`crate::raster::packed_zmm`]): the
/// normal `a₀ + ∂a/∂y·(y_c − y₀)` then `+ ∂a/∂x·(i + ½ − x₀)` per lane (as
/// [`PhongRow`] has it), [`PhongOneLight::parts_zmm`], and the colour
/// `M + S` clamped and packed by the operations of [`PhongOneLight::colors_at`] (x86's
/// `max` and `min` select as its comparisons do), so the same bits.
#[cfg(target_arch = "x86_64")]
impl<P: Power> crate::raster::packed_zmm::ZmmPixels<3> for PhongOneLight<P> {
    type Triangle = ();

    #[inline(always)]
    unsafe fn triangle(&self, _: &[crate::raster::ScreenVertex<3>; 3]) {}

    #[inline(always)]
    unsafe fn colors(
        &self,
        _: &(),
        setup: &Setup<3>,
        i: std::arch::x86_64::__m512i,
        j: std::arch::x86_64::__m512i,
        _: u16,
    ) -> std::arch::x86_64::__m512i {
        use crate::raster::packed_zmm;
        use std::arch::x86_64::*;
        // SAFETY: the caller's AVX2, AVX-512 F and VL.
        unsafe {
            let (n, _, _) = packed_zmm::attributes(setup, i, j);
            let (m, s) = self.parts_zmm(n);
            packed_zmm::pack_rgb([
                _mm512_add_ps(m[0], s[0]),
                _mm512_add_ps(m[1], s[1]),
                _mm512_add_ps(m[2], s[2]),
            ])
        }
    }
}

/// The per-pixel rows' colours at the interpolated normals of [`crate::raster::tiny`]'s
/// batches.
impl<P: Power> crate::raster::tiny::PointColors<3> for PhongOneLight<P> {
    #[inline(always)]
    fn point_colors(&self, a: &[[f32; crate::raster::tiny::LANES]; 3]) -> [u32; crate::raster::tiny::LANES] {
        self.colors_at(*a)
    }
}

/// Rows of per-pixel Phong under one light, for the masked writers, in chunks of
/// [`LANES`] (a pixel costs enough that wider chunks lose on short spans).
///
/// Measured again on an AMD EPYC (Zen 4) VM, one thread, 1920x1080, 7 alternating
/// rounds, 8 lanes against 4: the seed sphere 0.90 and 0.99 (two sets), the teapot
/// 0.98, the bunny 1.02, a small sphere (`--orthographic 6`) 1.05; callgrind 0.91 on
/// the seed and 1.016 on the small sphere. Not a clear gain, so 4 lanes stay (textured
/// Phong, whose lookup is 8 lanes wide, uses 8: `systems::fill_textured`). On CPUs with
/// AVX-512 the fill takes 16 ([`crate::raster::masked::WIDE_512`]: on Zen 5 the seed
/// 0.69 of the time at 4; the teapot 0.79 at 8 against 4, 0.85 at 16 against 8); every
/// width gives the same bits.
impl<P: Power, const W: usize> RowChunks<3, W> for PhongOneLight<P> {
    type Row = PhongRow<P>;
    #[inline(always)]
    fn row(&self, setup: &Setup<3>, j: usize) -> PhongRow<P> {
        PhongOneLight::row(self, setup, j)
    }
}

/// Runs `$body` with `$one` bound to the one-light model of `$material` under `$rig`
/// (see [`applies`]), its colour products folded once and its specular power chosen
/// once: none when `ks = 0`, repeated squaring for an integer exponent up to 1024
/// (unrolled for the default material's 4: [`ConstPower`](crate::optics::power::ConstPower)),
/// `powf` otherwise. (A macro, because a closure cannot be generic over the power.)
macro_rules! with_one_light {
    ($material:expr, $rig:expr, |$one:ident| $body:block) => {{
        use $crate::optics::one_light::PhongOneLight;
        use $crate::optics::power::{ConstPower, IntPower, NoSpecular, RealPower};
        let (material, rig) = ($material, $rig);
        let n = material.shininess;
        if material.ks == 0.0 {
            let $one = &PhongOneLight::new(material, rig, NoSpecular);
            $body
        } else if n == 4.0 {
            let $one = &PhongOneLight::new(material, rig, ConstPower::<4>);
            $body
        } else if n.fract() == 0.0 && (0.0..=1024.0).contains(&n) {
            let $one = &PhongOneLight::new(material, rig, IntPower(n as u32));
            $body
        } else {
            let $one = &PhongOneLight::new(material, rig, RealPower(n));
            $body
        }
    }};
}
pub(crate) use with_one_light;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::unit;
    use crate::optics::per_pixel::PhongShader;
    use crate::optics::power::{IntPower, NoSpecular, RealPower};
    use crate::optics::DirectionalLight;
    use crate::raster::test_floats::float_in;
    use crate::raster::PixelShader;
    use proptest::prelude::*;

    /// The unit roundoff of f32, `2⁻²⁴`.
    const U: f32 = f32::EPSILON / 2.0;

    /// A direction: any unit vector, or one of the axes, or (for the normal) the light
    /// direction itself or a few ulp from it, where `N·L` rounds to above 1.
    fn direction() -> impl Strategy<Value = Vec3> {
        prop_oneof![
            6 => (float_in(-1.0, 1.0), float_in(-1.0, 1.0), float_in(-1.0, 1.0))
                .prop_filter("a direction", |v| Vec3::from(*v).length() > 1e-3)
                .prop_map(|v| unit(Vec3::from(v))),
            1 => prop::sample::select(vec![
                Vec3::X,
                Vec3::Y,
                Vec3::Z,
                -Vec3::Z,
                unit(Vec3::new(-1.0, 1.0, 1.0)),
            ]),
        ]
    }

    fn color(max: f32) -> impl Strategy<Value = Vec3> {
        (0.0..max, 0.0..max, 0.0..max).prop_map(Vec3::from)
    }

    /// A material: `ks = 0` a quarter of the time, the shininess an integer (the squaring
    /// path) half of the time, up to the 1024 that [`with_one_light!`] takes by squaring.
    fn material() -> impl Strategy<Value = Material> {
        (
            color(1.0),
            float_in(0.0, 1.0),
            float_in(0.0, 1.0),
            prop_oneof![1 => Just(0.0f32), 3 => float_in(0.0, 1.0)],
            prop_oneof![
                1 => (0u32..=1024).prop_map(|n| n as f32),
                1 => (0u32..64).prop_map(|n| n as f32),
                2 => float_in(0.0, 300.0),
            ],
            color(1.0),
        )
            .prop_map(|(color, ka, kd, ks, shininess, specular)| Material {
                color,
                ka,
                kd,
                ks,
                shininess,
                specular,
            })
    }

    fn rig(l: Vec3, ambient: Vec3, radiance: Vec3) -> LightRig {
        LightRig {
            ambient,
            directional: vec![DirectionalLight {
                to_light: l,
                radiance,
            }],
            point: vec![],
            eye: None,
        }
    }

    /// The bound on `|folded − general|` per channel, relative to the larger of the two
    /// (every term of the model is non-negative, so nothing cancels): `16·(1 + n)·u`
    /// for a specular exponent `n` (`n = 0` without a power), `u = 2⁻²⁴`. Its parts:
    /// the products associate differently (at most 3 roundings per term on either
    /// side, 2 more for the sums: about `10·u`); where `N·L` of two unit vectors rounds
    /// to above 1 (by up to about `6·u`), the folded `R·V` takes it capped at 1 and
    /// differs by up to `12·u` relative, which the power multiplies by `n`; and repeated
    /// squaring is within `(n − 1)·u` of the exact power (as any addition chain is),
    /// `powf` within an ulp. Measured over 3 million random cases: `4.7·u` without a
    /// power, `11.7·(1 + n)·u` at worst with one (when `N·L` rounds above 1).
    fn within(folded: Vec3, general: Vec3, n: f32) -> bool {
        let k = 16.0 * (1.0 + n);
        (0..3).all(|c| {
            let (f, g) = (folded[c], general[c]);
            (f - g).abs() <= k * U * f.max(g) + f32::MIN_POSITIVE
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]

        /// [`PhongOneLight::colors_lanes`] gives each lane the bits of
        /// [`PhongOneLight::color`], with every power [`with_one_light!`] picks, for
        /// unit normals lit and unlit, and for NaN normals.
        #[test]
        fn the_colour_lanes_are_the_colours_bit_for_bit(
            m in material(),
            l in direction(),
            n in prop::collection::vec(
                prop_oneof![8 => direction(), 1 => Just(Vec3::NAN), 1 => Just(Vec3::ZERO)],
                8,
            ),
        ) {
            let rig = rig(l, Vec3::new(0.2, 0.3, 0.4), Vec3::ONE);
            with_one_light!(&m, &rig, |one| {
                let lanes = one.colors_lanes::<8>(std::array::from_fn(|c| std::array::from_fn(|k| n[k][c])));
                for (k, &n) in n.iter().enumerate() {
                    let want = one.color(n).to_array().map(f32::to_bits);
                    let got = [lanes[0][k], lanes[1][k], lanes[2][k]].map(f32::to_bits);
                    prop_assert_eq!(got, want, "lane {} normal {}", k, n);
                }
            });
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(20000))]

        /// The folded model with each power it applies with (no specular power when
        /// `ks = 0`, squaring for an integer exponent, `powf` always) is the general
        /// [`LightRig::shade`] under the same single light, within [`within`]'s bound;
        /// [`with_one_light!`] picks one of them.
        #[test]
        fn the_folded_model_is_the_light_rig_within_rounding(
            n in direction(),
            l in direction(),
            m in material(),
            ambient in color(1.5),
            radiance in color(3.0),
            near_light in prop_oneof![3 => Just(None), 1 => (-3i32..=3).prop_map(Some)],
        ) {
            // Sometimes the normal is the light direction, or its largest component a few
            // ulp from it (at least 1/√3, so a few ulp keep its sign and exponent range).
            let n = match near_light {
                None => n,
                Some(ulp) => {
                    let mut v = l;
                    let c = v.abs().max_position();
                    v[c] = f32::from_bits(v[c].to_bits().wrapping_add_signed(ulp));
                    v
                }
            };
            let rig = rig(l, ambient, radiance);
            prop_assume!(applies(&rig));
            let general = rig.shade(&m, n, Vec3::ZERO);
            let shininess = m.shininess;
            let real = PhongOneLight::new(&m, &rig, RealPower(shininess)).color(n);
            prop_assert!(within(real, general, shininess), "powf: {real:?} against {general:?}");
            if shininess.fract() == 0.0 {
                let int = PhongOneLight::new(&m, &rig, IntPower(shininess as u32)).color(n);
                prop_assert!(within(int, general, shininess), "squaring: {int:?} against {general:?}");
            }
            if m.ks == 0.0 {
                let none = PhongOneLight::new(&m, &rig, NoSpecular).color(n);
                prop_assert!(within(none, general, 0.0), "no specular: {none:?} against {general:?}");
            }
            let picked = with_one_light!(&m, &rig, |one| { one.color(n) });
            prop_assert!(within(picked, general, shininess));
        }

        /// The per-pixel rows ([`PhongRow`], 4 lanes) against the general per-pixel
        /// shader ([`PhongShader`]: the interpolated normal renormalized, then
        /// [`LightRig::shade`] and [`pack`](crate::optics::pack)) on the same
        /// interpolated normals: every channel within one step of 255. Not bit for bit:
        /// besides the rounding of the colour above, the rows divide the dot product by
        /// the length once instead of normalizing the normal first, and round the byte
        /// half to even (`to_byte`) where `pack` rounds half up.
        #[test]
        fn the_folded_rows_are_the_general_pixel_shader_within_a_step(
            l in direction(),
            m in material(),
            ambient in color(1.5),
            radiance in color(3.0),
            a0 in (float_in(-1.0, 1.0), float_in(-1.0, 1.0), float_in(-1.0, 1.0)),
            dadx in (float_in(-0.2, 0.2), float_in(-0.2, 0.2), float_in(-0.2, 0.2)),
            dady in (float_in(-0.2, 0.2), float_in(-0.2, 0.2), float_in(-0.2, 0.2)),
            (x0, y0) in (float_in(0.0, 16.0), float_in(0.0, 16.0)),
            (j, p) in (0usize..16, 0usize..16),
        ) {
            let rig = rig(l, ambient, radiance);
            let setup = Setup::<3> {
                x0,
                y0,
                z: [0.5, 0.0, 0.0],
                inv_w: [1.0, 0.0, 0.0],
                a0: a0.into(),
                dadx: dadx.into(),
                dady: dady.into(),
            };
            let general = PhongShader { material: &m, rig: &rig };
            let ar = setup.row_attrs(j);
            let xs = crate::raster::span::pixel_offsets::<LANES>(p, setup.x0);
            let want: [u32; LANES] = std::array::from_fn(|k| {
                let a: [f32; 3] = std::array::from_fn(|c| ar[c] + setup.dadx[c] * xs[k]);
                PixelShader::<3>::shade(&general, &a)
            });
            let got: [u32; LANES] = with_one_light!(&m, &rig, |one| { one.row(&setup, j).colors(p) });
            for k in 0..LANES {
                let (g, w) = (crate::framebuffer::unpack(got[k]), crate::framebuffer::unpack(want[k]));
                prop_assert!(
                    (0..3).all(|c| g[c].abs_diff(w[c]) <= 1),
                    "pixel {}: {:?} against {:?}", p + k, g, w
                );
            }
        }
    }

    /// A component of an unnormalized normal: any float, a small range, or one of
    /// the awkward values (NaN, both zeros, infinity).
    #[cfg(target_arch = "x86_64")]
    fn component() -> impl Strategy<Value = f32> {
        prop_oneof![
            4 => float_in(-2.0, 2.0),
            1 => any::<f32>(),
            1 => prop::sample::select(vec![0.0, -0.0, f32::NAN, f32::INFINITY, 1.0]),
        ]
    }

    #[cfg(target_arch = "x86_64")]
    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]

        /// The 16-lane AVX-512 parts give the bits of the lane loops, lane by lane, for
        /// every power the folded model takes.
        #[test]
        fn zmm_parts_give_the_bits_of_the_lane_loops(
            n in prop::array::uniform3(prop::array::uniform16(component())),
            l in direction(),
            m in material(),
            ambient in color(1.0),
            radiance in color(2.0),
        ) {
            prop_assume!(std::arch::is_x86_feature_detected!("avx512f"));
            let rig = rig(l, ambient, radiance);
            let bits = |c: [[f32; 16]; 3]| c.map(|ch| ch.map(f32::to_bits));
            with_one_light!(&m, &rig, |one| {
                let (m8, s8) = one.parts_lanes::<16>(n);
                // SAFETY: AVX-512 F checked above; the loads and stores are of 16 lanes.
                let (mz, sz) = unsafe { zmm_parts(one, n) };
                prop_assert_eq!(bits(mz), bits(m8));
                prop_assert_eq!(bits(sz), bits(s8));
            });
        }
    }

    /// [`PhongOneLight::parts_zmm`] from and to arrays.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    unsafe fn zmm_parts<P: Power>(
        one: &PhongOneLight<P>,
        n: [[f32; 16]; 3],
    ) -> ([[f32; 16]; 3], [[f32; 16]; 3]) {
        use std::arch::x86_64::*;
        // SAFETY: AVX-512 F is enabled here; every load and store is of 16 lanes.
        unsafe {
            let (m, s) = one.parts_zmm(n.map(|c| _mm512_loadu_ps(c.as_ptr())));
            let out = |v: [__m512; 3]| {
                v.map(|v| {
                    let mut a = [0.0f32; 16];
                    _mm512_storeu_ps(a.as_mut_ptr(), v);
                    a
                })
            };
            (out(m), out(s))
        }
    }
}
