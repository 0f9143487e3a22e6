//! Coarser levels of an arbitrary mesh (an OBJ model), built by meshoptimizer's
//! simplifier (the `meshopt` crate, 0.7.0, which compiles meshoptimizer's C++ with the
//! system compiler), for the error budget (issue 13 point 2; [`crate::lod`]).
//!
//! **Levels.** A mesh of at least [`MIN_TRIANGLES`] triangles gets, besides itself,
//! simplified versions of about 1/4, 1/16, 1/64 … of its triangles (down to
//! [`MIN_TRIANGLES`]/4), each simplified from the full mesh with its borders locked (a
//! material's submesh is one entity's mesh: locking its border keeps it sealed against
//! its neighbours), stopping when the simplifier cannot reduce further. The simplified
//! index buffer is compacted, so each level keeps, for every vertex it uses, the full
//! mesh's position, normal and texture coordinate: normals and `vt`s stay those of the
//! model.
//!
//! **Error bounds.** meshoptimizer reports each result's geometric error relative to the
//! mesh's extent (`meshopt_simplifyScale`, the bounding box's largest side `S`): a level
//! with relative error `e` moves no surface point more than `e·S`, so, with the
//! bounding sphere's radius `r` projected to `R` pixels, its silhouette is off by at most
//! `e·S/r · R` pixels: the level's `sag` ([`SphereLevel::sag`]) is `e·S/r`, the same
//! "deviation per pixel of radius" as a sphere's sagitta.
//!
//! **Shading.** The interior error of a mode, against the full-detail Phong render, is
//! predicted with the sphere's fitted model ([`crate::budget::shading_error`]) at the
//! level's effective angular step: per triangle `s_t` is the mean angle between its
//! vertex normals along its edges (about a sphere's step when the mesh is one; the
//! largest angle over-predicted Gouraud on the full models 2.5 to 3.5 times), and since the colour
//! error of Gouraud and Phong grows as `s²`, the pixels' RMSE as
//! `sqrt(mean(s⁴))` over the area, the effective step is `(ΣA_t·s_t⁴ / ΣA_t)^(1/4)`.
//! The full mesh in Phong is the reference itself (error 0). That alone under-predicts a
//! model's levels: the detail the simplifier removes changes the normals even where the
//! geometric error is far below a pixel (the bunny's level of 17361 of 69451 triangles,
//! 0.0013 of its radius off, measured 8.86 steps RMSE at 40x30 against the full Phong
//! render, where the step model said 2.06). So each level also carries its normal
//! deviation `θ` ([`normal_deviation`]: the RMS angle from each model normal to the
//! nearest level vertex's), and the prediction is `sqrt(ε_step² + (G·S·θ)²)` with
//! `G` = [`NORMAL_GAIN`] steps per radian at strength `S`.
//!
//! Measured against the full Phong render at 40x30, 160x120 and 640x480 (the seed's view,
//! normalized models), Gouraud on the full mesh: bunny 1.7 to 2.6 steps (predicted
//! 3.03), teapot 1.4 to 2.7 (2.71), spot 2.9 to 3.6 (5.25), suzanne 16.4 to 19.1
//! (30.0); the levels' `G·θ` bounded every level's measured error (the largest
//! measured/θ, 96 steps per radian, on the bunny's 4339-triangle level at 40x30).
//!
//! **What it buys on the shared models.** Their levels (1/4 of the bunny: `θ` 0.12 rad;
//! of spot: 0.34; of the teapot: 0.53; suzanne: 0.90) all predict more than 3 steps,
//! so within budgets up to 3 steps the budget keeps the full mesh and chooses only the
//! mode (Gouraud for the teapot at 3 steps, Phong elsewhere); a coarser level is taken where a budget or a far entity's share of the frame's
//! budget allows it (a smooth mesh of many triangles, or a model a few pixels across in
//! a frame of others).
//!
//! Levels are built once per mesh (keyed by [`Mesh::id`]) and shared by every entity
//! that draws it while anything holds them ([`levels_for`]).
//!
//! Bad input does not panic: a mesh meshoptimizer cannot reduce (every vertex on a
//! border, a degenerate mesh) keeps just itself, and a level that would not make a valid
//! [`Mesh`] is skipped.

