//! Watertightness of the fill rule as a property test, in the style of dEQP's fill-rule
//! tests: random meshes whose triangles share edges (fans, jittered grids, random depths
//! in perspective, random windings, vertices snapped to pixel centres and pixel edges)
//! are scan-converted with the renderer's own [`scan_triangle`] into an additive count
//! buffer. Every pixel whose centre lies inside the mesh's outline must be counted
//! exactly once, every pixel outside it never, and no pixel ever twice.
//!
//! The outline is computed in f64 from the boundary edges (edges used by one triangle);
//! pixels whose centre is within [`MARGIN`] pixels of the outline may go either way but
//! are still counted at most once. Centres on *internal* edges and at internal vertices
//! have no such slack: they must be counted exactly once.
//!
//! A second property sends planar grids through the whole clipping path (near plane,
//! guard band, perspective divide, fan triangulation of the cut polygons) as the fill
//! system does, and checks coverage against the exact ray/plane intersection in f64.

use phong_raster::glam::{self, Vec4};
use phong_raster::internals::raster::coverage::begin_samples;
use phong_raster::internals::raster::{
    clip_triangle, scan_triangle, to_screen, ClipVertex, Clipped, Scissor, ScreenVertex,
};
use phong_raster::Samples;
use proptest::prelude::*;

/// `lo..hi` in 2²⁴ even steps, drawn from integers: proptest 1.12's own `f32` range
/// sampler can fail a debug assertion inside it on some seeds (`self.low − result <
/// initial.step`), which fails a test for no fault of the code under it.
fn float_in(lo: f32, hi: f32) -> impl Strategy<Value = f32> + Clone {
    (0u32..1 << 24).prop_map(move |k| lo + (hi - lo) * (k as f32 / (1u32 << 24) as f32))
}

/// [`float_in`] for `f64`, in 2⁵³ steps.
fn float64_in(lo: f64, hi: f64) -> impl Strategy<Value = f64> + Clone {
    (0u64..1 << 53).prop_map(move |k| lo + (hi - lo) * (k as f64 / (1u64 << 53) as f64))
}

/// Pixels whose centre is closer than this to the outline are not classified.
const MARGIN: f64 = 1e-3;

fn sv(x: f32, y: f32) -> ScreenVertex<0> {
    ScreenVertex {
        x,
        y,
        z: 0.5,
        inv_w: 1.0,
        attrs: [],
    }
}

/// Additive count buffer of `tris` over `verts`, via the renderer's scan conversion.
fn count_buffer(verts: &[ScreenVertex<0>], tris: &[[u32; 3]], w: usize, h: usize) -> Vec<u8> {
    let mut count = vec![0u8; w * h];
    let scissor = Scissor {
        width: w,
        row0: 0,
        row1: h,
    };
    for t in tris {
        let tv = t.map(|i| verts[i as usize]);
        scan_triangle(&tv, scissor, |_, j, i0, i1| {
            for c in &mut count[j * w + i0..j * w + i1] {
                *c = c.saturating_add(1);
            }
        });
    }
    count
}

/// Edges used by exactly one triangle, as vertex-index pairs (oriented as in the triangle).
fn boundary_edges(tris: &[[u32; 3]]) -> Vec<(u32, u32)> {
    let mut uses = std::collections::HashMap::<(u32, u32), u32>::new();
    for t in tris {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            *uses.entry((a.min(b), a.max(b))).or_default() += 1;
        }
    }
    let mut out = vec![];
    for t in tris {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            if uses[&(a.min(b), a.max(b))] == 1 {
                out.push((a, b));
            }
        }
    }
    out
}

