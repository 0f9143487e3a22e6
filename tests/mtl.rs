//! OBJ models with their own MTL materials: one mesh per material used, the faces in the
//! right colours, warnings for missing libraries and unknown materials, errors naming
//! `file:line` for malformed library lines, and the command line's material options
//! over every material.

use phong_raster::obj::{load_obj, load_obj_model, ObjError, ObjModel};
use phong_raster::prelude::*;
use phong_raster::scene::MaterialOverride;
use std::path::{Path, PathBuf};
use std::process::Command;

fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/mtl")
        .join(name)
}

/// The warnings of `m` other than the one about a colour texture (`map_Kd`) on faces
/// without texture coordinates, which the test libraries all have.
fn other_warnings(m: &ObjModel) -> Vec<String> {
    m.warnings
        .iter()
        .map(|w| w.to_string())
        .filter(|w| !w.contains("map_Kd"))
        .collect()
}

fn model(name: &str) -> ObjModel {
    load_obj_model(data(name)).unwrap_or_else(|e| panic!("{e}"))
}

/// The cube seen from `(3, 2.5, 4)` under a white light from the same side: the front
/// (+z), top (+y) and right (+x) faces show.
fn render_cube(model: &ObjModel, overrides: &MaterialOverride) -> Framebuffer {
    let mut world = World::new();
    world.spawn((Camera::perspective(40f32.to_radians()).look_at(DVec3::new(3.0, 2.5, 4.0), DVec3::ZERO),));
    world.spawn((Light::directional(Vec3::new(3.0, 2.5, 4.0)),));
    model.spawn(
        &mut world,
        Transform::default(),
        ShadingMode::Flat,
        None,
        Material::default(),
        overrides,
    );
    let mut fb = Framebuffer::new(200, 200).unwrap();
    Renderer::new().render(&mut world, &mut fb).unwrap();
    fb
}

/// Where the three faces are on the 200x200 image of [`render_cube`].
const FRONT: (u32, u32) = (85, 135);
const TOP: (u32, u32) = (100, 62);
const RIGHT: (u32, u32) = (140, 110);

fn at(fb: &Framebuffer, p: (u32, u32)) -> [u8; 3] {
    fb.rgb(p.0, p.1).unwrap()
}

fn dominant(c: [u8; 3]) -> usize {
    (0..3).max_by_key(|&i| c[i]).unwrap()
}

#[test]
fn one_part_per_material_used_in_order_of_first_use() {
    let m = model("cube.obj");
    // Its library has a colour texture, but the faces have no vt: the one warning,
    // naming it and the fallback.
    assert_eq!(other_warnings(&m), Vec::<String>::new());
    let textures: Vec<String> = m
        .warnings
        .iter()
        .map(|w| w.to_string())
        .filter(|w| w.contains("map_Kd"))
        .collect();
    assert_eq!(textures.len(), 1, "{textures:?}");
    assert!(
        textures[0].contains("cube.mtl:21: map_Kd blue.png: the faces of material \"blue\" have no texture coordinates (vt); they are drawn in its Kd colour"),
        "{textures:?}"
    );
    let names: Vec<Option<&str>> = m.parts.iter().map(|p| p.name.as_deref()).collect();
    assert_eq!(
        names,
        [Some("red"), Some("green"), Some("blue")],
        "\"unused\" is not kept"
    );
    for p in &m.parts {
        assert_eq!(p.mesh.0.triangles().len(), 4, "two quads each");
    }
    assert_eq!(m.triangles(), 12);
    // Kd and Ks exactly, Ka's brightest channel, Ns; illum 1 takes the highlight off.
    let red = m.parts[0].material.unwrap();
    assert!(
        (red.color * red.kd - Vec3::new(0.8, 0.1, 0.1))
            .abs()
            .max_element()
            < 1e-6
    );
    assert!((red.specular * red.ks - Vec3::splat(0.5)).abs().max_element() < 1e-6);
    assert_eq!((red.ka, red.shininess), (0.2, 32.0));
    let green = m.parts[1].material.unwrap();
    assert_eq!(green.ks, 0.0);
    let blue = m.parts[2].material.unwrap();
    assert_eq!((blue.ks, blue.shininess), (0.3, 8.0));
}

