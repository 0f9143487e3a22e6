//! The faces of a mesh in spatial order (issue 16): sorted by the Morton code (Z-order)
//! of their centroids, so that faces next to each other in the list are next to each
//! other on the surface, as [`Mesh::spatially_ordered`](crate::Mesh::spatially_ordered)
//! arranges them.
//!
//! Why: every per-face pass of a frame walks the face list and reads the faces'
//! vertices through their indices. A scanned model lists its faces in no spatial
//! order (the Stanford bunny's runs of 64 faces span a median normal half-angle of
//! 138°, as the back-face system's notes measured), so the back-face test falls front
//! and back at random, the runs' normal cones decide almost none of them whole, and
//! the vertex reads miss the caches. Sorted, neighbouring faces share vertices and face the same way.
//!
//! The code interleaves the bits of the centroid quantized to [`BITS`] bits per axis
//! over the mesh's bounding box (x in the lowest bit); the sort is stable, so faces of
//! one cell keep their order.
//!
//! ## Design notes
//! Measured with the bunny reordered this way (AMD EPYC Zen 5 VM, `bench`, 5
//! alternating rounds, per-round ratios sorted/file order, Gouraud): 640x480 one thread
//! 0.909, two threads 0.836; 1920x1080 two threads 0.856, Phong 0.898. Mesa's llvmpipe
//! drawing the two files (two threads, 640x480, 3 alternating runs): 0.97–0.99.
//! With the binary ordering every OBJ model it loads (`/tmp/table.py`-style rounds:
//! llvmpipe with `LP_NUM_THREADS=2` on the file, then `bench` on one and two threads,
//! 5 rounds, medians of the per-round ratios): the bunny in Gouraud at 640x480 11.9x
//! llvmpipe's time (10.2x in file order, the same session), at 1080p 7.74x (6.39x),
//! in Phong at 1080p 7.14x (6.32x). Given the sorted file too (the same order, made
//! by a script), llvmpipe gains as well: 11.4x, 6.66x and 6.10x. The picture: 35 of 36 PNGs the same bit for bit
//! (every mode, perspective, models, scene files, textures); the cow in perspective
//! differs in 1 of 9209 covered pixels, a depth tie.

use glam::{DVec3, Vec3};

/// Bits per axis of the quantized centroid (a 30-bit code).
pub const BITS: u32 = 10;

/// The faces' order: `order[i]` is the face to put at position `i`.
pub fn morton_order(positions: &[Vec3], triangles: &[[u32; 3]]) -> Vec<usize> {
    let (lo, hi) = positions.iter().fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(p.as_dvec3()), hi.max(p.as_dvec3())),
    );
    let cells = f64::from((1u32 << BITS) - 1);
    let extent = hi - lo;
    // A flat box (a planar mesh) quantizes its flat axes to 0.
    let scale = DVec3::select(extent.cmpgt(DVec3::ZERO), cells / extent, DVec3::ZERO);
    let keys: Vec<u32> = triangles
        .iter()
        .map(|t| {
            let c = t.iter().map(|&v| positions[v as usize].as_dvec3()).sum::<DVec3>() / 3.0;
            let q = ((c - lo) * scale).clamp(DVec3::ZERO, DVec3::splat(cells));
            morton3(q.x as u32, q.y as u32, q.z as u32)
        })
        .collect();
    let mut order: Vec<usize> = (0..triangles.len()).collect();
    order.sort_by_key(|&f| keys[f]);
    order
}

/// The Morton code of a cell: the bits of `x`, `y` and `z` (each below `2^BITS`)
/// interleaved, `x` in bit 0.
///
/// ```
/// use phong_raster::mesh_order::morton3;
/// assert_eq!(morton3(1, 0, 0), 0b001);
/// assert_eq!(morton3(0, 1, 0), 0b010);
/// assert_eq!(morton3(3, 0, 1), 0b001_101);
/// ```
pub fn morton3(x: u32, y: u32, z: u32) -> u32 {
    spread(x) | (spread(y) << 1) | (spread(z) << 2)
}

/// The low [`BITS`] bits of `v`, two zero bits after each.
fn spread(v: u32) -> u32 {
    let mut v = v & ((1 << BITS) - 1);
    v = (v | (v << 16)) & 0x0300_00FF;
    v = (v | (v << 8)) & 0x0300_F00F;
    v = (v | (v << 4)) & 0x030C_30C3;
    (v | (v << 2)) & 0x0924_9249
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The spread puts bit `i` at bit `3i`, for every bit.
    #[test]
    fn spread_moves_each_bit_to_three_times_its_place() {
        for i in 0..BITS {
            assert_eq!(spread(1 << i), 1 << (3 * i));
        }
        assert_eq!(spread(u32::MAX), 0x0924_9249);
    }

    /// The order is a permutation, sorted by code, stable among equal codes; a flat or
    /// one-point mesh keeps its order.
    #[test]
    fn order_is_a_stable_permutation() {
        let mesh = crate::Mesh::uv_sphere(24, 12).unwrap();
        let order = morton_order(mesh.positions(), mesh.triangles());
        let mut seen = order.clone();
        seen.sort_unstable();
        assert_eq!(seen, (0..mesh.triangles().len()).collect::<Vec<_>>());
        let flat = [Vec3::ZERO, Vec3::X, Vec3::Y];
        assert_eq!(morton_order(&flat, &[[0, 1, 2], [2, 1, 0], [0, 2, 1]]), [0, 1, 2]);
        let point = [Vec3::ONE; 3];
        assert_eq!(morton_order(&point, &[[0, 1, 2], [0, 1, 2]]), [0, 1]);
    }

    /// Faces in order go from one corner of the box to the other: a grid of faces
    /// listed in a scrambled order comes back in Z-order of their cells.
    #[test]
    fn a_scrambled_grid_comes_back_in_z_order() {
        let n = 8u32;
        let mut positions = Vec::new();
        let mut tris = Vec::new();
        for j in 0..n {
            for i in 0..n {
                let base = positions.len() as u32;
                let (x, y) = (i as f32, j as f32);
                positions.extend([
                    Vec3::new(x, y, 0.0),
                    Vec3::new(x + 0.5, y, 0.0),
                    Vec3::new(x, y + 0.5, 0.0),
                ]);
                tris.push([base, base + 1, base + 2]);
            }
        }
        // A corner that makes the box's scale 128 cells a unit, so that each face's
        // quantized centroid is its grid cell times 128 plus the same offset.
        positions.push(Vec3::splat(1023.0 / 128.0));
        // Scrambled: face k to slot 37·k mod 64.
        let mut scrambled = vec![[0; 3]; tris.len()];
        for (k, t) in tris.iter().enumerate() {
            scrambled[k * 37 % tris.len()] = *t;
        }
        let order = morton_order(&positions, &scrambled);
        let cells: Vec<u32> = order
            .iter()
            .map(|&f| {
                let p = positions[scrambled[f][0] as usize];
                morton3(p.x as u32, p.y as u32, 0)
            })
            .collect();
        assert!(cells.windows(2).all(|w| w[0] < w[1]), "{cells:?}");
    }
}