use crate::components::MeshRef;
use crate::lod::{Levels, LevelsInner, SphereLevel};
use crate::mesh::Mesh;
use glam::{Vec2, Vec3};
use std::collections::HashMap;
use std::sync::{Mutex, OnceLock, Weak};

/// Meshes of fewer triangles get no coarser levels (only the mode is chosen).
pub const MIN_TRIANGLES: usize = 512;

/// The mesh's effective angular step `(ΣA·s⁴/ΣA)^(1/4)`, radians (see the module doc).
///
/// ```
/// use phong_raster::{mesh::Mesh, mesh_levels::effective_step};
/// let s = effective_step(&Mesh::uv_sphere(64, 32).unwrap());
/// assert!((s - std::f64::consts::PI / 32.0).abs() < 0.02, "{s}"); // about the sphere's step
/// ```
pub fn effective_step(mesh: &Mesh) -> f64 {
    let (p, n) = (mesh.positions(), mesh.normals());
    let (mut num, mut den) = (0.0f64, 0.0f64);
    for t in mesh.triangles() {
        let [a, b, c] = t.map(|i| i as usize);
        let area = f64::from((p[b] - p[a]).cross(p[c] - p[a]).length()) / 2.0;
        let angle = |u: Vec3, v: Vec3| f64::from(u.dot(v).clamp(-1.0, 1.0)).acos();
        let s = (angle(n[a], n[b]) + angle(n[b], n[c]) + angle(n[c], n[a])) / 3.0;
        if area.is_finite() && s.is_finite() {
            num += area * s.powi(4);
            den += area;
        }
    }
    if den > 0.0 {
        (num / den).powf(0.25)
    } else {
        0.0
    }
}

/// 8-bit steps of colour per radian of normal deviation at shading strength 1 (the
/// seed's material and light), calibrated on the shared models (see the module doc):
/// the bunny's level of 17361 triangles (`θ` = 0.120) measured 8.86 steps at 40x30,
/// 74 per radian; rounded up.
pub const NORMAL_GAIN: f64 = 100.0;

/// The interior error (8-bit steps RMSE) a level's normal deviation `theta` (radians,
/// [`normal_deviation`]) predicts at shading strength `strength`: `G·S·θ`.
pub fn normal_error(theta: f64, strength: f64) -> f64 {
    NORMAL_GAIN * strength * theta
}

/// The RMS angle (radians) between each vertex normal of `full` and the normal of the
/// nearest vertex of `level` (a uniform grid of cells about two of the level's edge
/// lengths, searched over the 27 cells about each vertex; a vertex with none there is
/// not counted). An upper estimate of how far the level's interpolated normals stray
/// from the model's: the detail the simplifier removed shows here even where its
/// geometric error is far below a pixel.
pub fn normal_deviation(full: &Mesh, level: &Mesh) -> f64 {
    let (lp, ln) = (level.positions(), level.normals());
    let (lo, hi) = lp
        .iter()
        .fold((Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)), |(a, b), p| {
            (a.min(*p), b.max(*p))
        });
    let area: f32 = level
        .triangles()
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| lp[i as usize]);
            (b - a).cross(c - a).length() / 2.0
        })
        .sum();
    let cell = 2.0 * (area / lp.len().max(1) as f32).sqrt();
    if !(cell > 0.0 && cell.is_finite()) {
        return 0.0;
    }
    let key = |p: Vec3| ((p - lo) / cell).floor().as_ivec3();
    let dims = key(hi) + glam::IVec3::ONE;
    if i64::from(dims.x) * i64::from(dims.y) * i64::from(dims.z) > 1 << 24 {
        return 0.0;
    }
    let index = |k: glam::IVec3| (k.x + dims.x * (k.y + dims.y * k.z)) as usize;
    // Counting sort of the level's vertices by cell.
    let mut start = vec![0u32; (dims.x * dims.y * dims.z) as usize + 1];
    for p in lp {
        start[index(key(*p)) + 1] += 1;
    }
    for i in 1..start.len() {
        start[i] += start[i - 1];
    }
    let mut fill = start.clone();
    let mut order = vec![0u32; lp.len()];
    for (i, p) in lp.iter().enumerate() {
        let c = index(key(*p));
        order[fill[c] as usize] = i as u32;
        fill[c] += 1;
    }
    let (mut sum, mut n) = (0.0f64, 0usize);
    for (p, normal) in full.positions().iter().zip(full.normals()) {
        let k = key(*p);
        let mut best = (f32::MAX, 0u32);
        for dz in -1..=1 {
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let q = k + glam::IVec3::new(dx, dy, dz);
                    if q.cmplt(glam::IVec3::ZERO).any() || q.cmpge(dims).any() {
                        continue;
                    }
                    let c = index(q);
                    for &i in &order[start[c] as usize..start[c + 1] as usize] {
                        let d = lp[i as usize].distance_squared(*p);
                        if d < best.0 {
                            best = (d, i);
                        }
                    }
                }
            }
        }
        if best.0 < f32::MAX {
            let a = f64::from(normal.dot(ln[best.1 as usize]).clamp(-1.0, 1.0)).acos();
            sum += a * a;
            n += 1;
        }
    }
    if n == 0 {
        0.0
    } else {
        (sum / n as f64).sqrt()
    }
}

