//! `trade --texture-filters`: texture filtering as a trade (issue 15, point 3). The
//! seed sphere (128x64) textured, white, in Gouraud and Phong mode, with each filter
//! (nearest, bilinear, trilinear) and two textures: a smooth 256x128 one, magnified
//! (about three texels a pixel's width at the centre of a 640x480 frame go the other
//! way: a texel covers about three pixels), and a fine 2048x1024 checkerboard of 128x64
//! cells, minified (several texels a pixel), where the filter matters. For each: the
//! median frame time, the RMSE at pixel centres against the exact answer (the analytic
//! sphere, the same UV formula, the bilinear lookup of level 0: `reference::ExactScene`)
//! away from the outline, and the RMSE over every pixel against the exact answer
//! averaged over each pixel's area (8x8 samples: the texture as a camera would see it,
//! which is what a minifying filter tries to approach). `--texture FILE` studies that
//! texture instead. Prints the table and writes `trade_texture.csv`.

use crate::bench::{progress, tick, time_frames};
use crate::trade::TradeArgs;
use phong_raster::components::{MeshRef, ShadingMode};
use phong_raster::framebuffer::Framebuffer;
use phong_raster::mesh::Mesh;
use phong_raster::optics::Material;
use phong_raster::reference::{compare_area, compare_interior, ExactScene};
use phong_raster::render::Renderer;
use phong_raster::scene::{self, SceneOptions};
use phong_raster::texture::{self, Filter, Texture, TextureImage};
use std::fmt::Write as _;

/// One measured configuration.
struct Row {
    texture: String,
    filter: Filter,
    mode: ShadingMode,
    ms: f64,
    rmse: f64,
    rmse_area: f64,
}

/// The seed world with the sphere textured.
fn world(mode: ShadingMode, texture: Texture) -> Result<hecs::World, String> {
    let opts = SceneOptions {
        mode,
        frame: 0.0,
        material: Material {
            color: glam::Vec3::ONE,
            ..Default::default()
        },
    };
    let (mut world, e) = scene::seed(3, 2, &opts).map_err(|e| e.to_string())?;
    let mesh = MeshRef::new(Mesh::uv_sphere_textured(128, 64).map_err(|e| e.to_string())?);
    world.insert(e, (mesh, texture)).map_err(|e| e.to_string())?;
    Ok(world)
}

/// Runs the study.
pub fn run(args: &TradeArgs) -> Result<(), String> {
    let textures: Vec<(String, TextureImage)> = match &args.texture {
        Some(path) => {
            let image = TextureImage::load(path).map_err(|e| e.to_string())?;
            let [w, h] = image.size();
            vec![(format!("{} {w}x{h}", path.display()), image)]
        }
        None => vec![
            (
                "smooth 256x128".to_owned(),
                texture::smooth(256, 128).map_err(|e| e.to_string())?,
            ),
            (
                "checker 2048x1024".to_owned(),
                texture::checkerboard(2048, 1024, [128, 64], [1.0; 3], [0.1; 3])
                    .map_err(|e| e.to_string())?,
            ),
        ],
    };
    let modes = [ShadingMode::Gouraud, ShadingMode::Phong];
    let per = u64::from(args.warmup) + u64::from(args.frames);
    let bar = progress(per * (textures.len() * Filter::ALL.len() * modes.len()) as u64);
    let mut renderer = Renderer::builder()
        .threads(usize::from(args.threads))
        .join_calling_thread(true)
        .build()
        .map_err(|e| e.to_string())?;
    let (w, h) = (args.size.width, args.size.height);
    let mut rows = Vec::new();
    for (name, image) in &textures {
        // The exact answers do not depend on the filter or the mode.
        let exact_world = world(ShadingMode::Phong, Texture::new(image.clone(), Filter::Bilinear))?;
        let exact = ExactScene::from_world(&exact_world, w, h).map_err(|e| e.to_string())?;
        let area = exact.area_image(8);
        for filter in Filter::ALL {
            for mode in modes {
                if let Some(bar) = &bar {
                    bar.set_message(format!("{name} {filter} {mode}"));
                }
                let mut world = world(mode, Texture::new(image.clone(), filter))?;
                let mut fb = Framebuffer::new(w, h).map_err(|e| e.to_string())?;
                renderer.render(&mut world, &mut fb).map_err(|e| e.to_string())?;
                let acc = compare_interior(&exact, fb.color(), 2.0);
                let all = compare_area(&area, fb.color());
                let (times, _) = time_frames(
                    &mut world,
                    &mut fb,
                    &mut renderer,
                    args.warmup,
                    args.frames,
                    tick(&bar),
                )?;
                rows.push(Row {
                    texture: name.to_string(),
                    filter,
                    mode,
                    ms: times.median,
                    rmse: acc.rmse,
                    rmse_area: all.rmse,
                });
            }
        }
    }
    if let Some(bar) = bar {
        bar.finish_and_clear();
    }
    let mut csv = String::from("texture,filter,mode,width,height,ms,rmse,rmse_area\n");
    let mut table = format!(
        "{:<18} {:<9} {:<8} {:>8} {:>8} {:>10}\n",
        "texture", "filter", "mode", "ms", "rmse", "rmse area"
    );
    for r in &rows {
        let _ = writeln!(
            csv,
            "{},{},{},{w},{h},{:.4},{:.4},{:.4}",
            r.texture, r.filter, r.mode, r.ms, r.rmse, r.rmse_area
        );
        let _ = writeln!(
            table,
            "{:<18} {:<9} {:<8} {:>8.3} {:>8.3} {:>10.3}",
            r.texture,
            r.filter.name(),
            r.mode.name(),
            r.ms,
            r.rmse,
            r.rmse_area
        );
    }
    std::fs::create_dir_all(&args.out_dir)
        .map_err(|e| format!("cannot create {}: {e}", args.out_dir.display()))?;
    let path = args.out_dir.join("trade_texture.csv");
    std::fs::write(&path, csv).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    println!(
        "textured seed sphere 128x64, {w}x{h}, {} thread(s), median of {} frames after {} warm-up; rmse: pixel \
         centres away from the outline against the exact answer; rmse area: every pixel against the exact \
         answer averaged over the pixel (8-bit steps)",
        args.threads, args.frames, args.warmup
    );
    print!("{table}");
    println!("wrote {}", path.display());
    Ok(())
}
