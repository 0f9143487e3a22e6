//! `compare`: the figures of one PNG against another, for CI scripts.
//!
//! `phong-raster compare ACTUAL.png REFERENCE.png [--tolerance SPEC] [--json] [--diff out.png]`
//! prints one line (or one JSON object) with the figures of `phong_raster::testing` and exits
//! with 0 when they are within the tolerance, 1 when not, 2 when an image cannot be read (or
//! the images differ in size) or the diff cannot be written.

use clap::Args;
use phong_raster::testing::{self, Figures, Tolerance};
use std::path::PathBuf;

/// `compare`'s arguments.
#[derive(Debug, Clone, Args)]
pub struct CompareArgs {
    /// The actual image (PNG).
    pub actual: PathBuf,
    /// The reference image (PNG).
    pub reference: PathBuf,
    /// The tolerance: `exact` (bit-identical, the default), `machines` (for a reference made
    /// on another machine), or limits, e.g. `rmse=0.5,max=3,iou=0.999,over=2:0.1%,margin=1`;
    /// `background=#RRGGBB` sets what counts as uncovered (black).
    #[arg(long, default_value = "exact", value_parser = parse_tolerance)]
    pub tolerance: Tolerance,
    /// Print the figures as one JSON object instead of a line.
    #[arg(long)]
    pub json: bool,
    /// Also write the diff image here (PNG): equal pixels dimmed, colour differences in red,
    /// pixels only the actual covers in green, only the reference in blue.
    #[arg(long)]
    pub diff: Option<PathBuf>,
}

fn parse_tolerance(s: &str) -> Result<Tolerance, String> {
    s.parse().map_err(|e: testing::TestingError| e.to_string())
}

/// Runs `compare`: returns when within the tolerance, exits with 1 beyond it and with 2 when
/// the images cannot be compared.
pub fn run(args: &CompareArgs) -> Result<(), String> {
    match figures(args) {
        Ok((figures, violations)) => {
            if args.json {
                println!("{}", json(args, Some(&figures), &violations, None));
            } else {
                let verdict = if violations.is_empty() {
                    "ok".to_string()
                } else {
                    format!("FAIL ({})", violations.join("; "))
                };
                println!(
                    "{} vs {}: {figures}: {verdict}",
                    args.actual.display(),
                    args.reference.display()
                );
            }
            if violations.is_empty() {
                Ok(())
            } else {
                std::process::exit(1)
            }
        }
        Err(msg) => {
            if args.json {
                println!("{}", json(args, None, &[], Some(&msg)));
            }
            eprintln!("error: {msg}");
            std::process::exit(2)
        }
    }
}

/// The figures and the limits they break, the diff written when asked.
fn figures(args: &CompareArgs) -> Result<(Figures, Vec<String>), String> {
    let actual = testing::load_png(&args.actual).map_err(|e| e.to_string())?;
    let reference = testing::load_png(&args.reference).map_err(|e| e.to_string())?;
    // The diff first: it is wanted most when the images cannot be compared pixel for pixel.
    if let Some(path) = &args.diff {
        testing::diff_image(&actual, &reference, args.tolerance.background)
            .save_png(path)
            .map_err(|e| e.to_string())?;
    }
    let figures = testing::compare(&actual, &reference, &args.tolerance).map_err(|e| e.to_string())?;
    let violations = args.tolerance.violations(&figures);
    Ok((figures, violations))
}

/// A JSON string literal.
fn quote(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if (c as u32) < 0x20 => out.push_str(&format!("\\u{:04x}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// One JSON object: the files, the tolerance, the figures' fields, whether they pass and
/// why not (or the error).
fn json(args: &CompareArgs, figures: Option<&Figures>, violations: &[String], error: Option<&str>) -> String {
    let mut fields = vec![
        format!("\"actual\":{}", quote(&args.actual.to_string_lossy())),
        format!("\"reference\":{}", quote(&args.reference.to_string_lossy())),
        format!("\"tolerance\":{}", quote(&args.tolerance.to_string())),
    ];
    if let Some(f) = figures {
        let inner = f.to_json();
        fields.push(inner[1..inner.len() - 1].to_string());
        fields.push(format!("\"pass\":{}", violations.is_empty()));
        let v: Vec<String> = violations.iter().map(|s| quote(s)).collect();
        fields.push(format!("\"violations\":[{}]", v.join(",")));
    }
    if let Some(e) = error {
        fields.push("\"pass\":false".into());
        fields.push(format!("\"error\":{}", quote(e)));
    }
    if let Some(d) = &args.diff {
        fields.push(format!("\"diff\":{}", quote(&d.to_string_lossy())));
    }
    format!("{{{}}}", fields.join(","))
}
