//! `--max-error` and `--max-silhouette`: the error budget of `render`, `bench` and the
//! window ([`phong_raster::budget`]), put into the scene's world by
//! [`phong_raster::lod::apply_budget`], with `--mode` and `--slices/--stacks`, when
//! given, kept fixed (an explicit mode or tessellation wins).

use crate::cli::SceneArgs;
use clap::Args;
use phong_raster::budget::Budget;
use phong_raster::lod::{self, Detail, Levels};
use phong_raster::scene::file::Scene;

/// The error budget options.
#[derive(Debug, Clone, Copy, Default, Args)]
pub struct BudgetArgs {
    /// An error budget: the interior colour RMSE in 8-bit steps (against the exact
    /// answer) that each sphere may reach. The renderer then picks, per sphere and per
    /// frame, the cheapest shading mode and tessellation predicted to stay within it
    /// (--mode, --slices/--stacks given stay fixed).
    #[arg(long, value_name = "STEPS", allow_negative_numbers = true)]
    pub max_error: Option<f32>,
    /// With --max-error: the silhouette's deviation in pixels each sphere may reach
    /// (default 0.5).
    #[arg(
        long,
        value_name = "PIXELS",
        allow_negative_numbers = true,
        requires = "max_error"
    )]
    pub max_silhouette: Option<f32>,
}

impl BudgetArgs {
    /// The budget asked for, if any; a clear error for a number ≤ 0, NaN or ∞.
    pub fn budget(&self) -> Result<Option<Budget>, String> {
        let Some(e) = self.max_error else {
            return Ok(None);
        };
        let p = self.max_silhouette.unwrap_or(Budget::DEFAULT_SILHOUETTE);
        Budget::new(e, p).map(Some).map_err(|err| match err {
            phong_raster::budget::BudgetError::MaxError(_) => format!("--max-error: {err}"),
            phong_raster::budget::BudgetError::MaxSilhouette(_) => format!("--max-silhouette: {err}"),
        })
    }
}

/// Puts the budget of `args` (`--max-error`, else the `--quality` preset's) into
/// `scene`'s world; `--mode` and `--slices/--stacks`, when given, stay fixed.
pub fn apply(args: &SceneArgs, scene: &mut Scene) -> Result<(), String> {
    let budget = match (args.budget.budget()?, args.quality) {
        (Some(b), _) => Some(b),
        (None, Some(q)) => {
            Some(Budget::new(q.budget(), Budget::DEFAULT_SILHOUETTE).map_err(|e| e.to_string())?)
        }
        (None, None) => None,
    };
    if let Some(budget) = budget {
        lod::apply_budget(&mut scene.world, budget);
    }
    // The pins, also under a scene file's own `[budget]`.
    let (mode, slices, stacks) = (args.mode, args.slices, args.stacks);
    let fixed_mode = args.given.mode;
    let fixed_tessellation = args.given.tessellation;
    if !(fixed_mode || fixed_tessellation) {
        return Ok(());
    }
    for d in scene.world.query_mut::<&mut Detail>() {
        let mut next = if fixed_tessellation {
            Detail::new(Levels::uv_sphere(slices, stacks))
        } else {
            Detail::new(d.levels().clone())
        };
        match (fixed_mode, d.fixed_mode()) {
            (true, _) => next = next.with_mode(mode),
            (false, Some(m)) => next = next.with_mode(m),
            (false, None) => {}
        }
        *d = next;
    }
    Ok(())
}

/// The levels chosen in the last frame, for messages: `gouraud 24x12` or
/// `3 levels: phong 16x8 … gouraud 96x48` (with how many entities draw each); a model's
/// level (a simplified mesh, not a tessellation) by its triangles: `phong 8 680 triangles`.
pub fn chosen(world: &hecs::World) -> String {
    // (mode, slices, stacks, triangles of a model's level or 0) and how many draw it.
    let mut seen: Vec<((phong_raster::ShadingMode, u32, u32, u64), usize)> = Vec::new();
    for d in world.query::<&Detail>().iter() {
        if let (Some((m, s, t)), Some(c)) = (d.chosen(), d.choice()) {
            let model = d.levels().meshes().is_some();
            let triangles = if model {
                d.levels().levels()[c.level].triangles
            } else {
                0
            };
            let key = (m, s, t, triangles);
            match seen.iter_mut().find(|(k, _)| *k == key) {
                Some((_, n)) => *n += 1,
                None => seen.push((key, 1)),
            }
        }
    }
    seen.sort_by_key(|((m, s, t, tri), _)| (*s, *t, *tri, *m as u8));
    let parts: Vec<String> = seen
        .iter()
        .map(|((m, s, t, tri), n)| {
            let level = if *tri > 0 {
                format!("{m} {} triangles", thousands(*tri))
            } else {
                format!("{m} {s}x{t}")
            };
            if *n > 1 {
                format!("{level} ×{n}")
            } else {
                level
            }
        })
        .collect();
    if parts.is_empty() {
        "no level chosen".into()
    } else {
        parts.join(", ")
    }
}

/// `n` with a thin space between thousands: `69 451`.
fn thousands(n: u64) -> String {
    let digits = n.to_string();
    let mut out = String::new();
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i).is_multiple_of(3) {
            out.push(' ');
        }
        out.push(c);
    }
    out
}