/// The level entry for `mesh` with silhouette deviation `sag` per pixel of radius.
fn entry(mesh: &Mesh, sag: f64) -> SphereLevel {
    SphereLevel {
        slices: 0,
        stacks: 0,
        step: effective_step(mesh),
        sag,
        triangles: mesh.triangles().len() as u64,
        phong_is_reference: sag == 0.0,
        normal_deviation: 0.0,
    }
}

/// The full mesh's levels, coarsest first, the full mesh last (see the module doc).
pub fn build(full: &MeshRef) -> Levels {
    let mesh = &full.0;
    let mut levels = vec![(entry(mesh, 0.0), full.clone())];
    let n = mesh.triangles().len();
    if n >= MIN_TRIANGLES {
        let positions: Vec<[f32; 3]> = mesh.positions().iter().map(|v| v.to_array()).collect();
        let indices: Vec<u32> = mesh.triangles().iter().flatten().copied().collect();
        if let Ok(adapter) = meshopt::VertexDataAdapter::new(meshopt::typed_to_bytes(&positions), 12, 0) {
            let scale = f64::from(meshopt::simplify_scale(&adapter));
            let radius = f64::from(mesh.bounds().radius);
            let mut last = n;
            let mut target = n / 4;
            while target >= MIN_TRIANGLES / 4 {
                let mut error = 0.0f32;
                let simplified = meshopt::simplify(
                    &indices,
                    &adapter,
                    target * 3,
                    1.0,
                    meshopt::SimplifyOptions::LockBorder,
                    Some(&mut error),
                );
                let got = simplified.len() / 3;
                // Not reduced enough to be worth a level: the simplifier is stuck.
                if got == 0 || got * 10 > last * 8 {
                    break;
                }
                let sag = f64::from(error) * scale / radius;
                if let Some(m) = compact(mesh, &simplified).filter(|_| sag.is_finite()) {
                    let e = SphereLevel {
                        normal_deviation: normal_deviation(mesh, &m),
                        ..entry(&m, sag)
                    };
                    if std::env::var_os("PHONG_RASTER_LOD_DEBUG").is_some() {
                        eprintln!("level {got} triangles: {e:?}");
                    }
                    levels.push((e, MeshRef::new(m)));
                    last = got;
                }
                target /= 4;
            }
        }
    }
    levels.reverse();
    let (entries, meshes): (Vec<_>, Vec<_>) = levels.into_iter().unzip();
    Levels::from_meshes(entries, meshes)
}

/// A mesh of the full mesh's vertices used by `indices` (positions, normals, uvs).
fn compact(full: &Mesh, indices: &[u32]) -> Option<Mesh> {
    let mut remap = vec![u32::MAX; full.positions().len()];
    let (mut positions, mut normals, mut uvs) = (Vec::new(), Vec::new(), Vec::<Vec2>::new());
    let mut triangles = Vec::with_capacity(indices.len() / 3);
    for t in indices.chunks_exact(3) {
        let mut tri = [0u32; 3];
        for (k, &i) in t.iter().enumerate() {
            let i = i as usize;
            if remap[i] == u32::MAX {
                remap[i] = positions.len() as u32;
                positions.push(full.positions()[i]);
                normals.push(full.normals()[i]);
                if let Some(u) = full.uvs() {
                    uvs.push(u[i]);
                }
            }
            tri[k] = remap[i];
        }
        triangles.push(tri);
    }
    let m = Mesh::new(positions, normals, triangles).ok()?;
    if full.uvs().is_some() {
        m.with_uvs(uvs).ok()
    } else {
        Some(m)
    }
}

