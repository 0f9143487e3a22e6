//! The view-volume system: front faces against the view volume, once per frame.

use super::{FrameContext, FrameStats, Prepared, CUT};
use crate::components::MeshRef;
use hecs::World;

/// For every visible entity, drops from [`Prepared::faces`] the front faces that cannot
/// draw: entirely outside one plane of the view volume (near, far or the guard band),
/// or of zero area on screen; counts them, and flags with [`CUT`] the faces that the
/// fill will have to clip. Works from the per-vertex outcodes of the vertex system. Done once here rather than in each band of the fill, so the bands
/// only scan and the counts are exact at any thread count.
pub fn run(world: &mut World, ctx: &FrameContext, stats: &mut FrameStats) {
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
                let c = clip[v as usize];
                if ctx.perspective {
                    c.truncate().truncate() / c.w
                } else {
                    c.truncate().truncate()
                }
            });
            let area = (p1 - p0).perp_dot(p2 - p0);
            if area.abs() > 0.0 && area.is_finite() {
                true
            } else {
                counts.triangles_degenerate_screen += 1;
                false
            }
        });
        stats.add(&counts);
        prep.counts.add(&counts);
    }
}
