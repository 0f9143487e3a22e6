//! The window: the seed scene's sphere (or an `--obj` model, or a `--scene-file`)
//! turning in a minifb window, with live controls for the shading mode, the
//! tessellation, the light and the camera: a model viewer.
//!
//! `phong-raster` with no subcommand opens it. The sphere turns by real elapsed time
//! (the [`Spin`](phong_raster::components::Spin) rate × dt, π rad/s: one turn in two seconds),
//! so its speed does not depend on the frame rate. The framebuffer follows the window
//! when it is resized.
//!
//! For scripts and tests, `--frames N --screenshot out.png` shows `N` frames, saves the
//! last one and exits. In that mode the animation is deterministic: shown frame `k`
//! (counting from 0) is frame `k` of the scene's animation, so the saved image equals
//! `phong-raster render --frame N-1` of the same size and options, pixel for pixel.
//!
//! | key | does |
//! | --- | --- |
//! | F / G / P | flat / Gouraud / Phong shading, for every entity |
//! | + / − (or Up / Down) | finer / coarser spheres (twice / half the slices and stacks) |
//! | L or Right / Left | orbit the directional lights by +15° / −15° about the vertical axis |
//! | mouse drag (left button) | orbit the camera about the scene's centre |
//! | mouse wheel, or PageUp / PageDown | zoom in / out |
//! | O | toggle perspective and orthographic |
//! | R | reset the view (the scene's own camera) |
//! | Space | pause / resume the rotation |
//! | S | save the current frame as `phong-raster-NNNN.png` in the current directory |
//! | H | print the controls |
//! | Esc / Q | quit |
//!
//! Presenting the frame (`update_with_buffer`) is kept apart from
//! [`Renderer::render`](phong_raster::render::Renderer::render), so the render time in the title
//! measures the renderer alone; the frame time and fps include presenting and the
//! frame-rate cap.
//!
//! Without the cargo feature `window` (on by default) this module still builds, and
//! [`run`] returns an error that says so.

use crate::cli::SceneArgs;
use clap::Args;
use std::path::PathBuf;

/// The controls, as printed on H and when the window opens.
pub const HELP: &str = "\
controls:
  F / G / P        flat / Gouraud / Phong shading (every entity)
  + / - , Up/Down  finer / coarser spheres (slices and stacks x2 / /2), or with a
                   budget on, a smaller / larger budget (10, 3, 1, 0.5, 0.3, 0.1 steps)
  B                error budget on / off (--max-error, else 1 step): every sphere's
                   mode and level chosen per frame, shown in the title
  L, Right / Left  orbit the directional lights by +15 / -15 degrees
  mouse drag       orbit the camera about the scene's centre
  wheel, PgUp/PgDn zoom in / out
  O                toggle perspective / orthographic
  R                reset the view
  Space            pause / resume the rotation
  S                save the frame as phong-raster-NNNN.png in the current directory
  A                anti-aliasing: 1 -> 4 -> 8 -> 16 -> 1 samples per pixel
  H                print these controls
  Esc / Q          quit";

/// Options of the window (given without a subcommand: `phong-raster --mode phong`).
#[derive(Debug, Clone, Args)]
pub struct WindowArgs {
    /// The scene; `--size` is the initial window size.
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Frame-rate cap in frames per second (0: no cap).
    #[arg(long, default_value_t = 60)]
    pub fps: u32,
    /// Show N frames, then exit (for scripts and tests). The animation is then
    /// deterministic instead of following the clock: shown frame k (from 0) is frame k of
    /// the animation (the seed's: one 3° turn per shown frame) whatever the frame rate,
    /// so the last of N frames equals `render --frame N-1` of the same size and options.
    #[arg(long, allow_negative_numbers = true, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    pub frames: Option<u64>,
    /// With --frames: save the last frame shown to this PNG file.
    #[arg(long, value_name = "PNG", requires = "frames")]
    pub screenshot: Option<PathBuf>,
}

/// Opens the window and runs it until it is closed (or `--frames` have been shown).
/// Returns a message for the user when there is no display or the window cannot be
/// opened; never panics.
pub fn run(args: &WindowArgs) -> Result<(), String> {
    #[cfg(feature = "window")]
    {
        imp::run(args)
    }
    #[cfg(not(feature = "window"))]
    {
        let _ = args;
        Err(
            "this phong-raster was built without the `window` cargo feature, so it cannot open a \
             window: rebuild with the default features, or use `phong-raster render ...` to render \
             headlessly"
                .into(),
        )
    }
}

/// Why no window can be opened before even trying: on X11 systems, `DISPLAY` unset or
/// empty. `None` when a display is configured (or on systems without X11).
pub fn display_problem() -> Option<String> {
    if cfg!(all(unix, not(target_os = "macos"))) {
        let set = |k: &str| std::env::var_os(k).is_some_and(|v| !v.is_empty());
        if !set("DISPLAY") {
            let why = if set("WAYLAND_DISPLAY") {
                "DISPLAY is not set; WAYLAND_DISPLAY is, but this window talks X11 only: run it under \
                 XWayland, which sets DISPLAY"
            } else {
                "DISPLAY is not set"
            };
            return Some(format!(
                "cannot open a window: no display ({why}). Use `phong-raster render ...` to render \
                 headlessly"
            ));
        }
    }
    None
}