fn seg_dist(p: (f64, f64), a: (f64, f64), b: (f64, f64)) -> f64 {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let l2 = dx * dx + dy * dy;
    let t = if l2 > 0.0 {
        (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    ((p.0 - a.0 - t * dx).powi(2) + (p.1 - a.1 - t * dy).powi(2)).sqrt()
}

/// Additive count buffer of `tris` over `verts` per sample (`S` a pixel, sample `s` of
/// pixel `p` at `p·S + s`), via the renderer's sample walk.
fn sample_buffer<const S: usize>(
    verts: &[ScreenVertex<0>],
    tris: &[[u32; 3]],
    w: usize,
    h: usize,
) -> Vec<u8> {
    let mut count = vec![0u8; w * h * S];
    let scissor = Scissor {
        width: w,
        row0: 0,
        row1: h,
    };
    for t in tris {
        let tv = t.map(|i| verts[i as usize]);
        if let Some(walk) = begin_samples::<0, S>(&tv, scissor) {
            let [r0, r1] = walk.rows();
            assert!(r1 <= h);
            for j in r0..r1 {
                let [first, end] = walk.row(j);
                for s in 0..S {
                    assert!(first[s] >= 0 && end[s] <= w as i32);
                    for i in first[s]..end[s] {
                        let c = &mut count[(j * w + i as usize) * S + s];
                        *c = c.saturating_add(1);
                    }
                }
            }
        }
    }
    count
}

/// Checks the count buffer against the outline at the pixel centres; returns the number
/// of pixels classified as inside (for the failure message and the figures).
fn check_watertight(
    verts: &[ScreenVertex<0>],
    tris: &[[u32; 3]],
    w: usize,
    h: usize,
) -> Result<usize, String> {
    check_watertight_at(verts, tris, w, h, Samples::X1)
}

/// [`check_watertight`] at every sample position of `samples` (the pixel centres for
/// one sample): each sample inside the outline covered exactly once, none outside, none
/// twice. Returns the number of samples inside.
fn check_watertight_at(
    verts: &[ScreenVertex<0>],
    tris: &[[u32; 3]],
    w: usize,
    h: usize,
    samples: Samples,
) -> Result<usize, String> {
    let n = samples.count() as usize;
    let count = match samples {
        Samples::X1 => count_buffer(verts, tris, w, h),
        Samples::X4 => sample_buffer::<4>(verts, tris, w, h),
        Samples::X8 => sample_buffer::<8>(verts, tris, w, h),
        Samples::X16 => sample_buffer::<16>(verts, tris, w, h),
    };
    let edges: Vec<((f64, f64), (f64, f64))> = boundary_edges(tris)
        .into_iter()
        .map(|(a, b)| {
            let (a, b) = (verts[a as usize], verts[b as usize]);
            ((f64::from(a.x), f64::from(a.y)), (f64::from(b.x), f64::from(b.y)))
        })
        .collect();
    let mut inside_pixels = 0;
    for j in 0..h {
        for i in 0..w {
            for s in 0..n {
                let [dx, dy] = samples.position(s);
                let p = (i as f64 + f64::from(dx), j as f64 + f64::from(dy));
                let c = count[(j * w + i) * n + s];
                if c > 1 {
                    return Err(format!("pixel ({i}, {j}) sample {s} covered {c} times"));
                }
                let near = edges.iter().any(|&(a, b)| seg_dist(p, a, b) < MARGIN);
                if near {
                    continue;
                }
                // Crossing number of a ray towards +x with the outline.
                let mut crossings = 0;
                for &(a, b) in &edges {
                    if (a.1 > p.1) != (b.1 > p.1) {
                        let x = a.0 + (p.1 - a.1) * (b.0 - a.0) / (b.1 - a.1);
                        if x > p.0 {
                            crossings += 1;
                        }
                    }
                }
                let inside = crossings % 2 == 1;
                if inside {
                    inside_pixels += 1;
                }
                if c != inside as u8 {
                    return Err(format!(
                        "pixel ({i}, {j}) sample {s} at {:?} is {} the mesh but covered {c} times",
                        p,
                        if inside { "inside" } else { "outside" }
                    ));
                }
            }
        }
    }
    Ok(inside_pixels)
}

/// Snaps a coordinate to a pixel centre (`k + 0.5`), a pixel edge (`k`), or leaves it.
fn snap(x: f32, mode: u8) -> f32 {
    match mode {
        0 => (x - 0.5).round() + 0.5,
        1 => x.round(),
        _ => x,
    }
}

/// A jittered `nx × ny` grid of quads covering `[x0, x0 + cw·nx] × [y0, y0 + ch·ny]`:
/// boundary vertices only slide along the boundary, so the outline stays a rectangle.
/// Each quad's diagonal and each triangle's winding are chosen by `bits`.
#[allow(clippy::too_many_arguments)]
fn grid(
    nx: usize,
    ny: usize,
    origin: (f32, f32),
    cell: (f32, f32),
    jitter: &[(f32, f32)],
    bits: &[u8],
    snap_mode: u8,
) -> (Vec<(f32, f32)>, Vec<[u32; 3]>) {
    let mut pts = vec![];
    for j in 0..=ny {
        for i in 0..=nx {
            let (jx, jy) = jitter[(j * (nx + 1) + i) % jitter.len()];
            let jx = if i == 0 || i == nx { 0.0 } else { jx * 0.24 };
            let jy = if j == 0 || j == ny { 0.0 } else { jy * 0.24 };
            let x = origin.0 + cell.0 * (i as f32 + jx);
            let y = origin.1 + cell.1 * (j as f32 + jy);
            pts.push((snap(x, snap_mode), snap(y, snap_mode)));
        }
    }
    let id = |i: usize, j: usize| (j * (nx + 1) + i) as u32;
    let mut tris = vec![];
    for j in 0..ny {
        for i in 0..nx {
            let b = bits[(j * nx + i) % bits.len()];
            let (a, bb, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            if b & 1 == 0 {
                tris.extend([[a, bb, c], [a, c, d]]);
            } else {
                tris.extend([[a, bb, d], [bb, c, d]]);
            }
        }
    }
    (pts, tris)
}

/// Whether every triangle, in its canonical (unflipped) order, has a non-zero area of
/// one and the same sign: the mesh is a proper tiling with no fold. Snapping vertices
/// can break this; such cases are discarded.
fn is_tiling(verts: &[ScreenVertex<0>], tris: &[[u32; 3]]) -> bool {
    let areas: Vec<f64> = tris
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| verts[i as usize]);
            f64::from(b.x - a.x) * f64::from(c.y - a.y) - f64::from(c.x - a.x) * f64::from(b.y - a.y)
        })
        .collect();
    areas.iter().all(|&a| a > 0.0) || areas.iter().all(|&a| a < 0.0)
}

