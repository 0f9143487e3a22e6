//! OBJ models with texture coordinates and MTL `map_Kd` textures (issue 15): the texture
//! is loaded relative to the library and drawn; a missing or undecodable file, or faces
//! without `vt`, are warnings naming the file and the fallback (the `Kd` colour), never
//! an error or a panic.

use phong_raster::obj::load_obj_model;
use phong_raster::prelude::*;
use std::path::PathBuf;

mod common;

/// A folder of its own under the test target dir.
fn dir(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("texture_models")
        .join(name);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A square facing +Z (two triangles, `vt` at the corners) with material `m`, whose
/// library says `map_Kd` `map`.
fn square(d: &std::path::Path, map: &str) -> PathBuf {
    std::fs::write(
        d.join("sq.obj"),
        "mtllib sq.mtl\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n\
         usemtl m\nf 1/1 2/2 3/3 4/4\n",
    )
    .unwrap();
    std::fs::write(
        d.join("sq.mtl"),
        format!("newmtl m\nKa 1 1 1\nKd 1 1 1\nKs 0 0 0\nmap_Kd {map}\n"),
    )
    .unwrap();
    d.join("sq.obj")
}

fn render(model: &phong_raster::obj::ObjModel) -> Framebuffer {
    let opts = SceneOptions {
        mode: ShadingMode::Flat,
        frame: 0.0,
        material: Material::default(),
    };
    let mut world = World::new();
    world.spawn((Camera::orthographic(1.0),));
    world.spawn((Ambient(Vec3::ONE),));
    let m = Material {
        ka: 1.0,
        kd: 0.0,
        ks: 0.0,
        ..Default::default()
    };
    model.spawn(
        &mut world,
        Transform::default(),
        opts.mode,
        None,
        m,
        &Default::default(),
    );
    let mut fb = Framebuffer::new(40, 40).unwrap();
    Renderer::new().render(&mut world, &mut fb).unwrap();
    fb
}

#[test]
fn map_kd_textures_a_model_with_texture_coordinates() {
    let d = dir("ok");
    // 2x2: red, green on the top row; blue, white below.
    image::RgbImage::from_fn(2, 2, |i, j| {
        image::Rgb(match (i, j) {
            (0, 0) => [255, 0, 0],
            (1, 0) => [0, 255, 0],
            (0, 1) => [0, 0, 255],
            _ => [255, 255, 255],
        })
    })
    .save(d.join("tex.png"))
    .unwrap();
    let mut model = load_obj_model(square(&d, "tex.png")).unwrap();
    assert!(model.warnings.is_empty(), "{:?}", model.warnings);
    // Nearest: each quarter its texel (bilinear would blend across the wrap in u).
    let t = model.parts[0].texture.as_ref().expect("the texture is loaded");
    model.parts[0].texture = Some(t.with_filter(phong_raster::texture::Filter::Nearest));
    let fb = render(&model);
    // OBJ's v = 1 is the image's top row: red at the top left, white at the bottom right.
    assert_eq!(fb.pixel(2, 2), Some(0xff0000));
    assert_eq!(fb.pixel(37, 2), Some(0x00ff00));
    assert_eq!(fb.pixel(2, 37), Some(0x0000ff));
    assert_eq!(fb.pixel(37, 37), Some(0xffffff));
}

#[test]
fn a_missing_or_undecodable_texture_is_a_warning_and_the_kd_colour() {
    for (name, content) in [
        ("missing", None),
        ("junk", Some(&b"not an image"[..])),
        ("empty", Some(&b""[..])),
    ] {
        let d = dir(name);
        if let Some(bytes) = content {
            std::fs::write(d.join("tex.png"), bytes).unwrap();
        }
        let model = load_obj_model(square(&d, "tex.png")).unwrap();
        let w: Vec<String> = model.warnings.iter().map(|w| w.to_string()).collect();
        assert_eq!(w.len(), 1, "{name}: {w:?}");
        assert!(
            w[0].contains("sq.mtl:5: map_Kd: texture")
                && w[0].contains("tex.png")
                && w[0].contains("drawn in its Kd colour"),
            "{name}: {w:?}"
        );
        assert!(model.parts[0].texture.is_none());
        // Drawn in Kd (white, unlit: ka = 1).
        assert_eq!(render(&model).pixel(20, 20), Some(0xffffff), "{name}");
    }
}

#[test]
fn the_spot_model_keeps_its_texture_coordinates() {
    let Some(dir) = common::models_dir("the_spot_model_keeps_its_texture_coordinates") else {
        return;
    };
    let model = load_obj_model(dir.join("spot.obj")).unwrap();
    let mesh = &model.parts[0].mesh.0;
    let uvs = mesh.uvs().expect("spot.obj has vt");
    assert_eq!(uvs.len(), mesh.positions().len());
    assert!(uvs.iter().all(|t| t.is_finite()));
}

/// Scene files: `texture` on a sphere draws it with texture coordinates; a missing
/// file is a warning naming it (the sphere is drawn in its colour); an unknown filter
/// is an error naming the line.
#[test]
fn scene_file_textures() {
    use phong_raster::scene::file::parse;
    let d = dir("scene");
    image::RgbImage::from_fn(4, 2, |i, _| image::Rgb([if i % 2 == 0 { 255 } else { 0 }, 0, 0]))
        .save(d.join("t.png"))
        .unwrap();
    let text = |file: &str, filter: &str| {
        format!(
            "[[entity]]\nmesh = {{ sphere = [16, 8] }}\ntexture = \"{file}\"\ntexture_filter = \"{filter}\"\n\
             [[light]]\ntowards = [0, 0, 1]\n"
        )
    };
    let scene = parse(&text("t.png", "nearest"), "s.toml", &d).unwrap();
    assert!(scene.warnings.is_empty(), "{:?}", scene.warnings);
    let e = scene.entities[0].entity;
    assert!(scene.world.get::<&phong_raster::texture::Texture>(e).is_ok());
    assert!(scene.world.get::<&MeshRef>(e).unwrap().0.uvs().is_some());

    let scene = parse(&text("gone.png", "bilinear"), "s.toml", &d).unwrap();
    let w: Vec<String> = scene.warnings.iter().map(|w| w.to_string()).collect();
    assert!(
        w.len() == 1 && w[0].starts_with("s.toml:3:") && w[0].contains("gone.png"),
        "{w:?}"
    );
    assert!(scene
        .world
        .get::<&phong_raster::texture::Texture>(scene.entities[0].entity)
        .is_err());

    let e = parse(&text("t.png", "cubic"), "s.toml", &d)
        .unwrap_err()
        .to_string();
    assert!(e.contains("s.toml:4:") && e.contains("cubic"), "{e}");
}

/// The README's picture of the textured Spot is what `assets/scenes/spot.toml` draws
/// (frame 0; at most 0.1 % of the pixels more than 2 steps off), with no warnings.
#[test]
fn the_textured_spot_matches_its_picture() {
    if common::models_dir("the_textured_spot_matches_its_picture").is_none() {
        return;
    }
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets/scenes");
    let mut scene = phong_raster::scene::file::load(root.join("spot.toml")).unwrap_or_else(|e| panic!("{e}"));
    assert!(scene.warnings.is_empty(), "{:?}", scene.warnings);
    assert_eq!(
        scene
            .world
            .query::<&phong_raster::texture::Texture>()
            .iter()
            .count(),
        2
    );
    let (w, h) = scene.size.unwrap();
    let mut fb = Framebuffer::new(w, h).unwrap();
    scene
        .renderer_builder()
        .build()
        .unwrap()
        .render(&mut scene.world, &mut fb)
        .unwrap();
    let want = image::open(root.join("spot.png")).unwrap().to_rgb8();
    assert_eq!(want.dimensions(), (w, h));
    let off = fb
        .color()
        .iter()
        .zip(want.pixels())
        .filter(|(&c, p)| {
            let got = [(c >> 16) as u8, (c >> 8) as u8, c as u8];
            got.iter().zip(p.0).any(|(a, b)| a.abs_diff(b) > 2)
        })
        .count();
    assert!(
        off as f64 <= 1e-3 * f64::from(w * h),
        "{off} pixels differ from assets/scenes/spot.png"
    );
}