#[test]
fn parts_keep_the_normals_of_the_whole_mesh() {
    // Computed normals are welded across the material boundaries exactly as without
    // materials: every triangle of the parts is a triangle of the one mesh.
    let whole = load_obj(data("cube.obj")).unwrap();
    let corners = |m: &Mesh| -> Vec<[[u32; 6]; 3]> {
        m.triangles()
            .iter()
            .map(|t| {
                t.map(|v| {
                    let (p, n) = (m.positions()[v as usize], m.normals()[v as usize]);
                    [p.x, p.y, p.z, n.x, n.y, n.z].map(f32::to_bits)
                })
            })
            .collect()
    };
    let mut want = corners(&whole);
    let mut got: Vec<_> = model("cube.obj")
        .parts
        .iter()
        .flat_map(|p| corners(&p.mesh.0))
        .collect();
    want.sort();
    got.sort();
    assert_eq!(got, want);
}

#[test]
fn each_face_is_drawn_in_its_material() {
    let fb = render_cube(&model("cube.obj"), &MaterialOverride::default());
    assert_eq!(dominant(at(&fb, FRONT)), 0, "front is red: {:?}", at(&fb, FRONT));
    assert_eq!(dominant(at(&fb, TOP)), 1, "top is green: {:?}", at(&fb, TOP));
    assert_eq!(dominant(at(&fb, RIGHT)), 2, "right is blue: {:?}", at(&fb, RIGHT));
}

#[test]
fn material_options_override_every_material() {
    let orange = MaterialOverride {
        color: Some(Vec3::new(1.0, 0.5, 0.0)),
        ..Default::default()
    };
    let fb = render_cube(&model("cube.obj"), &orange);
    for p in [FRONT, TOP, RIGHT] {
        let [r, g, b] = at(&fb, p);
        assert!(r > g && g > b && b < 30, "{p:?}: {:?}", [r, g, b]);
    }
    // Field by field: the colours stay, the highlights go.
    let m = model("cube.obj");
    let dull = m.materials(
        Material::default(),
        &MaterialOverride {
            ks: Some(0.0),
            ..Default::default()
        },
    );
    for (got, part) in dull.iter().zip(&m.parts) {
        let own = part.material.unwrap();
        assert_eq!((got.ks, got.color, got.kd), (0.0, own.color, own.kd));
    }
}

#[test]
fn a_missing_library_is_a_warning_naming_it_and_the_default_material() {
    let m = model("missing_mtl.obj");
    assert_eq!(m.warnings.len(), 1, "{:?}", m.warnings);
    let w = m.warnings[0].to_string();
    assert!(
        w.contains("missing_mtl.obj:3: cannot read the material library"),
        "{w}"
    );
    assert!(w.contains("no-such-library.mtl"), "{w}");
    assert!(w.contains("default material"), "{w}");
    assert_eq!(m.parts.len(), 1);
    assert_eq!(m.parts[0].material, None);
    // Drawn in the default (cyan) material: green and blue alike, no red.
    let fb = render_cube(&m, &MaterialOverride::default());
    for p in [FRONT, TOP, RIGHT] {
        let [r, g, b] = at(&fb, p);
        assert!(g == b && g > 0 && r < g, "{p:?}: {:?}", [r, g, b]);
    }
}

#[test]
fn a_malformed_library_line_is_an_error_naming_file_and_line() {
    let e = load_obj_model(data("bad_mtl.obj")).unwrap_err();
    assert!(matches!(e, ObjError::Parse { line: 5, .. }), "{e:?}");
    let msg = e.to_string();
    assert!(
        msg.contains("bad.mtl:5: cannot read \"oops\" as a number in Kd"),
        "{msg}"
    );
    // The mesh alone (without materials) still loads.
    assert!(load_obj(data("bad_mtl.obj")).is_ok());
}

#[test]
fn an_unknown_material_is_a_warning_and_the_default_material() {
    let m = model("unknown_material.obj");
    let others = other_warnings(&m);
    assert_eq!(others.len(), 1, "{others:?}");
    let w = &others[0];
    assert!(
        w.contains("unknown_material.obj:20: usemtl \"purple\": no material library defines it"),
        "{w}"
    );
    let names: Vec<Option<&str>> = m.parts.iter().map(|p| p.name.as_deref()).collect();
    assert_eq!(names, [Some("red"), Some("green"), None]);
    assert_eq!(m.parts[2].material, None);
}

#[test]
fn libraries_are_read_only_when_used_and_may_have_spaces_or_be_several() {
    let m = model("no_usemtl.obj");
    assert!(m.warnings.is_empty(), "the library is not read: {:?}", m.warnings);
    assert_eq!(m.parts.len(), 1);
    let spaced = load_obj_model(data("with space/cube.obj")).unwrap();
    assert_eq!(other_warnings(&spaced), Vec::<String>::new());
    assert_eq!(spaced.parts.len(), 3);
    let two = model("two_libraries.obj");
    assert!(two.warnings.is_empty(), "{:?}", two.warnings);
    let names: Vec<Option<&str>> = two.parts.iter().map(|p| p.name.as_deref()).collect();
    assert_eq!(names, [Some("red"), Some("green"), Some("blue_b")]);
    assert!(two.parts.iter().all(|p| p.material.is_some()));
}