/// Reverses the winding of triangle `k` where `flips[k % len]` is set.
fn apply_flips(tris: &mut [[u32; 3]], flips: &[bool]) {
    for (k, t) in tris.iter_mut().enumerate() {
        if flips[k % flips.len()] {
            t.swap(1, 2);
        }
    }
}

const W: usize = 48;
const H: usize = 40;

/// A fixed seed, so that CI runs the same cases every time (set `PROPTEST_CASES` to run
/// more).
fn config(cases: u32) -> ProptestConfig {
    ProptestConfig {
        cases: std::env::var("PROPTEST_CASES")
            .ok()
            .and_then(|c| c.parse().ok())
            .unwrap_or(cases),
        failure_persistence: None,
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x5EED_0004),
        max_global_rejects: 1 << 16,
        ..ProptestConfig::default()
    }
}

proptest! {
    #![proptest_config(config(3000))]

    /// Jittered screen-space grids, partly off screen, with both windings and vertices
    /// snapped to pixel centres or edges in a third of the cases each.
    #[test]
    fn jittered_grids_cover_every_pixel_once(
        nx in 1usize..7, ny in 1usize..7,
        ox in float_in(-10.0, 20.0), oy in float_in(-10.0, 20.0),
        cw in float_in(0.3, 12.0), ch in float_in(0.3, 12.0),
        jitter in prop::collection::vec((float_in(-1.0, 1.0), float_in(-1.0, 1.0)), 64),
        bits in prop::collection::vec(0u8..2, 49),
        flips in prop::collection::vec(any::<bool>(), 72),
        snap_mode in 0u8..3,
    ) {
        // Snapping needs cells of a few pixels, or it folds the grid.
        let (cw, ch) = if snap_mode < 2 { (cw.max(3.0), ch.max(3.0)) } else { (cw, ch) };
        let (pts, mut tris) = grid(nx, ny, (ox, oy), (cw, ch), &jitter, &bits, snap_mode);
        let verts: Vec<_> = pts.iter().map(|&(x, y)| sv(x, y)).collect();
        prop_assume!(is_tiling(&verts, &tris));
        apply_flips(&mut tris, &flips);
        let r = check_watertight(&verts, &tris, W, H);
        prop_assert!(r.is_ok(), "{}", r.unwrap_err());
    }

    /// Fans around a centre: a star-shaped polygon of 3–40 spokes, random radii, random
    /// windings, sometimes snapped.
    #[test]
    fn fans_cover_every_pixel_once(
        cx in float_in(5.0, 43.0), cy in float_in(5.0, 35.0),
        radii in prop::collection::vec(float_in(0.2, 40.0), 3..40),
        phase in float_in(0.0, 6.3),
        flips in prop::collection::vec(any::<bool>(), 40),
        snap_mode in 0u8..3,
    ) {
        let n = radii.len();
        let mut verts = vec![sv(snap(cx, snap_mode), snap(cy, snap_mode))];
        for (k, &r) in radii.iter().enumerate() {
            // Snapped spokes need some length, or most fold.
            let r = if snap_mode < 2 { r.max(4.0) } else { r };
            let a = phase + std::f32::consts::TAU * k as f32 / n as f32;
            verts.push(sv(snap(cx + r * a.cos(), snap_mode), snap(cy + r * a.sin(), snap_mode)));
        }
        let mut tris: Vec<[u32; 3]> = (0..n).map(|k| [0, 1 + k as u32, 1 + ((k + 1) % n) as u32]).collect();
        // Snapping can fold a narrow spoke onto its neighbour; then it is not a fan.
        prop_assume!(is_tiling(&verts, &tris));
        apply_flips(&mut tris, &flips);
        let r = check_watertight(&verts, &tris, W, H);
        prop_assert!(r.is_ok(), "{}", r.unwrap_err());
    }

    /// Grids in perspective with a random depth (w) per vertex: the screen positions of
    /// shared vertices go through the same divide, so shared edges stay shared.
    #[test]
    fn perspective_grids_with_random_depths_cover_every_pixel_once(
        nx in 1usize..7, ny in 1usize..7,
        ox in float_in(-1.3, 0.5), oy in float_in(-1.3, 0.5),
        cw in float_in(0.02, 0.5), ch in float_in(0.02, 0.5),
        jitter in prop::collection::vec((float_in(-1.0, 1.0), float_in(-1.0, 1.0)), 64),
        ws in prop::collection::vec(float_in(0.05, 50.0), 64),
        bits in prop::collection::vec(0u8..2, 49),
        flips in prop::collection::vec(any::<bool>(), 72),
    ) {
        let (pts, mut tris) = grid(nx, ny, (ox, oy), (cw, ch), &jitter, &bits, 2);
        let (hw, hh) = (W as f32 * 0.5, H as f32 * 0.5);
        let verts: Vec<_> = pts
            .iter()
            .enumerate()
            .map(|(k, &(x, y))| {
                let w = ws[k % ws.len()];
                let v = ClipVertex { pos: Vec4::new(x * w, y * w, 0.5 * w, w), attrs: [] };
                to_screen::<0, true>(&v, hw, hh)
            })
            .collect();
        prop_assume!(is_tiling(&verts, &tris));
        apply_flips(&mut tris, &flips);
        let r = check_watertight(&verts, &tris, W, H);
        prop_assert!(r.is_ok(), "{}", r.unwrap_err());
    }
}

