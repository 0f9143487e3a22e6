//! The view-volume system: front faces against the view volume, once per frame.

use super::{classify, gather, FrameContext, FrameStats, Prepared, CUT};
use crate::components::MeshRef;
use crate::raster::span::{max_by_compare, min_by_compare};
use crate::raster::{has_column_centre, row_range};
use glam::Vec2;
use hecs::World;

// Classes of a front face, as the clipping system finds them.
const KEEP: u8 = 0;
const CUT_FLAG: u8 = 1;
const OUTSIDE: u8 = 2;
const DEGENERATE: u8 = 3;
const EMPTY: u8 = 4;

/// For every visible entity, drops from [`Prepared::faces`] the front faces that cannot
/// draw: entirely outside one plane of the view volume (near, far or the guard band),
/// of zero area on screen, or covering no pixel centre; counts them, and flags with [`CUT`] the faces that the
/// fill will have to clip. Works from the per-vertex outcodes of the vertex system. Done once here rather than in each band of the fill, so the bands
/// only scan and the counts are exact at any thread count.
pub fn run(world: &mut World, ctx: &FrameContext, stats: &mut FrameStats) {
    let (width, height) = (ctx.width as usize, ctx.height as usize);
    for (mesh, prep) in world.query_mut::<(&MeshRef, &mut Prepared)>() {
        if !prep.visible || prep.reuse {
            continue;
        }
        let tris = mesh.0.triangles();
        let Prepared {
            faces,
            face_class,
            face_rows,
            screen,
            outcodes,
            kept_per_chunk,
            faces_next,
            ..
        } = prep;
        // Classify in parallel (pure per face), then compact, in parallel too.
        face_class.resize(faces.len(), (KEEP, [0, 0]));
        let faces_ro = &*faces;
        let all_rows = [0, height as u32];
        let hist = classify(ctx.parallel, face_class, kept_per_chunk, |k, (flag, rows)| {
            *rows = all_rows;
            let tri = tris[faces_ro[k] as usize];
            let [c0, c1, c2] = tri.map(|v| outcodes[v as usize]);
            *flag = if c0 & c1 & c2 != 0 {
                OUTSIDE
            } else if c0 | c1 | c2 != 0 {
                CUT_FLAG
            } else {
                // Inside the view volume: the vertex system computed the screen positions.
                let [p0, p1, p2] = tri.map(|v| {
                    let s = screen[v as usize];
                    Vec2::new(s[0], s[1])
                });
                let area = (p1 - p0).perp_dot(p2 - p0);
                // Compare-based extremes (NaN makes the area NaN: degenerate below).
                let (min, max) = (min_by_compare, max_by_compare);
                let lo = Vec2::new(min(min(p0.x, p1.x), p2.x), min(min(p0.y, p1.y), p2.y));
                let hi = Vec2::new(max(max(p0.x, p1.x), p2.x), max(max(p0.y, p1.y), p2.y));
                let r = row_range(lo.y, hi.y, height);
                if !(area.abs() > 0.0 && area.is_finite()) {
                    DEGENERATE
                } else if r[0] >= r[1] || !has_column_centre(lo.x, hi.x, width) {
                    // Covers no pixel centre (most triangles of a mesh finer than the
                    // pixels): nothing for any band to do.
                    EMPTY
                } else {
                    *rows = r;
                    KEEP
                }
            };
            (*flag, matches!(*flag, KEEP | CUT_FLAG))
        });
        // A stable compaction of the kept faces, in parallel like the classes.
        let (face_class, faces_ro) = (&*face_class, &*faces);
        gather(
            ctx.parallel,
            faces_ro.len(),
            kept_per_chunk,
            faces_next,
            face_rows,
            |k| {
                let (flag, rows) = face_class[k];
                match flag {
                    KEEP => Some((faces_ro[k], rows)),
                    CUT_FLAG => Some((faces_ro[k] | CUT, rows)),
                    _ => None,
                }
            },
        );
        std::mem::swap(faces, faces_next);
        let counts = FrameStats {
            triangles_clipped: hist[usize::from(CUT_FLAG)],
            triangles_outside: hist[usize::from(OUTSIDE)],
            triangles_degenerate_screen: hist[usize::from(DEGENERATE)],
            triangles_empty: hist[usize::from(EMPTY)],
            ..FrameStats::default()
        };
        stats.add(&counts);
        prep.counts.add(&counts);
    }
}