#[cfg(feature = "window")]
mod imp {
    use super::{display_problem, WindowArgs, HELP};
    use crate::cli::SceneArgs;
    use glam::{DQuat, DVec3, Quat};
    use hecs::Entity;
    use minifb::{Key, KeyRepeat, MouseButton, MouseMode, Window, WindowOptions};
    use phong_raster::components::{Camera, Light, LightKind, Projection, ShadingMode};
    use phong_raster::framebuffer::Framebuffer;
    use phong_raster::scene::file::Scene;
    use std::path::{Path, PathBuf};
    use std::time::{Duration, Instant};

    /// The finest sphere the + key goes to (4 M triangles).
    const MAX_SLICES: u32 = 2048;
    const MAX_STACKS: u32 = 1024;
    const MIN_SLICES: u32 = 3;
    const MIN_STACKS: u32 = 2;
    /// One press of L / Left / Right turns the light by this much.
    const LIGHT_STEP_DEG: f32 = 15.0;
    /// How often the title is refreshed.
    const TITLE_EVERY: Duration = Duration::from_millis(250);
    /// How long a message from a key stays in the title.
    const NOTE_FOR: Duration = Duration::from_secs(3);
    /// Longest step of the clock-driven animation (after a stall the sphere jumps at most
    /// this far).
    const MAX_DT: f32 = 0.5;
    /// The camera's turn per pixel of mouse drag, radians.
    const ORBIT_PER_PIXEL: f64 = 0.01;
    /// How far the orbit may tilt the view up or down, degrees from the horizon.
    const MAX_ELEVATION_DEG: f64 = 89.0;
    /// One step of the wheel brings the camera this much closer (or the view this much
    /// narrower).
    const ZOOM_STEP: f64 = 0.9;
    /// The field of view the O key switches an orthographic camera to, unless the scene's
    /// own camera was perspective.
    const DEFAULT_FOV_DEG: f64 = 40.0;

    /// What a key (or the mouse) does.
    #[derive(Debug, Clone, Copy, PartialEq)]
    pub(super) enum Action {
        Mode(ShadingMode),
        Finer,
        Coarser,
        /// Orbit the light by this many steps.
        Light(i32),
        /// Orbit the camera by a mouse drag of this many pixels.
        Orbit(f64, f64),
        /// Zoom in by this many wheel steps (negative: out).
        Zoom(f64),
        ToggleProjection,
        /// The error budget on or off.
        Budget,
        ResetView,
        Pause,
        Save,
        /// Cycle the anti-aliasing samples 1 → 4 → 8 → 16 → 1.
        Antialias,
        Help,
        Quit,
    }

    /// The action of a key, if any.
    pub(super) fn action(key: Key) -> Option<Action> {
        Some(match key {
            Key::F => Action::Mode(ShadingMode::Flat),
            Key::G => Action::Mode(ShadingMode::Gouraud),
            Key::P => Action::Mode(ShadingMode::Phong),
            Key::Equal | Key::NumPadPlus | Key::Up => Action::Finer,
            Key::Minus | Key::NumPadMinus | Key::Down => Action::Coarser,
            Key::L | Key::Right => Action::Light(1),
            Key::Left => Action::Light(-1),
            Key::PageUp => Action::Zoom(1.0),
            Key::PageDown => Action::Zoom(-1.0),
            Key::O => Action::ToggleProjection,
            Key::B => Action::Budget,
            Key::R => Action::ResetView,
            Key::Space => Action::Pause,
            Key::S => Action::Save,
            Key::H => Action::Help,
            Key::A => Action::Antialias,
            Key::Escape | Key::Q => Action::Quit,
            _ => return None,
        })
    }

    /// The scene shown and the state the keys change; knows nothing of the window.
    pub(super) struct Viewer {
        pub(super) scene: Scene,
        /// The spheres' tessellation; `None` when the scene has no sphere.
        sphere: Option<(u32, u32)>,
        triangles: u64,
        /// The directional lights as the scene gives them.
        lights: Vec<(Entity, Light)>,
        light_steps: i32,
        /// The scene's own camera (R restores it) and the field of view O switches to.
        home: Camera,
        fov: f32,
        paused: bool,
        /// `Some(k)`: deterministic, the next shown frame is frame `k`.
        frame: Option<u64>,
        /// `--max-error` and `--max-silhouette`, for the B key.
        budget: crate::budget::BudgetArgs,
    }

    impl Viewer {
        /// The scene of `args` at frame 0; deterministic (one frame per shown frame) or
        /// driven by the clock.
        pub(super) fn new(args: &SceneArgs, deterministic: bool) -> Result<Self, String> {
            let scene = args.scene(0.0)?;
            let sphere = scene.entities.iter().find_map(|e| e.sphere);
            let lights = scene
                .world
                .query::<(Entity, &Light)>()
                .iter()
                .filter(|(_, l)| matches!(l.kind, LightKind::Directional { .. }))
                .map(|(e, l)| (e, *l))
                .collect();
            let home = scene.camera;
            let fov = match home.projection {
                Projection::Perspective { fov } => fov,
                Projection::Orthographic { .. } => (DEFAULT_FOV_DEG as f32).to_radians(),
            };
            Ok(Viewer {
                triangles: scene.summary.triangles,
                scene,
                sphere,
                lights,
                light_steps: 0,
                home,
                fov,
                paused: false,
                frame: deterministic.then_some(0),
                budget: args.budget,
            })
        }

