//! `render --frames A..B`: an animation as a numbered PNG sequence in a folder, an
//! animated GIF or an animated PNG (APNG), with a progress bar on a terminal.
//!
//! Frame `f` is the scene at time `f / 60` s ([`Scene::set_frame`]), whatever the
//! playback rate `--fps`, so any part of an animation can be rendered on its own.

use crate::cli::RenderArgs;
use phong_raster::framebuffer::Framebuffer;
use phong_raster::render::Renderer;
use phong_raster::scene::file::Scene;
use std::io::{BufWriter, IsTerminal, Write};
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The most frames one `render --frames` makes.
pub const MAX_FRAMES: i64 = 100_000;

/// Parses `A..B` (B excluded) or `A..=B` (B included).
pub fn parse_frames(s: &str) -> Result<Range<i64>, String> {
    let bad =
        || format!("'{s}' is not a frame range: expected A..B (B excluded) or A..=B, for example 0..120");
    let (a, b, inclusive) = match s.split_once("..=") {
        Some((a, b)) => (a, b, true),
        None => {
            let (a, b) = s.split_once("..").ok_or_else(bad)?;
            (a, b, false)
        }
    };
    let a: i64 = a.trim().parse().map_err(|_| bad())?;
    let b: i64 = b.trim().parse().map_err(|_| bad())?;
    let end = if inclusive {
        b.checked_add(1).ok_or_else(bad)?
    } else {
        b
    };
    if end <= a {
        return Err(format!("'{s}' has no frames: expected A < B"));
    }
    if end.saturating_sub(a) > MAX_FRAMES {
        return Err(format!("'{s}' has more than {MAX_FRAMES} frames"));
    }
    Ok(a..end)
}

/// Where the frames go.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Output {
    /// One animated GIF.
    Gif,
    /// One animated PNG.
    Apng,
    /// A folder of `frame-NNNN.png`.
    Folder,
}

impl Output {
    /// The kind of output `path` asks for.
    pub fn of(path: &Path) -> Result<Output, String> {
        let ext = path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase());
        let folder_like = path.is_dir() || path.as_os_str().to_string_lossy().ends_with(['/', '\\']);
        match ext.as_deref() {
            _ if folder_like => Ok(Output::Folder),
            Some("gif") => Ok(Output::Gif),
            Some("png" | "apng") => Ok(Output::Apng),
            None => Ok(Output::Folder),
            Some(other) => Err(format!(
                "{}: cannot write an animation as .{other}: expected a .gif, a .png (animated) or a folder",
                path.display()
            )),
        }
    }
}

/// The file of frame `f` in a folder.
pub fn frame_path(dir: &Path, f: i64) -> PathBuf {
    dir.join(format!("frame-{f:04}.png"))
}

fn progress(len: u64) -> Option<indicatif::ProgressBar> {
    if len < 10 || !std::io::stderr().is_terminal() {
        return None;
    }
    let bar = indicatif::ProgressBar::new(len);
    if let Ok(style) =
        indicatif::ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} frames, eta {eta}")
    {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_message("rendering");
    Some(bar)
}

/// An animated GIF being written: one global palette of 255 colours, made from the
/// first frame (NeuQuant), the 256th for transparency; each later frame stores only the
/// rectangle of pixels whose colour changed, the unchanged ones in it transparent.
struct GifSink {
    /// The file, until the first frame gives the palette and the encoder is made.
    file: Option<BufWriter<std::fs::File>>,
    encoder: Option<(gif::Encoder<BufWriter<std::fs::File>>, color_quant::NeuQuant)>,
    /// The palette index of every pixel of the last frame.
    last: Vec<u8>,
    /// Hundredths of a second a frame.
    delay: u16,
}

/// The palette index of transparent pixels.
const TRANSPARENT: u8 = 255;