/// What the fill system does with one clip-space triangle: clip, divide, fan.
fn fill_clipped(t: &[ClipVertex<0>; 3], w: usize, h: usize, count: &mut [u8]) {
    let (hw, hh) = (w as f32 * 0.5, h as f32 * 0.5);
    let scissor = Scissor {
        width: w,
        row0: 0,
        row1: h,
    };
    let mut scan = |s: &[ScreenVertex<0>; 3]| {
        scan_triangle(s, scissor, |_, j, i0, i1| {
            for c in &mut count[j * w + i0..j * w + i1] {
                *c = c.saturating_add(1);
            }
        });
    };
    match clip_triangle(t) {
        Clipped::Inside => scan(&t.map(|v| to_screen::<0, true>(&v, hw, hh))),
        Clipped::Outside => {}
        Clipped::Cut(poly) => {
            let v = poly.vertices();
            let s0 = to_screen::<0, true>(&v[0], hw, hh);
            for k in 1..v.len() - 1 {
                scan(&[
                    s0,
                    to_screen::<0, true>(&v[k], hw, hh),
                    to_screen::<0, true>(&v[k + 1], hw, hh),
                ]);
            }
        }
    }
}

proptest! {
    #![proptest_config(config(1000))]

    /// A planar parallelogram, cut into a jittered grid, placed anywhere in view space —
    /// crossing the near plane, reaching far outside the guard band, seen edge-on or from
    /// behind — through clipping and the perspective divide. Each pixel must be covered
    /// once where its ray meets the parallelogram inside the depth range, and never where
    /// it misses, with a small margin for the f32 arithmetic.
    #[test]
    fn clipped_planes_in_perspective_cover_every_pixel_once(
        o in (float64_in(-30.0, 30.0), float64_in(-30.0, 30.0), float64_in(-40.0, 2.0)),
        u in (float64_in(-60.0, 60.0), float64_in(-60.0, 60.0), float64_in(-60.0, 60.0)),
        v in (float64_in(-60.0, 60.0), float64_in(-60.0, 60.0), float64_in(-60.0, 60.0)),
        n in (1usize..6, 1usize..6),
        jitter in prop::collection::vec((float64_in(-1.0, 1.0), float64_in(-1.0, 1.0)), 49),
        bits in prop::collection::vec(0u8..8, 36),
    ) {
        let (w, h) = (40usize, 32usize);
        let (near, far) = (0.5f64, 60.0f64);
        let proj = glam::dcamera::rh::proj::directx::perspective(1.0, w as f64 / h as f64, near, far);
        let (o, u, v) = (glam::DVec3::from(o), glam::DVec3::from(u), glam::DVec3::from(v));
        let normal = u.cross(v);
        prop_assume!(normal.length() > 1.0);
        let (nx, ny) = n;
        // Grid in (s, t) parameters of the parallelogram; boundary stays on the boundary.
        let mut params = vec![];
        for j in 0..=ny {
            for i in 0..=nx {
                let (jx, jy) = jitter[(j * (nx + 1) + i) % jitter.len()];
                let s = (i as f64 + if i == 0 || i == nx { 0.0 } else { 0.24 * jx }) / nx as f64;
                let t = (j as f64 + if j == 0 || j == ny { 0.0 } else { 0.24 * jy }) / ny as f64;
                params.push((s, t));
            }
        }
        let clip: Vec<Vec4> = params
            .iter()
            .map(|&(s, t)| (proj * (o + u * s + v * t).extend(1.0)).as_vec4())
            .collect();
        let mut count = vec![0u8; w * h];
        let id = |i: usize, j: usize| j * (nx + 1) + i;
        for j in 0..ny {
            for i in 0..nx {
                let b = bits[(j * nx + i) % bits.len()];
                let (a, bb, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
                let (t1, t2) = if b & 1 == 0 { ([a, bb, c], [a, c, d]) } else { ([a, bb, d], [bb, c, d]) };
                for (t, flip) in [(t1, b & 2 != 0), (t2, b & 4 != 0)] {
                    let t = if flip { [t[0], t[2], t[1]] } else { t };
                    let cv = t.map(|k| ClipVertex { pos: clip[k], attrs: [] });
                    fill_clipped(&cv, w, h, &mut count);
                }
            }
        }
        // Expected coverage from the ray through each pixel centre, in f64.
        let inv = proj.inverse();
        let mut mismatches = vec![];
        for j in 0..h {
            for i in 0..w {
                let c = count[j * w + i];
                prop_assert!(c <= 1, "pixel ({i}, {j}) covered {c} times");
                let ndc_x = (i as f64 + 0.5) / (w as f64 * 0.5) - 1.0;
                let ndc_y = 1.0 - (j as f64 + 0.5) / (h as f64 * 0.5);
                let p = inv.project_point3(glam::DVec3::new(ndc_x, ndc_y, 0.5));
                let dir = p.normalize();
                // Ray from the eye: o + s·u + t·v = r·dir.
                let m = glam::DMat3::from_cols(u, v, -dir);
                if m.determinant().abs() < 1e-9 * normal.length() {
                    continue;
                }
                let x = m.inverse() * (-o);
                let (s, t, r) = (x.x, x.y, x.z);
                let hit = dir * r;
                let depth = -hit.z; // view depth
                // Margins: in parameter space (relative to a pixel's footprint) and depth.
                let pix = depth.abs() * 2.0 * (0.5f64).tan() / h as f64;
                let es = 2e-3 * pix / u.length().max(1e-9) + 1e-6;
                let et = 2e-3 * pix / v.length().max(1e-9) + 1e-6;
                let ed = 1e-4 * depth.abs() + 1e-5;
                let grazing = (dir.dot(normal.normalize())).abs() < 1e-3;
                if grazing || r <= 0.0 && r > -1e-6 {
                    continue;
                }
                let inside = r > 0.0 && s > es && s < 1.0 - es && t > et && t < 1.0 - et
                    && depth > near + ed && depth < far - ed;
                let outside = r < 0.0 || s < -es || s > 1.0 + es || t < -et || t > 1.0 + et
                    || depth < near - ed || depth > far + ed;
                if inside && c != 1 || outside && c != 0 {
                    mismatches.push((i, j, c, s, t, depth));
                }
            }
        }
        prop_assert!(mismatches.is_empty(), "pixels wrongly covered (i, j, count, s, t, depth): {:?}", &mismatches[..mismatches.len().min(8)]);
    }
}

/// The sample counts of anti-aliasing, for the per-sample properties.
fn sample_count() -> impl Strategy<Value = Samples> {
    prop::sample::select(vec![Samples::X4, Samples::X8, Samples::X16])
}

proptest! {
    #![proptest_config(config(400))]

    /// The properties above per sample (issue 14): jittered grids, fans and grids in
    /// perspective, with vertices snapped to pixel centres, pixel edges or sample
    /// positions' grid (`k/32`, which puts samples exactly on edges and vertices): every
    /// sample inside the outline covered exactly once, none outside, none twice.
    #[test]
    fn jittered_grids_cover_every_sample_once(
        nx in 1usize..6, ny in 1usize..6,
        ox in float_in(-10.0, 20.0), oy in float_in(-10.0, 20.0),
        cw in float_in(0.3, 12.0), ch in float_in(0.3, 12.0),
        jitter in prop::collection::vec((float_in(-1.0, 1.0), float_in(-1.0, 1.0)), 64),
        bits in prop::collection::vec(0u8..2, 49),
        flips in prop::collection::vec(any::<bool>(), 72),
        snap_mode in 0u8..4,
        samples in sample_count(),
    ) {
        let (cw, ch) = if snap_mode != 2 { (cw.max(3.0), ch.max(3.0)) } else { (cw, ch) };
        let (pts, mut tris) = grid(nx, ny, (ox, oy), (cw, ch), &jitter, &bits, snap_mode.min(2));
        let on_samples = |x: f32| if snap_mode == 3 { (x * 32.0).round() / 32.0 } else { x };
        let verts: Vec<_> = pts.iter().map(|&(x, y)| sv(on_samples(x), on_samples(y))).collect();
        prop_assume!(is_tiling(&verts, &tris));
        apply_flips(&mut tris, &flips);
        let r = check_watertight_at(&verts, &tris, 40, 32, samples);
        prop_assert!(r.is_ok(), "N={}: {}", samples, r.unwrap_err());
    }

    #[test]
    fn fans_cover_every_sample_once(
        cx in float_in(5.0, 35.0), cy in float_in(5.0, 27.0),
        radii in prop::collection::vec(float_in(0.2, 30.0), 3..30),
        phase in float_in(0.0, 6.3),
        flips in prop::collection::vec(any::<bool>(), 40),
        snap_mode in 0u8..4,
        samples in sample_count(),
    ) {
        let n = radii.len();
        let sn = |x: f32| if snap_mode == 3 { (x * 32.0).round() / 32.0 } else { snap(x, snap_mode) };
        let mut verts = vec![sv(sn(cx), sn(cy))];
        for (k, &r) in radii.iter().enumerate() {
            let r = if snap_mode < 2 { r.max(4.0) } else { r };
            let a = phase + std::f32::consts::TAU * k as f32 / n as f32;
            verts.push(sv(sn(cx + r * a.cos()), sn(cy + r * a.sin())));
        }
        let mut tris: Vec<[u32; 3]> = (0..n).map(|k| [0, 1 + k as u32, 1 + ((k + 1) % n) as u32]).collect();
        prop_assume!(is_tiling(&verts, &tris));
        apply_flips(&mut tris, &flips);
        let r = check_watertight_at(&verts, &tris, 40, 32, samples);
        prop_assert!(r.is_ok(), "N={}: {}", samples, r.unwrap_err());
    }

    #[test]
    fn perspective_grids_with_random_depths_cover_every_sample_once(
        nx in 1usize..6, ny in 1usize..6,
        ox in float_in(-1.3, 0.5), oy in float_in(-1.3, 0.5),
        cw in float_in(0.02, 0.5), ch in float_in(0.02, 0.5),
        jitter in prop::collection::vec((float_in(-1.0, 1.0), float_in(-1.0, 1.0)), 64),
        ws in prop::collection::vec(float_in(0.05, 50.0), 64),
        bits in prop::collection::vec(0u8..2, 49),
        flips in prop::collection::vec(any::<bool>(), 72),
        samples in sample_count(),
    ) {
        let (pts, mut tris) = grid(nx, ny, (ox, oy), (cw, ch), &jitter, &bits, 2);
        let (w, h) = (40usize, 32usize);
        let (hw, hh) = (w as f32 * 0.5, h as f32 * 0.5);
        let verts: Vec<_> = pts
            .iter()
            .enumerate()
            .map(|(k, &(x, y))| {
                let wk = ws[k % ws.len()];
                let v = ClipVertex { pos: Vec4::new(x * wk, y * wk, 0.5 * wk, wk), attrs: [] };
                to_screen::<0, true>(&v, hw, hh)
            })
            .collect();
        prop_assume!(is_tiling(&verts, &tris));
        apply_flips(&mut tris, &flips);
        let r = check_watertight_at(&verts, &tris, w, h, samples);
        prop_assert!(r.is_ok(), "N={}: {}", samples, r.unwrap_err());
    }
}