#[test]
fn a_model_is_a_group_of_entities_that_move_together() {
    let m = model("cube.obj").normalized();
    assert!((m.bounds().radius - 1.0).abs() < 1e-6);
    let mut world = World::new();
    let t = Transform {
        translation: DVec3::new(1.0, 2.0, 3.0),
        ..Default::default()
    };
    let spin = Spin {
        axis: Vec3::Y,
        rate: 1.0,
    };
    let group = m.spawn(
        &mut world,
        t,
        ShadingMode::Phong,
        Some(spin),
        Material::default(),
        &Default::default(),
    );
    assert_eq!(group.len(), 3);
    Spin::advance(&mut world, 0.5);
    let rotations: Vec<Quat> = group
        .iter()
        .map(|&e| world.get::<&Transform>(e).unwrap().rotation)
        .collect();
    assert!(rotations.iter().all(|&r| r == rotations[0]) && rotations[0] != Quat::IDENTITY);
    // Every part framed by the whole model: the parts together fill the unit sphere.
    let far = m
        .parts
        .iter()
        .flat_map(|p| p.mesh.0.positions().iter().map(|v| v.length()))
        .fold(0.0f32, f32::max);
    assert!((far - 1.0).abs() < 1e-5, "{far}");
}

fn binary(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_phong-raster"))
        .args(args)
        .output()
        .unwrap()
}

fn out(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("mtl");
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn hues(path: &Path) -> [u64; 3] {
    let img = image::open(path).unwrap().to_rgb8();
    let mut count = [0u64; 3];
    for p in img.pixels() {
        let c = p.0;
        if c != [0, 0, 0] {
            count[dominant(c)] += 1;
        }
    }
    count
}

#[test]
fn the_command_line_draws_a_model_in_its_materials_and_overrides_them() {
    let cube = data("cube.obj");
    let own = out("cube-own.png");
    let o = binary(&[
        "render",
        "--obj",
        cube.to_str().unwrap(),
        "--mode",
        "flat",
        "--frame",
        "10",
        "--out",
        own.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let [r, g, b] = hues(&own);
    assert!(r > 1000 && g > 1000 && b > 1000, "{:?}", [r, g, b]);
    let grey = out("cube-grey.png");
    let o = binary(&[
        "render",
        "--obj",
        cube.to_str().unwrap(),
        "--mode",
        "flat",
        "--frame",
        "10",
        "--color",
        "0,0,1",
        "--out",
        grey.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let [r, g, b] = hues(&grey);
    assert!(r == 0 && g == 0 && b > 3000, "{:?}", [r, g, b]);
    // A missing library: a warning on stderr naming it, and exit 0.
    let o = binary(&[
        "render",
        "--obj",
        data("missing_mtl.obj").to_str().unwrap(),
        "--out",
        out("m.png").to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        o.status.success() && stderr.contains("warning: ") && stderr.contains("no-such-library.mtl"),
        "{stderr}"
    );
    // A malformed library: an error naming it and the line, exit 1.
    let o = binary(&[
        "render",
        "--obj",
        data("bad_mtl.obj").to_str().unwrap(),
        "--out",
        out("b.png").to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("bad.mtl:5:"), "{stderr}");
}

#[cfg(feature = "scene-file")]
#[test]
fn a_scene_file_model_in_its_materials_with_fields_overridden() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/scenes");
    let text = "[[light]]\ntowards = [1, 1, 1]\n[[entity]]\nmesh = { obj = \"models/cube.obj\" }\nmaterial = { ks = 0 }\n\
                [[entity]]\nmesh = { obj = \"models/cube.obj\", mtl = false }\ntranslation = [3, 0, 0]\n";
    let scene = phong_raster::scene::file::parse(text, "cube.toml", &dir).unwrap();
    let materials: Vec<Material> = scene
        .entities
        .iter()
        .map(|e| *scene.world.get::<&Material>(e.entity).unwrap())
        .collect();
    assert_eq!(materials.len(), 3 + 1, "three parts with materials, one without");
    assert!(materials[..3].iter().all(|m| m.ks == 0.0));
    assert_eq!(
        dominant(materials[0].color.to_array().map(|c| (c * 255.0) as u8)),
        0
    );
    assert_eq!(materials[3], Material::default());
}
