//! The view-volume system: front faces against the view volume, once per frame.

use super::{for_each_indexed, FrameContext, FrameStats, Prepared, CUT};
use crate::components::MeshRef;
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
            ..
        } = prep;
        // Classify in parallel (pure per face), then compact on one thread.
        face_class.resize(faces.len(), (KEEP, [0, 0]));
        let faces_ro = &*faces;
        let all_rows = [0, height as u32];
        for_each_indexed(ctx.parallel, face_class, |k, (flag, rows)| {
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
                let (lo, hi) = (p0.min(p1).min(p2), p0.max(p1).max(p2));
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
        });
        let mut counts = FrameStats::default();
        face_rows.clear();
        let mut kept = 0;
        for k in 0..faces.len() {
            let (flag, rows) = face_class[k];
            let f = faces[k];
            match flag {
                KEEP | CUT_FLAG => {
                    if flag == CUT_FLAG {
                        counts.triangles_clipped += 1;
                    }
                    faces[kept] = if flag == CUT_FLAG { f | CUT } else { f };
                    face_rows.push(rows);
                    kept += 1;
                }
                OUTSIDE => counts.triangles_outside += 1,
                DEGENERATE => counts.triangles_degenerate_screen += 1,
                _ => counts.triangles_empty += 1,
            }
        }
        faces.truncate(kept);
        stats.add(&counts);
        prep.counts.add(&counts);
    }
}