        /// The mode of the first entity (they all have one after a mode key).
        pub(super) fn mode(&self) -> ShadingMode {
            self.scene
                .entities
                .first()
                .and_then(|e| self.scene.world.get::<&ShadingMode>(e.entity).ok().map(|m| *m))
                .unwrap_or_default()
        }

        pub(super) fn triangles(&self) -> u64 {
            self.triangles
        }

        pub(super) fn paused(&self) -> bool {
            self.paused
        }

        /// The frame of the next shown frame, in deterministic mode.
        pub(super) fn seed_frame(&self) -> Option<u64> {
            self.frame
        }

        /// The camera as it is now.
        pub(super) fn camera(&self) -> Camera {
            self.scene.camera
        }

        /// Applies an action other than Save, Help and Quit; returns what happened, for
        /// the user.
        pub(super) fn apply(&mut self, action: Action) -> Result<String, String> {
            match action {
                Action::Mode(mode) => {
                    self.scene.set_mode(mode);
                    crate::budget::fix_mode(&mut self.scene.world, mode);
                    Ok(format!("{mode} shading"))
                }
                Action::Finer | Action::Coarser => {
                    match crate::budget::step(&mut self.scene.world, action == Action::Finer) {
                        Some(msg) => Ok(msg),
                        None => self.retessellate(action == Action::Finer),
                    }
                }
                Action::Budget => Ok(crate::budget::toggle(&mut self.scene.world, &self.budget)),
                Action::Light(steps) => {
                    if self.lights.is_empty() {
                        return Ok("the scene has no directional light to orbit".into());
                    }
                    self.light_steps = (self.light_steps + steps).rem_euclid(360 / LIGHT_STEP_DEG as i32);
                    let deg = self.light_steps as f32 * LIGHT_STEP_DEG;
                    let turn = Quat::from_rotation_y(deg.to_radians());
                    let mut first = None;
                    for (e, original) in &self.lights {
                        if let LightKind::Directional { towards } = original.kind {
                            let towards = turn * towards;
                            first.get_or_insert(towards);
                            if let Ok(mut l) = self.scene.world.get::<&mut Light>(*e) {
                                l.kind = LightKind::Directional { towards };
                            }
                        }
                    }
                    let t = first.unwrap_or_default();
                    Ok(format!(
                        "light orbited to {deg:.0} deg, towards ({:.2}, {:.2}, {:.2})",
                        t.x, t.y, t.z
                    ))
                }
                Action::Orbit(dx, dy) => {
                    self.orbit(dx, dy);
                    Ok(String::new())
                }
                Action::Zoom(steps) => self.zoom(steps),
                Action::ToggleProjection => Ok(self.toggle_projection()),
                Action::ResetView => {
                    self.scene.set_camera(self.home);
                    Ok("view reset".into())
                }
                Action::Pause => {
                    self.paused = !self.paused;
                    Ok(if self.paused { "paused" } else { "resumed" }.into())
                }
                Action::Save | Action::Antialias | Action::Help | Action::Quit => Ok(String::new()),
            }
        }

        /// The scene's centre and radius.
        fn centre(&self) -> (DVec3, f64) {
            self.scene.bounds
        }

        /// Turns the camera rigidly about the scene's centre: about the vertical axis by
        /// the horizontal drag, about its own right axis by the vertical one (the horizon
        /// stays level; the view stops short of straight up or down).
        fn orbit(&mut self, dx: f64, dy: f64) {
            let mut cam = self.scene.camera;
            let (c, _) = self.centre();
            let forward = cam.rotation * DVec3::NEG_Z;
            let right = cam.rotation * DVec3::X;
            let elevation = forward.y.clamp(-1.0, 1.0).asin();
            let limit = MAX_ELEVATION_DEG.to_radians();
            // Dragging down tilts the view down: the camera rises.
            let pitch = (-dy * ORBIT_PER_PIXEL).clamp(-limit - elevation, limit - elevation);
            let yaw = -dx * ORBIT_PER_PIXEL;
            let turn = DQuat::from_rotation_y(yaw) * DQuat::from_axis_angle(right.normalize(), pitch);
            cam.position = c + turn * (cam.position - c);
            cam.rotation = (turn * cam.rotation).normalize();
            self.scene.set_camera(cam);
        }

