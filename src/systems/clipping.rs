//! The view-volume system: front faces against the view volume, once per frame.

use super::{FrameContext, FrameStats, Prepared};
use crate::components::MeshRef;
use crate::raster::{outcode, to_screen, ClipVertex};
use hecs::World;

/// For every visible entity, drops from [`Prepared::faces`] the front faces that cannot
/// draw: entirely outside one plane of the view volume (near, far or the guard band),
/// or of zero or non-finite area on screen; counts them, and the faces that the fill
/// will have to clip. Done once here rather than in each band of the fill, so the bands
/// only scan and the counts are exact at any thread count.
pub fn run(world: &mut World, ctx: &FrameContext, stats: &mut FrameStats) {
    let (hw, hh) = (ctx.width as f32 * 0.5, ctx.height as f32 * 0.5);
    for (mesh, prep) in world.query_mut::<(&MeshRef, &mut Prepared)>() {
        if !prep.visible || prep.reuse {
            continue;
        }
        let tris = mesh.0.triangles();
        let clip = &prep.clip;
        let mut counts = FrameStats::default();
        prep.faces.retain(|&f| {
            let t = tris[f as usize].map(|v| clip[v as usize]);
            let codes = t.map(outcode);
            if codes[0] & codes[1] & codes[2] != 0 || !t.iter().all(|p| p.is_finite()) {
                counts.triangles_outside += 1;
                return false;
            }
            if codes[0] | codes[1] | codes[2] != 0 {
                counts.triangles_clipped += 1;
                return true;
            }
            let s = t.map(|pos| {
                let v = ClipVertex::<0> { pos, attrs: [] };
                if ctx.perspective {
                    to_screen::<0, true>(&v, hw, hh)
                } else {
                    to_screen::<0, false>(&v, hw, hh)
                }
            });
            let area = (s[1].x - s[0].x) * (s[2].y - s[0].y) - (s[2].x - s[0].x) * (s[1].y - s[0].y);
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