impl GifSink {
    fn push(&mut self, fb: &Framebuffer) -> Result<(), gif::EncodingError> {
        let (w, h) = (fb.width() as usize, fb.height() as usize);
        let rgba: Vec<u8> = fb
            .to_rgb8()
            .chunks_exact(3)
            .flat_map(|p| [p[0], p[1], p[2], 255])
            .collect();
        let first = self.encoder.is_none();
        if let Some(file) = self.file.take() {
            let quantizer = color_quant::NeuQuant::new(10, 255, &rgba);
            let mut palette = quantizer.color_map_rgb();
            palette.resize(256 * 3, 0);
            let mut encoder = gif::Encoder::new(file, w as u16, h as u16, &palette)?;
            encoder.set_repeat(gif::Repeat::Infinite)?;
            self.encoder = Some((encoder, quantizer));
        }
        let Some((encoder, quantizer)) = self.encoder.as_mut() else {
            return Ok(());
        };
        let indices: Vec<u8> = rgba
            .chunks_exact(4)
            .map(|p| quantizer.index_of(p) as u8)
            .collect();
        // The rectangle of changed pixels (everything, the first time).
        let (mut x0, mut y0, mut x1, mut y1) = (w, h, 0, 0);
        if first {
            (x0, y0, x1, y1) = (0, 0, w, h);
        } else {
            for y in 0..h {
                for x in 0..w {
                    if indices[y * w + x] != self.last[y * w + x] {
                        x0 = x0.min(x);
                        y0 = y0.min(y);
                        x1 = x1.max(x + 1);
                        y1 = y1.max(y + 1);
                    }
                }
            }
            if x1 == 0 {
                // Nothing changed: one transparent pixel keeps the frame's time.
                (x0, y0, x1, y1) = (0, 0, 1, 1);
            }
        }
        let mut buffer = Vec::with_capacity((x1 - x0) * (y1 - y0));
        for y in y0..y1 {
            for x in x0..x1 {
                let i = indices[y * w + x];
                let same = !first && self.last[y * w + x] == i;
                buffer.push(if same { TRANSPARENT } else { i });
            }
        }
        let frame = gif::Frame {
            delay: self.delay,
            dispose: gif::DisposalMethod::Keep,
            transparent: (!first).then_some(TRANSPARENT),
            left: x0 as u16,
            top: y0 as u16,
            width: (x1 - x0) as u16,
            height: (y1 - y0) as u16,
            buffer: buffer.into(),
            ..gif::Frame::default()
        };
        encoder.write_frame(&frame)?;
        self.last = indices;
        Ok(())
    }
}

/// Something that takes the frames one by one.
enum Sink {
    Gif(Box<GifSink>),
    Apng(png::Writer<BufWriter<std::fs::File>>),
    Folder(PathBuf),
}

fn create(path: &Path) -> Result<BufWriter<std::fs::File>, String> {
    std::fs::File::create(path)
        .map(BufWriter::new)
        .map_err(|e| format!("{}: {e}", path.display()))
}

impl Sink {
    fn open(
        out: &Path,
        kind: Output,
        width: u32,
        height: u32,
        frames: u32,
        fps: f64,
    ) -> Result<Sink, String> {
        let io = |e: &dyn std::fmt::Display| format!("{}: {e}", out.display());
        match kind {
            Output::Folder => {
                std::fs::create_dir_all(out).map_err(|e| io(&e))?;
                Ok(Sink::Folder(out.to_path_buf()))
            }
            Output::Gif => {
                if width > u32::from(u16::MAX) || height > u32::from(u16::MAX) {
                    return Err(format!(
                        "a GIF is at most 65535 pixels wide and high, not {width}x{height}"
                    ));
                }
                // Whole hundredths of a second, at least two (browsers slow shorter ones down).
                let delay = (100.0 / fps).round().clamp(2.0, 65535.0) as u16;
                Ok(Sink::Gif(Box::new(GifSink {
                    file: Some(create(out)?),
                    encoder: None,
                    last: Vec::new(),
                    delay,
                })))
            }
            Output::Apng => {
                let mut enc = png::Encoder::new(create(out)?, width, height);
                enc.set_color(png::ColorType::Rgb);
                enc.set_depth(png::BitDepth::Eight);
                enc.set_animated(frames, 0).map_err(|e| io(&e))?;
                let (num, den) = if fps * 1000.0 <= 65535.0 {
                    (1000, (fps * 1000.0).round().max(1.0) as u16)
                } else {
                    (1, fps.round().min(65535.0) as u16)
                };
                enc.set_frame_delay(num, den).map_err(|e| io(&e))?;
                Ok(Sink::Apng(enc.write_header().map_err(|e| io(&e))?))
            }
        }
    }