        /// Zooms by `steps` wheel steps: a perspective camera moves towards the centre, an
        /// orthographic one narrows its view.
        fn zoom(&mut self, steps: f64) -> Result<String, String> {
            let mut cam = self.scene.camera;
            let factor = ZOOM_STEP.powf(steps);
            let (c, _) = self.centre();
            match &mut cam.projection {
                Projection::Orthographic { half_extent } => {
                    *half_extent = (f64::from(*half_extent) * factor).clamp(1e-6, 1e9) as f32;
                }
                Projection::Perspective { .. } => {
                    let offset = cam.position - c;
                    let distance = offset.length() * factor;
                    if distance < 2.0 * f64::from(cam.near) || distance > 0.5 * f64::from(cam.far) {
                        return Ok("cannot zoom further".into());
                    }
                    cam.position = c + offset.normalize_or(DVec3::Z) * distance;
                }
            }
            let before = self.scene.camera;
            self.scene.set_camera(cam);
            if self.scene.camera_inside_sphere().is_some() {
                self.scene.set_camera(before);
                return Ok("cannot zoom into a sphere".into());
            }
            Ok(String::new())
        }

        /// Switches between perspective and orthographic, keeping the size of the
        /// scene's centre on screen.
        fn toggle_projection(&mut self) -> String {
            let mut cam = self.scene.camera;
            let (c, radius) = self.centre();
            let offset = cam.position - c;
            let dir = offset.normalize_or(DVec3::Z);
            let distance = offset.length().max(1e-9);
            let msg = match cam.projection {
                Projection::Orthographic { half_extent } => {
                    let tan = (f64::from(self.fov) * 0.5).tan();
                    let d = (f64::from(half_extent) / tan)
                        .clamp(2.0 * f64::from(cam.near), 0.5 * f64::from(cam.far));
                    cam.projection = Projection::Perspective { fov: self.fov };
                    cam.position = c + dir * d;
                    format!("perspective, {:.0} deg", self.fov.to_degrees())
                }
                Projection::Perspective { fov } => {
                    self.fov = fov;
                    let h = distance * (f64::from(fov) * 0.5).tan();
                    cam.projection = Projection::Orthographic {
                        half_extent: h as f32,
                    };
                    // Back out of the scene: an orthographic view shows only what is in
                    // front of the eye, whatever the distance.
                    let d = distance.max(radius * 1.5 + 2.0 * f64::from(cam.near));
                    if d + radius < f64::from(cam.far) {
                        cam.position = c + dir * d;
                    }
                    format!("orthographic, half extent {h:.2}")
                }
            };
            self.scene.set_camera(cam);
            msg
        }

        fn retessellate(&mut self, finer: bool) -> Result<String, String> {
            let Some((slices, stacks)) = self.sphere else {
                return Ok("the tessellation keys do nothing for a scene without spheres".into());
            };
            let (s, t) = if finer {
                (
                    if slices < MAX_SLICES {
                        (slices * 2).min(MAX_SLICES)
                    } else {
                        slices
                    },
                    if stacks < MAX_STACKS {
                        (stacks * 2).min(MAX_STACKS)
                    } else {
                        stacks
                    },
                )
            } else {
                (
                    if slices > MIN_SLICES {
                        (slices / 2).max(MIN_SLICES)
                    } else {
                        slices
                    },
                    if stacks > MIN_STACKS {
                        (stacks / 2).max(MIN_STACKS)
                    } else {
                        stacks
                    },
                )
            };
            if (s, t) == (slices, stacks) {
                return Ok(format!(
                    "the sphere is already at its {} ({slices}x{stacks})",
                    if finer { "finest" } else { "coarsest" }
                ));
            }
            self.scene
                .set_sphere_tessellation(s, t)
                .map_err(|e| e.to_string())?;
            self.triangles = self
                .scene
                .world
                .query::<&phong_raster::MeshRef>()
                .iter()
                .map(|m| m.0.triangles().len() as u64)
                .sum();
            self.sphere = Some((s, t));
            Ok(format!("sphere {s}x{t}, {} triangles", self.triangles))
        }

        /// Moves the animation on before a frame is rendered: to the next frame in
        /// deterministic mode, else by `dt` seconds of spin (nothing while paused).
        pub(super) fn advance(&mut self, dt: f32) {
            match self.frame {
                Some(k) => self.scene.set_frame(k as f64),
                None if !self.paused => phong_raster::Spin::advance(&mut self.scene.world, dt),
                None => {}
            }
        }

        /// Marks the frame as shown: in deterministic mode the next one is the next frame
        /// (unless paused).
        pub(super) fn shown(&mut self) {
            if let Some(k) = &mut self.frame {
                if !self.paused {
                    *k += 1;
                }
            }
        }
    }

    /// The projection, for the title.
    fn projection_name(camera: &Camera) -> String {
        match camera.projection {
            Projection::Perspective { fov } => format!("perspective {:.0} deg", fov.to_degrees()),
            Projection::Orthographic { .. } => "orthographic".into(),
        }
    }

    /// Frame and render times over the title's refresh interval.
    struct Meter {
        since: Instant,
        frames: u32,
        render: Duration,
    }

    impl Meter {
        fn new(now: Instant) -> Self {
            Meter {
                since: now,
                frames: 0,
                render: Duration::ZERO,
            }
        }
    }

    /// Holds the frame rate to a cap by sleeping until each frame's deadline (deadlines
    /// a fixed period apart, so sleeping late once does not slow the average).
    struct Pacer {
        period: Option<Duration>,
        next: Instant,
    }

