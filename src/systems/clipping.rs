//! The view-volume system: front faces against the view volume, once per frame.

use super::{FrameContext, FrameStats, Prepared, CUT};
use crate::components::MeshRef;
use crate::raster::{clip_to_screen_xy, has_column_centre, has_row_centre};
use glam::Vec2;
use hecs::World;

/// For every visible entity, drops from [`Prepared::faces`] the front faces that cannot
/// draw: entirely outside one plane of the view volume (near, far or the guard band),
/// of zero area on screen, or covering no pixel centre; counts them, and flags with [`CUT`] the faces that the
/// fill will have to clip. Works from the per-vertex outcodes of the vertex system. Done once here rather than in each band of the fill, so the bands
/// only scan and the counts are exact at any thread count.
pub fn run(world: &mut World, ctx: &FrameContext, stats: &mut FrameStats) {
    let (hw, hh) = (ctx.width as f32 * 0.5, ctx.height as f32 * 0.5);
    let (width, height) = (ctx.width as usize, ctx.height as usize);
    for (mesh, prep) in world.query_mut::<(&MeshRef, &mut Prepared)>() {
        if !prep.visible || prep.reuse {
            continue;
        }
        let tris = mesh.0.triangles();
        let clip = &prep.clip;
        let mut counts = FrameStats::default();
        let codes = &prep.outcodes;
        prep.faces.retain_mut(|f| {
            let tri = tris[*f as usize];
            let [c0, c1, c2] = tri.map(|v| codes[v as usize]);
            if c0 & c1 & c2 != 0 {
                counts.triangles_outside += 1;
                return false;
            }
            if c0 | c1 | c2 != 0 {
                counts.triangles_clipped += 1;
                *f |= CUT;
                return true;
            }
            // Inside the view volume: w > 0, so the divide is safe.
            let [p0, p1, p2] = tri.map(|v| {
                let (x, y) = if ctx.perspective {
                    clip_to_screen_xy::<true>(clip[v as usize], hw, hh)
                } else {
                    clip_to_screen_xy::<false>(clip[v as usize], hw, hh)
                };
                Vec2::new(x, y)
            });
            let area = (p1 - p0).perp_dot(p2 - p0);
            if !(area.abs() > 0.0 && area.is_finite()) {
                counts.triangles_degenerate_screen += 1;
                return false;
            }
            // Covers no pixel centre (most triangles of a mesh finer than the pixels):
            // nothing for any band to do.
            let (lo, hi) = (p0.min(p1).min(p2), p0.max(p1).max(p2));
            if !has_row_centre(lo.y, hi.y, 0, height) || !has_column_centre(lo.x, hi.x, width) {
                counts.triangles_empty += 1;
                return false;
            }
            true
        });
        stats.add(&counts);
        prep.counts.add(&counts);
    }
}