/// `what`, with the budget and the levels chosen appended when the world has a budget;
/// warns on stderr when no level met it for some entity.
pub fn describe(args: &SceneArgs, scene: &Scene, stats: &phong_raster::FrameStats, what: String) -> String {
    let Some(budget) = lod::world_budget(&scene.world) else {
        return what;
    };
    warn_unmet(stats);
    match &args.scene_file {
        Some(_) => format!("{what}; {budget}: {}", chosen(&scene.world)),
        None => format!("{budget}: {}", chosen(&scene.world)),
    }
}

/// The warning when the budget could not be met, printed at most once per process.
pub fn warn_unmet(stats: &phong_raster::FrameStats) {
    use std::sync::atomic::{AtomicBool, Ordering};
    static WARNED: AtomicBool = AtomicBool::new(false);
    if stats.budget_unmet > 0 && !WARNED.swap(true, Ordering::Relaxed) {
        eprintln!(
            "warning: no level meets the error budget for {} entit{}: drawn at the finest level (the error will be above the budget)",
            stats.budget_unmet,
            if stats.budget_unmet == 1 { "y" } else { "ies" }
        );
    }
}

/// The colour budgets the window's keys step through, finest last.
pub const STEPS: [f32; 6] = [10.0, 3.0, 1.0, 0.5, 0.3, 0.1];

/// The window's B key: a budget on (the `--max-error` given, else 1 step; every sphere
/// then chosen by it) or off (the spheres keep the level last chosen).
pub fn toggle(world: &mut hecs::World, args: &BudgetArgs) -> String {
    match lod::world_budget(world) {
        Some(_) => {
            lod::remove_budget(world);
            "budget off: the levels stay as last chosen".into()
        }
        None => {
            let budget = args
                .budget()
                .ok()
                .flatten()
                .unwrap_or_else(|| Budget::new(1.0, Budget::DEFAULT_SILHOUETTE).expect("a valid budget"));
            lod::apply_budget(world, budget);
            format!("budget on: {budget}")
        }
    }
}

/// The window's + / - keys with a budget on: the next finer (smaller) or coarser
/// budget of [`STEPS`]; `None` without a budget.
pub fn step(world: &mut hecs::World, finer: bool) -> Option<String> {
    let b = lod::world_budget(world)?;
    let e = b.max_error();
    let next = if finer {
        STEPS.iter().copied().find(|&s| s < e * 0.999)
    } else {
        STEPS.iter().rev().copied().find(|&s| s > e * 1.001)
    };
    let Some(next) = next else {
        return Some(format!(
            "{b}: the {} budget of the keys",
            if finer { "finest" } else { "coarsest" }
        ));
    };
    let budget = Budget::new(next, b.max_silhouette()).expect("a valid budget");
    lod::apply_budget(world, budget);
    Some(format!("budget {budget}"))
}

/// The window's mode keys with a budget on: every entity's mode fixed to `mode` (an
/// explicit mode wins), the budget choosing only the levels.
pub fn fix_mode(world: &mut hecs::World, mode: phong_raster::ShadingMode) {
    for d in world.query_mut::<&mut Detail>() {
        *d = Detail::new(d.levels().clone()).with_mode(mode);
    }
}

/// The title's part for the budget: ` | max error 1 steps, silhouette 0.5 px: gouraud
/// 48x24`, empty without a budget.
pub fn title(world: &hecs::World) -> String {
    match lod::world_budget(world) {
        Some(b) => format!(" | {b}: {}", chosen(world)),
        None => String::new(),
    }
}

/// The budgets of `trade`'s budget curve.
pub const TRADE_BUDGETS: [f32; 5] = [0.1, 0.3, 1.0, 3.0, 10.0];

/// One point of `trade`'s budget curve: the seed scene with `--max-error e` at `size`,
/// measured as [`crate::trade::measure`] measures the fixed settings (frame 0 against
/// the exact image, then the median time over `frames` frames, the spin advancing).
pub fn measure_trade(
    e: f32,
    size: crate::cli::Size,
    area: &phong_raster::reference::AreaImage,
    renderer: &mut phong_raster::Renderer,
    warmup: u32,
    frames: u32,
) -> Result<crate::trade::TradeRow, String> {
    let budget = Budget::new(e, Budget::DEFAULT_SILHOUETTE).map_err(|e| e.to_string())?;
    let (mut world, sphere) = phong_raster::scene::seed(128, 64, &phong_raster::SceneOptions::default())
        .map_err(|e| e.to_string())?;
    lod::apply_budget(&mut world, budget);
    crate::trade::measure_world(
        &mut world,
        size,
        area,
        renderer,
        warmup,
        frames,
        || (),
        Some(e),
        |world| {
            world
                .get::<&Detail>(sphere)
                .ok()
                .and_then(|d| d.chosen())
                .map(|(mode, slices, stacks)| (mode, crate::trade::Tessellation { slices, stacks }))
                .ok_or_else(|| "the budget chose nothing for the seed's sphere".to_string())
        },
    )
}

/// `name`, with the budget and the levels chosen in the last frame when the world has a
/// budget (for `bench`'s model field): `sphere 128x64 (max error 1 steps, silhouette
/// 0.5 px: phong 32x16)`.
pub fn with_levels(name: String, world: &hecs::World) -> String {
    match lod::world_budget(world) {
        Some(b) => format!("{name} ({b}: {})", chosen(world)),
        None => name,
    }
}