    impl Pacer {
        fn new(fps: u32) -> Self {
            Pacer {
                period: (fps > 0).then(|| Duration::from_secs_f64(1.0 / f64::from(fps))),
                next: Instant::now(),
            }
        }

        fn wait(&mut self) {
            let Some(period) = self.period else { return };
            self.next += period;
            let now = Instant::now();
            if self.next > now {
                std::thread::sleep(self.next - now);
            } else if now - self.next > period {
                // Far behind (a slow frame): start afresh instead of rushing to catch up.
                self.next = now;
            }
        }
    }

    /// The first `phong-raster-NNNN.png` from `*next` on that does not exist yet in the
    /// current directory.
    fn free_name(next: &mut u32) -> PathBuf {
        loop {
            let p = PathBuf::from(format!("phong-raster-{:04}.png", *next));
            *next += 1;
            if !p.exists() || *next > 99_999 {
                return p;
            }
        }
    }

    fn shown_path(p: &Path) -> String {
        std::env::current_dir()
            .map(|d| d.join(p))
            .unwrap_or_else(|_| p.to_path_buf())
            .display()
            .to_string()
    }

    /// Runs `f`, turning a panic into an error without printing it.
    fn quietly<T>(f: impl FnOnce() -> T) -> Result<T, String> {
        let hook = std::panic::take_hook();
        std::panic::set_hook(Box::new(|_| {}));
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
        std::panic::set_hook(hook);
        r.map_err(|p| {
            p.downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| p.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown failure".into())
        })
    }

    fn open_window(width: usize, height: usize, title: &str) -> Result<Window, String> {
        let fail = |why: String| {
            let display = std::env::var("DISPLAY").unwrap_or_default();
            format!(
                "cannot open a window on display '{display}': {why}. Is an X server running there? \
                 Use `phong-raster render ...` to render headlessly"
            )
        };
        let opts = WindowOptions {
            resize: true,
            ..WindowOptions::default()
        };
        quietly(|| Window::new(title, width, height, opts))
            .map_err(&fail)?
            .map_err(|e| fail(e.to_string()))
    }