    fn push(&mut self, fb: &Framebuffer, f: i64, out: &Path) -> Result<(), String> {
        let io = |e: &dyn std::fmt::Display| format!("{}: {e}", out.display());
        match self {
            Sink::Folder(dir) => fb.save_png(frame_path(dir, f)).map_err(|e| e.to_string()),
            Sink::Gif(gif) => gif.push(fb).map_err(|e| io(&e)),
            Sink::Apng(w) => w.write_image_data(&fb.to_rgb8()).map_err(|e| io(&e)),
        }
    }

    fn finish(self, out: &Path) -> Result<(), String> {
        let io = |e: &dyn std::fmt::Display| format!("{}: {e}", out.display());
        match self {
            Sink::Folder(_) => Ok(()),
            Sink::Gif(gif) => match gif.encoder {
                Some((encoder, _)) => {
                    let mut file = encoder.into_inner().map_err(|e| io(&e))?;
                    file.flush().map_err(|e| io(&e))
                }
                None => Ok(()),
            },
            Sink::Apng(w) => w.finish().map_err(|e| io(&e)),
        }
    }
}

/// Renders `frames` of `scene` into `args.out`.
pub fn run(
    scene: &mut Scene,
    renderer: &mut Renderer,
    fb: &mut Framebuffer,
    frames: Range<i64>,
    args: &RenderArgs,
) -> Result<(), String> {
    let kind = Output::of(&args.out)?;
    let count = (frames.end - frames.start) as u32;
    let mut sink = Sink::open(&args.out, kind, fb.width(), fb.height(), count, args.fps)?;
    let bar = progress(u64::from(count));
    let mut times: Vec<Duration> = Vec::with_capacity(count as usize);
    let start = Instant::now();
    for f in frames.clone() {
        scene.set_frame(f as f64);
        let t = Instant::now();
        renderer.render(&mut scene.world, fb).map_err(|e| e.to_string())?;
        times.push(t.elapsed());
        sink.push(fb, f, &args.out)?;
        if let Some(bar) = &bar {
            bar.inc(1);
        }
    }
    sink.finish(&args.out)?;
    if let Some(bar) = &bar {
        bar.finish_and_clear();
    }
    times.sort();
    let median = times[times.len() / 2];
    let what = match kind {
        Output::Gif => "an animated GIF",
        Output::Apng => "an animated PNG",
        Output::Folder => "a folder of PNG files",
    };
    eprintln!(
        "wrote {} ({what}): frames {}..{} ({count} frames, {}x{}, {}), median render {:.2} ms a frame, {:.1} s in all",
        args.out.display(),
        frames.start,
        frames.end,
        fb.width(),
        fb.height(),
        crate::cli::describe(&args.scene, scene),
        median.as_secs_f64() * 1e3,
        start.elapsed().as_secs_f64()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_ranges() {
        assert_eq!(parse_frames("0..60"), Ok(0..60));
        assert_eq!(parse_frames("-5..=5"), Ok(-5..6));
        assert_eq!(parse_frames(" 3 .. 4 "), Ok(3..4));
        for bad in [
            "",
            "5",
            "0..0",
            "4..2",
            "a..b",
            "0..=9223372036854775807",
            "0..1000000",
        ] {
            assert!(parse_frames(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn outputs_by_name() {
        assert_eq!(Output::of(Path::new("spin.gif")), Ok(Output::Gif));
        assert_eq!(Output::of(Path::new("spin.GIF")), Ok(Output::Gif));
        assert_eq!(Output::of(Path::new("spin.png")), Ok(Output::Apng));
        assert_eq!(Output::of(Path::new("spin.apng")), Ok(Output::Apng));
        assert_eq!(Output::of(Path::new("frames/")), Ok(Output::Folder));
        assert_eq!(Output::of(Path::new("frames")), Ok(Output::Folder));
        assert!(Output::of(Path::new("spin.jpg")).is_err());
        assert_eq!(frame_path(Path::new("d"), 7), Path::new("d/frame-0007.png"));
    }
}