/// The levels of `mesh`, built on first need and shared while anything holds them: a
/// cache keyed by [`Mesh::id`], holding weak references.
pub fn levels_for(mesh: &MeshRef) -> Levels {
    type Cache = HashMap<u64, Weak<LevelsInner>>;
    static CACHE: OnceLock<Mutex<Cache>> = OnceLock::new();
    let cache = CACHE.get_or_init(Default::default);
    let id = mesh.0.id();
    if let Some(l) = cache
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .get(&id)
        .and_then(Weak::upgrade)
    {
        return Levels::from_inner(l);
    }
    // Built outside the lock: simplifying a large model takes a while.
    let levels = build(mesh);
    let mut map = cache.lock().unwrap_or_else(|e| e.into_inner());
    map.retain(|_, w| w.strong_count() > 0);
    map.insert(id, levels.downgrade());
    levels
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Arc;

    fn not_a_unit_sphere(slices: u32, stacks: u32) -> Mesh {
        let s = Mesh::uv_sphere(slices, stacks).unwrap();
        Mesh::new(
            s.positions().to_vec(),
            s.normals().to_vec(),
            s.triangles().to_vec(),
        )
        .unwrap()
    }

    #[test]
    fn a_fine_sphere_gets_coarser_levels_with_growing_error() {
        let full = MeshRef::new(not_a_unit_sphere(128, 64));
        let levels = build(&full);
        let l = levels.levels();
        assert!(l.len() >= 3, "{l:?}");
        assert_eq!(l.last().unwrap().sag, 0.0);
        for w in l.windows(2) {
            assert!(w[0].triangles < w[1].triangles && w[0].sag >= w[1].sag, "{w:?}");
        }
        // A sphere's sagitta bounds what the simplifier reports at the same triangles.
        assert!(l[0].sag > 0.0 && l[0].sag < 0.5, "{:?}", l[0]);
        assert!(Arc::ptr_eq(&levels.meshes().unwrap()[l.len() - 1].0, &full.0));
    }

    #[test]
    fn small_and_degenerate_meshes_keep_only_themselves() {
        let tri = Mesh::with_computed_normals(vec![Vec3::ZERO, Vec3::X, Vec3::Y], vec![[0, 1, 2]]).unwrap();
        assert_eq!(build(&MeshRef::new(tri)).levels().len(), 1);
        // Many triangles, all of one point's zero area: nothing to simplify, no panic.
        let p = vec![Vec3::ZERO; 3000];
        let t: Vec<[u32; 3]> = (0..1000).map(|i| [3 * i, 3 * i + 1, 3 * i + 2]).collect();
        if let Ok(m) = Mesh::with_computed_normals(p, t) {
            assert!(!build(&MeshRef::new(m)).levels().is_empty());
        }
    }

    #[test]
    fn a_small_view_with_a_loose_budget_takes_a_coarser_level_and_a_large_one_the_full() {
        let levels = build(&MeshRef::new(not_a_unit_sphere(128, 64)));
        let l = levels.levels();
        let at = |r: f64, e: f32| {
            let b = crate::budget::Budget::new(e, 0.5).unwrap();
            crate::lod::choose(l, None, &b, &crate::lod::Seen::orthographic(r), None)
        };
        let far = at(5.0, 16.0);
        assert!(far.meets && far.level < l.len() - 1, "{far:?}");
        let near = at(400.0, 1.0);
        assert_eq!(near.level, l.len() - 1, "{near:?}");
        // Hysteresis: a still view keeps its choice.
        let again = crate::lod::choose(
            l,
            None,
            &crate::budget::Budget::new(16.0, 0.5).unwrap(),
            &crate::lod::Seen::orthographic(5.0),
            Some(far),
        );
        assert_eq!((again.level, again.mode), (far.level, far.mode));
    }

    #[test]
    fn levels_are_shared() {
        let full = MeshRef::new(not_a_unit_sphere(64, 32));
        let a = levels_for(&full);
        let b = levels_for(&full);
        assert!(a.ptr_eq(&b));
    }
}