    pub(super) fn run(args: &WindowArgs) -> Result<(), String> {
        if let Some(problem) = display_problem() {
            return Err(problem);
        }
        let mut viewer = Viewer::new(&args.scene, args.frames.is_some())?;
        let size = args.scene.size_of(&viewer.scene);
        let mut fb = Framebuffer::new(size.width, size.height).map_err(|e| e.to_string())?;
        let mut window = open_window(
            size.width as usize,
            size.height as usize,
            &format!("phong-raster | {}", viewer.mode()),
        )?;
        // Our own pacing (minifb's sleeps a whole period after each frame and so lags).
        window.set_target_fps(0);
        let mut pacer = Pacer::new(args.fps);
        if args.frames.is_none() {
            println!(
                "phong-raster: {} triangles, {} shading\n{HELP}",
                viewer.triangles(),
                viewer.mode()
            );
        }

        let mut renderer = args.scene.renderer_for(&viewer.scene)?;
        let mut drag: Option<(f32, f32)> = None;
        let mut shown: u64 = 0;
        let mut last = Instant::now();
        let mut meter = Meter::new(last);
        let mut refresh_title = false;
        let mut note: Option<(String, Instant)> = None;
        let mut next_name = 1u32;
        let mut have_frame = false;

        while window.is_open() {
            for key in window.get_keys_pressed(KeyRepeat::No) {
                let Some(a) = action(key) else { continue };
                let msg = match a {
                    Action::Quit => return finish_early(args, shown),
                    Action::Help => {
                        println!("{HELP}");
                        continue;
                    }
                    Action::Antialias => {
                        let samples = renderer.antialiasing().cycle();
                        renderer.set_antialiasing(samples);
                        format!("anti-aliasing {samples}x")
                    }
                    Action::Save => {
                        if !have_frame {
                            continue;
                        }
                        let path = free_name(&mut next_name);
                        match fb.save_png(&path) {
                            Ok(()) => format!("saved {}", shown_path(&path)),
                            Err(e) => format!("error: {e}"),
                        }
                    }
                    other => viewer.apply(other).unwrap_or_else(|e| format!("error: {e}")),
                };
                if !msg.is_empty() {
                    println!("{msg}");
                }
                // "paused" is shown in the title anyway.
                note = (!viewer.paused() || a != Action::Pause).then(|| (msg, Instant::now()));
                refresh_title = true;
            }

            // The mouse: a drag with the left button orbits, the wheel zooms.
            if window.get_mouse_down(MouseButton::Left) {
                if let Some((x, y)) = window.get_mouse_pos(MouseMode::Pass) {
                    if let Some((x0, y0)) = drag {
                        if (x, y) != (x0, y0) {
                            let _ = viewer.apply(Action::Orbit(f64::from(x - x0), f64::from(y - y0)));
                        }
                    }
                    drag = Some((x, y));
                }
            } else {
                drag = None;
            }
            if let Some((_, wheel)) = window.get_scroll_wheel() {
                if wheel != 0.0 {
                    let steps = f64::from(wheel.signum()) * f64::from(wheel.abs()).clamp(0.25, 3.0);
                    if let Ok(msg) = viewer.apply(Action::Zoom(steps)) {
                        if !msg.is_empty() {
                            note = Some((msg, Instant::now()));
                            refresh_title = true;
                        }
                    }
                }
            }

            let now = Instant::now();
            let dt = (now - last).as_secs_f32().min(MAX_DT);
            last = now;

            // A zero-sized (minimized) window: nothing to draw, keep handling events.
            let (w, h) = window.get_size();
            if w == 0 || h == 0 || fb.resize_if(w, h).is_err() {
                window.update();
                std::thread::sleep(Duration::from_millis(10));
                continue;
            }

            viewer.advance(dt);
            let t0 = Instant::now();
            let stats = renderer
                .render(&mut viewer.scene.world, &mut fb)
                .map_err(|e| e.to_string())?;
            let render_time = t0.elapsed();
            have_frame = true;

            window
                .update_with_buffer(fb.color(), fb.width() as usize, fb.height() as usize)
                .map_err(|e| format!("cannot show the frame: {e}"))?;
            viewer.shown();
            shown += 1;
            pacer.wait();

            meter.frames += 1;
            meter.render += render_time;
            let now = Instant::now();
            let elapsed = now - meter.since;
            if refresh_title || elapsed >= TITLE_EVERY {
                if note.as_ref().is_some_and(|(_, t)| now - *t > NOTE_FOR) {
                    note = None;
                }
                let secs = elapsed.as_secs_f64().max(1e-9);
                let n = f64::from(meter.frames.max(1));
                let mut title = format!(
                    "phong-raster | {} | {} | aa {}x | {} tris ({} front) | render {:.2} ms | frame {:.1} ms, {:.1} fps | {}x{}, {} thread{}",
                    viewer.mode(),
                    projection_name(&viewer.camera()),
                    renderer.antialiasing(),
                    stats.triangles_in,
                    stats.triangles_front(),
                    meter.render.as_secs_f64() * 1e3 / n,
                    secs * 1e3 / n,
                    f64::from(meter.frames) / secs,
                    fb.width(),
                    fb.height(),
                    renderer.threads(),
                    if renderer.threads() == 1 { "" } else { "s" },
                );
                title.push_str(&crate::budget::title(&viewer.scene.world));
                crate::budget::warn_unmet(&stats);
                if viewer.paused() {
                    title.push_str(" | paused");
                }
                match &note {
                    Some((msg, _)) => {
                        title.push_str(" | ");
                        title.push_str(msg);
                    }
                    None => title.push_str(" | drag: orbit, wheel: zoom, O: persp/ortho, R: reset, H: help"),
                }
                window.set_title(&title);
                refresh_title = false;
                if elapsed >= TITLE_EVERY {
                    meter = Meter::new(now);
                }
            }

            if let Some(n) = args.frames {
                if shown >= n {
                    if let Some(path) = &args.screenshot {
                        fb.save_png(path).map_err(|e| e.to_string())?;
                        let seed = viewer.seed_frame().map_or(0, |k| k.saturating_sub(1));
                        println!(
                            "saved {} ({}x{}, {}, seed frame {seed})",
                            shown_path(path),
                            fb.width(),
                            fb.height(),
                            viewer.mode()
                        );
                    }
                    return Ok(());
                }
            }
        }
        finish_early(args, shown)
    }

    /// The window was closed (or Q / Esc pressed): fine, unless a screenshot was asked
    /// for and is not written yet.
    fn finish_early(args: &WindowArgs, shown: u64) -> Result<(), String> {
        match (&args.screenshot, args.frames) {
            (Some(path), Some(n)) => Err(format!(
                "the window was closed after {shown} of {n} frames: {} was not written",
                path.display()
            )),
            _ => Ok(()),
        }
    }

    trait ResizeIf {
        fn resize_if(&mut self, width: usize, height: usize) -> Result<(), String>;
    }

    impl ResizeIf for Framebuffer {
        /// Follows the window's size; reallocates only when it changed (and then keeps
        /// the allocation when it can).
        fn resize_if(&mut self, width: usize, height: usize) -> Result<(), String> {
            if (width, height) == (self.width() as usize, self.height() as usize) {
                return Ok(());
            }
            let (w, h) = (
                u32::try_from(width).map_err(|e| e.to_string())?,
                u32::try_from(height).map_err(|e| e.to_string())?,
            );
            self.resize(w, h).map_err(|e| e.to_string())
        }
    }

    #[cfg(test)]
    mod tests {
        use super::*;
        use crate::cli::Cli;
        use clap::Parser;
        use phong_raster::components::{MeshRef, Transform};
        use phong_raster::scene::seed_rotation;

        fn scene(extra: &[&str]) -> SceneArgs {
            let mut argv = vec!["phong-raster"];
            argv.extend_from_slice(extra);
            Cli::try_parse_from(argv).unwrap().window.scene
        }

        fn first(v: &Viewer) -> Entity {
            v.scene.entities[0].entity
        }

