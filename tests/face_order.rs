//! Meshes in spatial order (`Mesh::spatially_ordered`, issue 16): the same surface,
//! drawn the same. The covered pixels are the same whatever the order of the faces (a
//! pixel is covered when any face covers it); the colours are the same except where two
//! faces tie in depth at a pixel, where the one drawn first stays.

use glam::Vec2;
use phong_raster::prelude::*;
use phong_raster::scene;

mod common;

/// One frame of `mesh` in the seed scene's view at frame `frame` (rotated), `w × h`,
/// with `perspective` a 45° camera instead of the orthographic one.
fn draw(mesh: Mesh, mode: ShadingMode, frame: f64, perspective: bool, w: u32, h: u32) -> Framebuffer {
    let opts = SceneOptions {
        mode,
        frame,
        ..Default::default()
    };
    let (mut world, _) = scene::model(mesh.normalized(), &opts);
    if perspective {
        common::perspective(&mut world);
    }
    common::render(&mut world, w, h).0
}

/// The bunny and the teapot, in every mode, orthographic and in perspective, at two
/// frames: the same image bit for bit from the file's order and the spatial one (no
/// depth ties on these); the cow: the same covered pixels.
#[test]
fn spatial_order_draws_the_same_picture() {
    let Some(dir) = common::models_dir("spatial_order_draws_the_same_picture") else {
        return;
    };
    for (name, exact) in [
        ("stanford-bunny.obj", true),
        ("teapot.obj", true),
        ("cow.obj", false),
    ] {
        let mesh = Mesh::from_obj_file(dir.join(name)).unwrap();
        let sorted = mesh.spatially_ordered();
        assert_ne!(
            mesh.triangles(),
            sorted.triangles(),
            "{name}: already in spatial order?"
        );
        for mode in [ShadingMode::Flat, ShadingMode::Gouraud, ShadingMode::Phong] {
            for (frame, perspective) in [(0.0, false), (37.0, true)] {
                let a = draw(mesh.clone(), mode, frame, perspective, 480, 360);
                let b = draw(sorted.clone(), mode, frame, perspective, 480, 360);
                let what = format!("{name} {mode:?} frame {frame} perspective {perspective}");
                let tag = format!("{name}-{mode:?}-{frame}");
                let covered = |fb: &Framebuffer| fb.color().iter().map(|&c| c != 0).collect::<Vec<_>>();
                assert_eq!(covered(&a), covered(&b), "{what}: covered pixels differ");
                if exact {
                    common::assert_identical(&a, &b, ("face_order", &tag), &what);
                }
            }
        }
    }
}

/// The spatial order is a permutation of the faces (each face the same three
/// positions in the same turn), keeps every vertex (those no face uses too), the
/// normals, the texture coordinates, the bounds, and the face normals of each face.
#[test]
fn spatial_order_keeps_the_surface() {
    let sphere = Mesh::uv_sphere_textured(20, 10).unwrap();
    // Scrambled faces, and a vertex no face uses.
    let mut tris = sphere.triangles().to_vec();
    let n = tris.len();
    for i in 0..n {
        tris.swap(i, i * 7 % n);
    }
    let mut positions = sphere.positions().to_vec();
    positions.push(Vec3::new(0.0, 3.0, 0.0));
    let mut normals = sphere.normals().to_vec();
    normals.push(Vec3::Y);
    let mut uvs = sphere.uvs().unwrap().to_vec();
    uvs.push(Vec2::new(0.25, 0.75));
    let mesh = Mesh::new(positions, normals, tris)
        .unwrap()
        .with_uvs(uvs)
        .unwrap();
    let sorted = mesh.spatially_ordered();
    assert_eq!(sorted.positions().len(), mesh.positions().len());
    assert_eq!(sorted.bounds(), mesh.bounds());
    assert_eq!(sorted.normals_given(), mesh.normals_given());
    assert_ne!(sorted.id(), mesh.id());
    // What the mesh carries over (the bounds, the convexity, the face normals) is what
    // building it afresh from its arrays gives: a convex mesh and one that is not (the
    // far unused vertex lies in front of every face's plane).
    for (m, convex) in [(sphere.spatially_ordered(), true), (sorted.clone(), false)] {
        let built = Mesh::new(
            m.positions().to_vec(),
            m.normals().to_vec(),
            m.triangles().to_vec(),
        )
        .unwrap();
        assert_eq!(m.bounds(), built.bounds());
        assert_eq!((m.is_convex(), built.is_convex()), (convex, convex));
        assert_eq!(m.face_normals(), built.face_normals());
    }
    // Each vertex as its bits: position, normal, texture coordinate.
    let vertex = |m: &Mesh, v: u32| {
        let v = v as usize;
        let (p, nn, t) = (m.positions()[v], m.normals()[v], m.uvs().unwrap()[v]);
        [p.x, p.y, p.z, nn.x, nn.y, nn.z, t.x, t.y].map(f32::to_bits)
    };
    let faces = |m: &Mesh| {
        let mut f: Vec<_> = m
            .triangles()
            .iter()
            .zip(m.face_normals())
            .map(|(t, fnormal)| (t.map(|v| vertex(m, v)), fnormal.to_array().map(f32::to_bits)))
            .collect();
        f.sort();
        f
    };
    assert_eq!(faces(&sorted), faces(&mesh));
    let all = |m: &Mesh| {
        let mut v: Vec<_> = (0..m.positions().len() as u32).map(|v| vertex(m, v)).collect();
        v.sort();
        v
    };
    assert_eq!(all(&sorted), all(&mesh));
    // In spatial order, consecutive faces are close: the mean distance between the
    // centroids of neighbours in the list is well below the scrambled list's.
    let spread = |m: &Mesh| {
        let c: Vec<Vec3> = m
            .triangles()
            .iter()
            .map(|t| t.iter().map(|&v| m.positions()[v as usize]).sum::<Vec3>() / 3.0)
            .collect();
        c.windows(2).map(|w| w[0].distance(w[1])).sum::<f32>() / (c.len() - 1) as f32
    };
    assert!(
        spread(&sorted) * 4.0 < spread(&mesh),
        "{} {}",
        spread(&sorted),
        spread(&mesh)
    );
}
