//! The silhouette system (anti-aliasing without a depth test): the screen edges where a
//! drawn face meets a face that is not drawn (a back face, a face dropped by the
//! view-volume system, or no face: a boundary), once per frame, for the coverage storage
//! of [`crate::raster::multisample`].
//!
//! Why: one convex mesh's front faces tile its outline without overlapping, so a pixel
//! whose square no such edge crosses is either wholly outside the outline or wholly
//! inside it, where its samples belong to the faces around it and its single-sample
//! colour (the face over its centre) is the answer up to the shading difference across
//! an inner edge (nothing for Gouraud and Phong, whose colours are continuous there). Only
//! the pixels the silhouette crosses mix the mesh with the background; the fill marks
//! those (from these edges) and box-filters their samples. So the sample walk runs only
//! near the silhouette, and a frame costs the single-sample frame and little more.
//!
//! The mesh's edge adjacency (the face across each edge) is computed once per mesh and
//! kept in the entity's [`RenderCache`]. A frame whose drawn faces include one the fill
//! must clip has no exact screen edges here, and takes the per-sample storage instead
//! ([`RenderCache`]'s `silhouette_exact`).

use super::{RenderCache, CUT, FACE_INDEX};
use crate::components::MeshRef;
use hecs::World;
use std::collections::HashMap;

/// No face across an edge.
const NONE: u32 = u32::MAX;

/// The face across each edge `k` (vertices `k`, `k + 1`) of every triangle, or [`NONE`]
/// (a boundary, or an edge shared by more than two faces).
pub fn adjacency(tris: &[[u32; 3]]) -> Vec<[u32; 3]> {
    // Per undirected edge: how many faces use it and the first two (face, edge).
    type Uses = (u32, [(u32, u8); 2]);
    let mut uses: HashMap<(u32, u32), Uses> = HashMap::with_capacity(tris.len() * 3 / 2);
    for (f, t) in tris.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            let e = uses.entry((a.min(b), a.max(b))).or_insert((0, [(NONE, 0); 2]));
            if e.0 < 2 {
                e.1[e.0 as usize] = (f as u32, k as u8);
            }
            e.0 += 1;
        }
    }
    let mut out = vec![[NONE; 3]; tris.len()];
    for (count, [(f, k), (g, l)]) in uses.into_values() {
        if count == 2 {
            out[f as usize][k as usize] = g;
            out[g as usize][l as usize] = f;
        }
    }
    out
}

/// For every visible entity, the screen edges of its silhouette into
/// `RenderCache::silhouette` (`[x0, y0, x1, y1]`), and whether they are exact (no drawn
/// face is clipped). Run after the view-volume system, only for anti-aliased frames
/// without a depth test.
pub fn run(world: &mut World) {
    for (mesh, prep) in world.query_mut::<(&MeshRef, &mut RenderCache)>() {
        if !prep.visible {
            continue;
        }
        let tris = mesh.0.triangles();
        if prep.adjacency_of != Some(mesh.0.id()) {
            prep.adjacency = adjacency(tris);
            prep.adjacency_of = Some(mesh.0.id());
        }
        let RenderCache {
            faces,
            drawn,
            adjacency,
            screen,
            silhouette,
            silhouette_exact,
            ..
        } = prep;
        drawn.clear();
        drawn.resize(tris.len(), 0);
        *silhouette_exact = true;
        for &f in faces.iter() {
            drawn[(f & FACE_INDEX) as usize] = 1;
            if f & CUT != 0 {
                *silhouette_exact = false;
            }
        }
        silhouette.clear();
        if !*silhouette_exact {
            continue;
        }
        for &f in faces.iter() {
            let f = (f & FACE_INDEX) as usize;
            let t = tris[f];
            for k in 0..3 {
                let n = adjacency[f][k];
                if n == NONE || drawn[n as usize] == 0 {
                    let (a, b) = (screen[t[k] as usize], screen[t[(k + 1) % 3] as usize]);
                    silhouette.push([a[0], a[1], b[0], b[1]]);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn faces_across_edges() {
        // Two triangles sharing the edge 1-2, and a third sharing 0-1 of the first.
        let tris = [[0, 1, 2], [2, 1, 3], [1, 0, 4]];
        let adj = adjacency(&tris);
        assert_eq!(adj[0], [2, 1, NONE]);
        assert_eq!(adj[1], [0, NONE, NONE]);
        assert_eq!(adj[2], [0, NONE, NONE]);
        // A fourth face on edge 1-2: no neighbour across it for anyone.
        let adj = adjacency(&[[0, 1, 2], [2, 1, 3], [1, 2, 5]]);
        assert_eq!((adj[0][1], adj[1][0], adj[2][0]), (NONE, NONE, NONE));
    }
}