        #[test]
        fn keys_map_to_actions() {
            assert_eq!(action(Key::P), Some(Action::Mode(ShadingMode::Phong)));
            assert_eq!(action(Key::Equal), Some(Action::Finer));
            assert_eq!(action(Key::Down), Some(Action::Coarser));
            assert_eq!(action(Key::Left), Some(Action::Light(-1)));
            assert_eq!(action(Key::O), Some(Action::ToggleProjection));
            assert_eq!(action(Key::R), Some(Action::ResetView));
            assert_eq!(action(Key::PageUp), Some(Action::Zoom(1.0)));
            assert_eq!(action(Key::Escape), Some(Action::Quit));
            assert_eq!(action(Key::A), Some(Action::Antialias));
            assert_eq!(action(Key::Z), None);
        }

        #[test]
        fn mode_tessellation_and_light() {
            let mut v = Viewer::new(&scene(&["--slices", "8", "--stacks", "4"]), false).unwrap();
            assert_eq!(v.triangles(), 2 * 8 * 3);
            v.apply(Action::Mode(ShadingMode::Flat)).unwrap();
            assert_eq!(v.mode(), ShadingMode::Flat);
            let msg = v.apply(Action::Finer).unwrap();
            assert!(msg.contains("16x8"), "{msg}");
            assert_eq!(v.triangles(), 2 * 16 * 7);
            let mesh_tris = v
                .scene
                .world
                .get::<&MeshRef>(first(&v))
                .unwrap()
                .0
                .triangles()
                .len() as u64;
            assert_eq!(mesh_tris, v.triangles());
            for _ in 0..10 {
                v.apply(Action::Coarser).unwrap();
            }
            assert_eq!(v.sphere, Some((MIN_SLICES, MIN_STACKS)));
            assert!(v.apply(Action::Coarser).unwrap().contains("coarsest"));

            let before = *v.scene.world.query_mut::<&Light>().into_iter().next().unwrap();
            v.apply(Action::Light(1)).unwrap();
            let after = *v.scene.world.query_mut::<&Light>().into_iter().next().unwrap();
            assert_ne!(before, after);
            for _ in 0..23 {
                v.apply(Action::Light(1)).unwrap();
            }
            let back = *v.scene.world.query_mut::<&Light>().into_iter().next().unwrap();
            assert_eq!(back, before, "24 steps of 15 degrees are a full turn");
        }

        /// Issue 13 point 5: B turns the budget on, + / - step it, the title names the
        /// levels, they follow the window's size and zoom, and a still view keeps them.
        #[test]
        fn the_budget_keys_levels_and_hysteresis() {
            use phong_raster::{framebuffer::Framebuffer, render::Renderer};
            assert_eq!(action(Key::B), Some(Action::Budget));
            let mut v = Viewer::new(&scene(&[]), false).unwrap();
            assert!(crate::budget::title(&v.scene.world).is_empty());
            assert!(v.apply(Action::Budget).unwrap().contains("budget on"));
            let mut r = Renderer::new();
            let mut fb = Framebuffer::new(160, 120).unwrap();
            let mut level = |v: &mut Viewer, fb: &mut Framebuffer| {
                r.render(&mut v.scene.world, fb).unwrap();
                let t = crate::budget::title(&v.scene.world);
                assert!(t.contains("max error"), "{t}");
                t
            };
            let small = level(&mut v, &mut fb);
            // A still view: the same level frame after frame.
            for _ in 0..5 {
                assert_eq!(level(&mut v, &mut fb), small);
            }
            // A larger window needs a finer level (the silhouette).
            fb.resize_if(1280, 960).unwrap();
            let large = level(&mut v, &mut fb);
            assert_ne!(large, small);
            // A smaller budget: the + key.
            assert!(v.apply(Action::Finer).unwrap().contains("max error 0.5"));
            let finer = level(&mut v, &mut fb);
            assert_ne!(finer, large);
            // Zooming out (a smaller sphere on screen) coarsens it again, eventually.
            for _ in 0..10 {
                v.apply(Action::Zoom(-3.0)).unwrap();
            }
            assert_ne!(level(&mut v, &mut fb), finer);
            // A mode key fixes the mode; B turns the budget off.
            v.apply(Action::Mode(ShadingMode::Flat)).unwrap();
            assert!(level(&mut v, &mut fb).contains(": flat"));
            assert!(v.apply(Action::Budget).unwrap().contains("budget off"));
            assert!(crate::budget::title(&v.scene.world).is_empty());
        }

