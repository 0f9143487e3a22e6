//! The normal transformation of the design card (this file was `vertices.rs`): for the
//! vertices of front faces only (those the back-face culling marked), the clip-space
//! position, its outcode against the view volume and, inside it, the screen position,
//! depth and `1/w`; for Gouraud and Phong the view-space unit normal `unit(M⁻ᵀ n)`; and
//! the view-space position when the lights or the camera make shading depend on it.
//!
//! Design: the positions go with the normals in this one system, because both are
//! per-vertex work over the same marked vertices; clip position, outcode and screen
//! position are one pass (ce32848), and a vertex is projected to the screen once per
//! frame here, not once per face that uses it in the view-volume system and the fill
//! (c96adf1). Flat shading transforms no vertex normals. The per-vertex arithmetic runs
//! eight vertices at a time in `vertex_lanes` (the same bits as the scalar
//! code), in the chunks the threads share.

use super::entities::for_each_entity;
use super::vertex_lanes::{clip_and_screen, unit_normals, view_positions};
use super::{for_each_chunk, FrameContext, FrameStats, RenderCache, CHUNK};
use crate::components::{MeshRef, ShadingMode};
use hecs::World;

/// For every visible entity: clip-space positions of the marked vertices; for Gouraud
/// and Phong also their view-space normals `unit(M⁻ᵀ n)` (so a non-uniform scale keeps
/// them perpendicular to the surface), and view-space positions when the lights or the
/// camera make shading depend on position. Flat shading needs no vertex normals.
pub fn run(world: &mut World, ctx: &FrameContext) {
    let needs_position = ctx.needs_position();
    type Q<'a> = (&'a MeshRef, Option<&'a ShadingMode>, &'a mut RenderCache);
    for_each_entity::<Q, _>(world, ctx.parallel, |(mesh, mode, prep)| {
        let mode = &super::surface(mode, None).0;
        if !prep.visible || prep.reuse {
            return FrameStats::default();
        }
        let mesh = &mesh.0;
        let n = mesh.positions().len();
        resize(&mut prep.clip, n);
        resize(&mut prep.outcodes, n);
        resize(&mut prep.screen, n);
        let smooth = *mode != ShadingMode::Flat;
        if smooth {
            resize(&mut prep.normal_view, n);
        }
        if needs_position {
            resize(&mut prep.pos_view, n);
        }
        let stamp = prep.stamp;
        let (clip_from_model, view_from_model, normal_from_model) =
            (prep.clip_from_model, prep.view_from_model, prep.normal_from_model);
        let RenderCache {
            marks,
            clip,
            outcodes,
            screen,
            normal_view,
            pos_view,
            ..
        } = prep;
        let marks = marks.view();
        let (positions, normals) = (mesh.positions(), mesh.normals());
        let par = ctx.parallel;
        let (hw, hh) = ctx.half_size();
        let perspective = ctx.perspective;
        // Clip position, outcode and (inside the view) screen position in one pass, in
        // lanes (`vertex_lanes`), in the chunks of `for_each_chunk` (here by hand: the
        // three arrays split alike).
        let (m, half) = (&clip_from_model, (hw, hh));
        if par && n > CHUNK {
            use rayon::prelude::*;
            clip.par_chunks_mut(CHUNK)
                .zip(outcodes.par_chunks_mut(CHUNK))
                .zip(screen.par_chunks_mut(CHUNK))
                .enumerate()
                .for_each(|(c, ((cl, o), sc))| {
                    let at = c * CHUNK..c * CHUNK + cl.len();
                    clip_and_screen(
                        m,
                        &positions[at.clone()],
                        &marks[at],
                        stamp,
                        half,
                        perspective,
                        cl,
                        o,
                        sc,
                    );
                });
        } else {
            clip_and_screen(
                m,
                positions,
                marks,
                stamp,
                half,
                perspective,
                clip,
                outcodes,
                screen,
            );
        }
        if smooth {
            // In lanes, eight vertices at a time (`vertex_lanes`), in the chunks of
            // `for_each_chunk`.
            let m = &normal_from_model;
            for_each_chunk(par, normal_view, |at, out| {
                unit_normals(m, &normals[at.clone()], &marks[at], stamp, out);
            });
        }
        if needs_position {
            let m = &view_from_model;
            for_each_chunk(par, pos_view, |at, out| {
                view_positions(m, &positions[at.clone()], &marks[at], stamp, out);
            });
        }
        FrameStats::default()
    });
}

fn resize<T: Default + Clone>(v: &mut Vec<T>, n: usize) {
    if v.len() != n {
        v.clear();
        v.resize(n, T::default());
    }
}