        #[test]
        fn obj_models_ignore_the_tessellation_keys() {
            let dir = std::env::temp_dir().join(format!("app-obj-{}", std::process::id()));
            std::fs::create_dir_all(&dir).unwrap();
            let path = dir.join("tri.obj");
            std::fs::write(&path, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
            let mut v = Viewer::new(&scene(&["--obj", path.to_str().unwrap()]), false).unwrap();
            let msg = v.apply(Action::Finer).unwrap();
            assert!(msg.contains("without spheres"), "{msg}");
            assert_eq!(v.triangles(), 1);
            std::fs::remove_dir_all(&dir).ok();
        }

        #[test]
        fn deterministic_frames_follow_the_seed_animation() {
            let mut v = Viewer::new(&scene(&[]), true).unwrap();
            for k in 0..5u64 {
                v.advance(123.0); // the clock is ignored
                let r = v.scene.world.get::<&Transform>(first(&v)).unwrap().rotation;
                assert_eq!(r, seed_rotation(k as f64));
                v.shown();
            }
            v.apply(Action::Pause).unwrap();
            v.shown();
            assert_eq!(v.seed_frame(), Some(5));
        }

        #[test]
        fn the_clock_drives_the_live_animation() {
            let mut v = Viewer::new(&scene(&[]), false).unwrap();
            // Half a second at π rad/s is 30 seed frames.
            for _ in 0..10 {
                v.advance(0.05);
            }
            let r = v.scene.world.get::<&Transform>(first(&v)).unwrap().rotation;
            assert!(r.abs_diff_eq(seed_rotation(30.0), 1e-5), "{r:?}");
            v.apply(Action::Pause).unwrap();
            v.advance(1.0);
            assert_eq!(v.scene.world.get::<&Transform>(first(&v)).unwrap().rotation, r);
        }

        fn modes_scene() -> String {
            format!("{}/assets/scenes/modes.toml", env!("CARGO_MANIFEST_DIR"))
        }

        #[test]
        fn mode_keys_apply_to_every_entity() {
            let mut v = Viewer::new(&scene(&["--scene-file", &modes_scene()]), false).unwrap();
            let modes = |v: &Viewer| -> Vec<ShadingMode> {
                v.scene
                    .entities
                    .iter()
                    .map(|e| *v.scene.world.get::<&ShadingMode>(e.entity).unwrap())
                    .collect()
            };
            assert_eq!(modes(&v), ShadingMode::ALL.to_vec(), "the file's own modes");
            v.apply(Action::Mode(ShadingMode::Phong)).unwrap();
            assert_eq!(modes(&v), vec![ShadingMode::Phong; 3]);
            // The tessellation keys retessellate every sphere alike.
            v.apply(Action::Coarser).unwrap();
            let meshes: Vec<u64> = v
                .scene
                .entities
                .iter()
                .map(|e| v.scene.world.get::<&MeshRef>(e.entity).unwrap().0.id())
                .collect();
            assert!(meshes.iter().all(|&m| m == meshes[0]), "one shared mesh");
        }

        #[test]
        fn orbit_zoom_projection_and_reset() {
            let mut v = Viewer::new(&scene(&[]), false).unwrap();
            let home = v.camera();
            let (c, _) = v.scene.bounds;
            let distance = |cam: &Camera| (cam.position - c).length();
            // A drag to the right turns the camera about the vertical axis, at the same
            // distance, still looking at the centre.
            v.apply(Action::Orbit(100.0, 0.0)).unwrap();
            let cam = v.camera();
            assert!((distance(&cam) - distance(&home)).abs() < 1e-9);
            assert!((cam.position.y - home.position.y).abs() < 1e-9);
            assert!(cam.position.x < -1.0, "{:?}", cam.position);
            let towards_centre = (c - cam.position).normalize();
            assert!((cam.rotation * DVec3::NEG_Z - towards_centre).length() < 1e-9);
            // Up and down stop short of the poles; the horizon stays level.
            v.apply(Action::Orbit(0.0, 100_000.0)).unwrap(); // dragged down: the camera rises
            let forward = v.camera().rotation * DVec3::NEG_Z;
            assert!(forward.y < 0.0 && forward.y.asin().to_degrees() > -MAX_ELEVATION_DEG - 1e-6);
            assert!((v.camera().rotation * DVec3::X).y.abs() < 1e-9);
            // The wheel narrows an orthographic view.
            let half = |cam: &Camera| match cam.projection {
                Projection::Orthographic { half_extent } => half_extent,
                Projection::Perspective { .. } => panic!("not orthographic"),
            };
            v.apply(Action::Zoom(2.0)).unwrap();
            assert!((half(&v.camera()) - 1.25 * 0.81).abs() < 1e-5);
            // O: perspective at 40 degrees, the centre as large on screen.
            v.apply(Action::ResetView).unwrap();
            assert_eq!(v.camera(), home);
            let msg = v.apply(Action::ToggleProjection).unwrap();
            assert!(msg.starts_with("perspective"), "{msg}");
            let cam = v.camera();
            let Projection::Perspective { fov } = cam.projection else {
                panic!()
            };
            let seen = distance(&cam) * f64::from(fov * 0.5).tan();
            assert!((seen - 1.25).abs() < 1e-5, "{seen}");
            // Zooming in a perspective view moves the eye closer, never into the sphere.
            for _ in 0..100 {
                v.apply(Action::Zoom(1.0)).unwrap();
            }
            assert!(distance(&v.camera()) > 1.0);
            assert!(v.scene.camera_inside_sphere().is_none());
            // And back to orthographic; R restores the scene's camera.
            assert!(v
                .apply(Action::ToggleProjection)
                .unwrap()
                .starts_with("orthographic"));
            v.apply(Action::ResetView).unwrap();
            assert_eq!(v.camera(), home);
        }
    }
}
