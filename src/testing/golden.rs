//! Golden-image assertions: compare with a stored PNG, write the actual and diff images
//! beside it on failure, bless references when asked; and the same against exact answers.

use super::{compare, compare_exact, diff_image, load_png, Figures, TestingError, Tolerance, DIFF_LEGEND};
use crate::framebuffer::Framebuffer;
use crate::reference::ExactScene;
use std::fmt;
use std::path::{Path, PathBuf};

/// The environment variable that asks for references to be written: `1` (or `true`, `yes`,
/// `all`) writes missing references and replaces those that fail; `new` (or `missing`)
/// writes missing ones only; unset, empty, `0`, `false` or `no` writes none.
pub const BLESS_VAR: &str = "PHONG_RASTER_BLESS";

/// When a [`Golden`] check may write its reference.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Bless {
    /// Never: a missing or failing reference is a failure.
    Never,
    /// A missing reference is written (blessed) from the actual frame; a failing one fails.
    Missing,
    /// Missing references are written and failing (or unreadable) ones replaced: a change
    /// to the images was intended.
    All,
}

impl Bless {
    /// What the environment asks for: [`BLESS_VAR`], except when `CI` is set (to anything
    /// but empty, `0` or `false`): in CI references are never written, so a missing one is a
    /// failure there rather than silently made up.
    pub fn from_env() -> Bless {
        Bless::from_vars(
            std::env::var(BLESS_VAR).ok().as_deref(),
            std::env::var("CI").ok().as_deref(),
        )
        .0
    }

    /// [`Bless::from_env`] from the values of [`BLESS_VAR`] and `CI` (`None`: unset), with a
    /// note for the failure message when a value was ignored or not understood.
    ///
    /// ```
    /// use phong_raster::testing::Bless;
    /// assert_eq!(Bless::from_vars(Some("1"), None).0, Bless::All);
    /// assert_eq!(Bless::from_vars(Some("new"), Some("false")).0, Bless::Missing);
    /// assert_eq!(Bless::from_vars(None, None).0, Bless::Never);
    /// let (b, note) = Bless::from_vars(Some("1"), Some("true"));
    /// assert_eq!(b, Bless::Never);
    /// assert!(note.unwrap().contains("CI"));
    /// ```
    pub fn from_vars(bless: Option<&str>, ci: Option<&str>) -> (Bless, Option<String>) {
        let asked = match bless.map(|s| s.trim().to_ascii_lowercase()) {
            None => Bless::Never,
            Some(v) => match v.as_str() {
                "" | "0" | "false" | "no" => Bless::Never,
                "1" | "true" | "yes" | "all" => Bless::All,
                "new" | "missing" => Bless::Missing,
                _ => {
                    return (
                        Bless::Never,
                        Some(format!(
                            "{BLESS_VAR}={v} is not understood (1: write missing and replace failing \
                             references; new: write missing ones only)"
                        )),
                    )
                }
            },
        };
        let in_ci = ci.is_some_and(|v| !matches!(v.trim().to_ascii_lowercase().as_str(), "" | "0" | "false"));
        if in_ci {
            let note = if asked == Bless::Never {
                "CI is set: references are never written in CI; bless them locally and commit them"
                    .to_string()
            } else {
                format!("CI is set: {BLESS_VAR} is ignored, references are never written in CI")
            };
            return (Bless::Never, Some(note));
        }
        (asked, None)
    }
}

/// What a successful check did.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// The frame is within the tolerance of the reference: its figures.
    Matched(Figures),
    /// The reference was written from the frame (it was missing, or failing under
    /// [`Bless::All`]).
    Blessed(PathBuf),
}

/// What kind of failure a [`Failure`] is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FailureKind {
    /// The frame is beyond the tolerance.
    Mismatch,
    /// The images differ in size.
    SizeMismatch,
    /// The reference does not exist (and may not be blessed).
    Missing,
    /// The reference cannot be used: unreadable, corrupt, or of a colour type with no exact
    /// 8-bit RGB equivalent.
    BadReference,
    /// The reference could not be written while blessing.
    Write,
}

const GOLDEN: &str = "golden image";
const EXACT: &str = "exact reference";
const FRAME: &str = "reference frame";

/// A failed check: what failed, the figures, and where the actual and diff images were
/// written. Its `Display` is the message [`Golden::assert`] and [`assert_exact`] panic with.
#[derive(Debug)]
pub struct Failure(Box<Inner>);

/// The contents of a [`Failure`].
#[derive(Debug)]
struct Inner {
    kind: FailureKind,
    /// The stored reference, or the artefact path of a check against an in-memory reference.
    subject: PathBuf,
    /// What the reference is: "golden image", "exact reference" or "reference frame".
    label: &'static str,
    figures: Option<Figures>,
    violations: Vec<String>,
    tolerance: Tolerance,
    error: Option<TestingError>,
    actual: Option<PathBuf>,
    expected: Option<PathBuf>,
    diff: Option<PathBuf>,
    notes: Vec<String>,
    hint: Option<String>,
}

impl Failure {
    /// What failed.
    pub fn kind(&self) -> FailureKind {
        self.0.kind
    }

    /// The figures, when the images could be compared.
    pub fn figures(&self) -> Option<&Figures> {
        self.0.figures.as_ref()
    }

    /// The limits the figures broke.
    pub fn violations(&self) -> &[String] {
        &self.0.violations
    }

    /// The error behind a failure that is not a mismatch.
    pub fn error(&self) -> Option<&TestingError> {
        self.0.error.as_ref()
    }

    /// Where the actual frame was written, if it could be.
    pub fn actual_path(&self) -> Option<&Path> {
        self.0.actual.as_deref()
    }

    /// Where the diff image was written, if it could be.
    pub fn diff_path(&self) -> Option<&Path> {
        self.0.diff.as_deref()
    }

    /// Where the exact image was written (exact checks).
    pub fn expected_path(&self) -> Option<&Path> {
        self.0.expected.as_deref()
    }
}

impl fmt::Display for Inner {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let what = if self.label == GOLDEN {
            format!("{GOLDEN} {}", self.subject.display())
        } else {
            format!("{} (artefacts {})", self.label, self.subject.display())
        };
        match (&self.kind, &self.error) {
            (FailureKind::Mismatch, _) => write!(f, "{what} does not match: {}", self.violations.join("; "))?,
            (_, Some(e)) => {
                // "golden image P does not exist", not "golden image P: P does not exist".
                let e = e.to_string();
                let subject = self.subject.display().to_string();
                match e.strip_prefix(&subject) {
                    Some(rest) => write!(f, "{what}{rest}")?,
                    None => write!(f, "{what}: {e}")?,
                }
            }
            (_, None) => write!(f, "{what} failed")?,
        }
        if let Some(fig) = &self.figures {
            write!(f, "\n  figures:   {fig}")?;
        }
        if matches!(self.kind, FailureKind::Mismatch | FailureKind::SizeMismatch) {
            write!(f, "\n  tolerance: {}", self.tolerance)?;
        }
        if let Some(p) = &self.actual {
            write!(f, "\n  actual:    {}", p.display())?;
        }
        if let Some(p) = &self.expected {
            let name = if self.label == EXACT {
                "exact:"
            } else {
                "expected:"
            };
            write!(f, "\n  {name:<10} {}", p.display())?;
        }
        if let Some(p) = &self.diff {
            write!(f, "\n  diff:      {} ({DIFF_LEGEND})", p.display())?;
        }
        if let Some(h) = &self.hint {
            write!(f, "\n  {h}")?;
        }
        for n in &self.notes {
            write!(f, "\n  note: {n}")?;
        }
        Ok(())
    }
}

impl fmt::Display for Failure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.0.fmt(f)
    }
}

impl std::error::Error for Failure {}

/// `path` with `.png` replaced by `.<what>.png` (or `.<what>.png` appended).
fn sibling(path: &Path, what: &str) -> PathBuf {
    if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("png")) {
        path.with_extension(format!("{what}.png"))
    } else {
        let mut s = path.as_os_str().to_os_string();
        s.push(format!(".{what}.png"));
        PathBuf::from(s)
    }
}

/// Where artefacts go when they cannot be written where they belong: the system's
/// temporary directory, `phong-raster-failures/`, named after the whole path.
fn fallback(path: &Path) -> PathBuf {
    let name: String = path
        .to_string_lossy()
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '.' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect();
    std::env::temp_dir()
        .join("phong-raster-failures")
        .join(name.trim_start_matches('_'))
}

fn save(fb: &Framebuffer, path: &Path) -> Result<(), String> {
    fb.save_png(path).map_err(|e| e.to_string())
}

/// Writes `fb` at `path` (creating its directory when `make_dir`), or else at its
/// [`fallback`]; returns where, or notes why neither worked.
fn write_artefact(fb: &Framebuffer, path: &Path, make_dir: bool, notes: &mut Vec<String>) -> Option<PathBuf> {
    if make_dir {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            let _ = std::fs::create_dir_all(dir);
        }
    }
    let first = match save(fb, path) {
        Ok(()) => return Some(path.to_path_buf()),
        Err(e) => e,
    };
    let other = fallback(path);
    let _ = std::fs::create_dir_all(other.parent().unwrap_or(Path::new(".")));
    match save(fb, &other) {
        Ok(()) => {
            notes.push(format!("{first}; written to {} instead", other.display()));
            Some(other)
        }
        Err(e) => {
            notes.push(format!("{first}; and {e}"));
            None
        }
    }
}

/// Writes a reference: its directory made, the file replaced whole (written beside it,
/// then renamed).
fn write_reference(fb: &Framebuffer, path: &Path) -> Result<(), TestingError> {
    let err = |reason: String| TestingError::Write {
        path: path.to_path_buf(),
        reason,
    };
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| err(format!("cannot create {}: {e}", dir.display())))?;
    }
    let tmp = sibling(path, &format!("blessing-{}", std::process::id()));
    save(fb, &tmp).map_err(err)?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        err(e.to_string())
    })
}

/// A golden-image check: a frame against a stored PNG, held to a [`Tolerance`].
///
/// On failure [`Golden::check`] writes the actual frame (`name.actual.png`) and a diff image
/// (`name.diff.png`, see [`diff_image`]) beside the reference `name.png` (or, when that
/// directory cannot be written, in the temporary directory's `phong-raster-failures/`), and
/// the [`Failure`] names them with the figures; on success it removes such files left by
/// an earlier failure. References are written only when blessing is asked for ([`Bless`]):
/// by default as the environment says ([`Bless::from_env`]: `PHONG_RASTER_BLESS=1`, never in
/// CI); [`Golden::bless`] decides in code instead.
///
/// ```
/// use phong_raster::prelude::*;
/// use phong_raster::testing::{Bless, Golden, Outcome, Tolerance};
///
/// let dir = std::env::temp_dir().join(format!("golden-doc-{}", std::process::id()));
/// let (mut world, _) = scene::seed(32, 16, &SceneOptions::default()).unwrap();
/// let mut fb = Framebuffer::new(64, 48).unwrap();
/// Renderer::new().render(&mut world, &mut fb).unwrap();
///
/// let golden = Golden::new(dir.join("seed.png"));
/// // First run: no reference; blessing writes it.
/// assert!(matches!(golden.clone().bless(Bless::Missing).check(&fb), Ok(Outcome::Blessed(_))));
/// // Later runs compare with it.
/// assert!(matches!(golden.check(&fb), Ok(Outcome::Matched(f)) if f.identical()));
/// // A change fails, naming the images written beside the reference.
/// world.spawn((Light::directional(Vec3::X),));
/// Renderer::new().render(&mut world, &mut fb).unwrap();
/// let failure = golden.check(&fb).unwrap_err();
/// assert!(failure.diff_path().unwrap().ends_with("seed.diff.png"));
/// assert!(failure.to_string().contains("does not match"));
/// # std::fs::remove_dir_all(&dir).ok();
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Golden {
    reference: PathBuf,
    tolerance: Tolerance,
    bless: Option<Bless>,
}

impl Golden {
    /// A check against the PNG at `reference`, bit for bit ([`Tolerance::exact`]), blessing
    /// as the environment says.
    pub fn new(reference: impl AsRef<Path>) -> Golden {
        Golden {
            reference: reference.as_ref().to_path_buf(),
            tolerance: Tolerance::exact(),
            bless: None,
        }
    }

    /// This check held to `tolerance`.
    pub fn tolerance(self, tolerance: Tolerance) -> Golden {
        Golden { tolerance, ..self }
    }

    /// This check blessing as `bless` says, whatever the environment (and `CI`) says.
    pub fn bless(self, bless: Bless) -> Golden {
        Golden {
            bless: Some(bless),
            ..self
        }
    }

    /// The reference's path.
    pub fn reference(&self) -> &Path {
        &self.reference
    }

    /// Where a failure writes the actual frame: `name.actual.png` beside `name.png`.
    pub fn actual_path(&self) -> PathBuf {
        sibling(&self.reference, "actual")
    }

    /// Where a failure writes the diff image: `name.diff.png`.
    pub fn diff_path(&self) -> PathBuf {
        sibling(&self.reference, "diff")
    }

    fn failure(&self, kind: FailureKind) -> Inner {
        Inner {
            kind,
            subject: self.reference.clone(),
            label: GOLDEN,
            figures: None,
            violations: Vec::new(),
            tolerance: self.tolerance,
            error: None,
            actual: None,
            expected: None,
            diff: None,
            notes: Vec::new(),
            hint: None,
        }
    }

    /// Compares `actual` with the reference (see [`Golden`]); blesses, or writes the
    /// artefacts of a failure.
    pub fn check(&self, actual: &Framebuffer) -> Result<Outcome, Failure> {
        self.check_inner(actual).map_err(|i| Failure(Box::new(i)))
    }

    #[allow(clippy::result_large_err)]
    fn check_inner(&self, actual: &Framebuffer) -> Result<Outcome, Inner> {
        let (bless, env_note) = match self.bless {
            Some(b) => (b, None),
            None => Bless::from_vars(
                std::env::var(BLESS_VAR).ok().as_deref(),
                std::env::var("CI").ok().as_deref(),
            ),
        };
        let clean = || {
            let _ = std::fs::remove_file(self.actual_path());
            let _ = std::fs::remove_file(self.diff_path());
        };
        let bless_now = |why: &str| -> Result<Outcome, Inner> {
            match write_reference(actual, &self.reference) {
                Ok(()) => {
                    clean();
                    eprintln!("phong-raster: blessed {} ({why})", self.reference.display());
                    Ok(Outcome::Blessed(self.reference.clone()))
                }
                Err(e) => {
                    let mut f = self.failure(FailureKind::Write);
                    f.error = Some(e);
                    Err(f)
                }
            }
        };
        let bless_hint =
            format!("to accept the actual frame as the reference: {BLESS_VAR}=1 cargo test (outside CI)");
        let mut failure = match load_png(&self.reference) {
            Ok(reference) => match compare(actual, &reference, &self.tolerance) {
                Ok(figures) => {
                    let violations = self.tolerance.violations(&figures);
                    if violations.is_empty() {
                        clean();
                        return Ok(Outcome::Matched(figures));
                    }
                    if bless == Bless::All {
                        return bless_now(&format!("replaced: {}", violations.join("; ")));
                    }
                    let mut f = self.failure(FailureKind::Mismatch);
                    f.figures = Some(figures);
                    f.violations = violations;
                    let d = diff_image(actual, &reference, self.tolerance.background);
                    f.diff = write_artefact(&d, &self.diff_path(), false, &mut f.notes);
                    f.hint = Some(bless_hint);
                    f
                }
                Err(e) => {
                    if bless == Bless::All {
                        return bless_now(&format!("replaced: {e}"));
                    }
                    let mut f = self.failure(FailureKind::SizeMismatch);
                    f.error = Some(e);
                    let d = diff_image(actual, &reference, self.tolerance.background);
                    f.diff = write_artefact(&d, &self.diff_path(), false, &mut f.notes);
                    f.hint = Some(bless_hint);
                    f
                }
            },
            Err(e @ TestingError::Missing { .. }) => {
                if bless != Bless::Never {
                    return bless_now("it was missing");
                }
                let mut f = self.failure(FailureKind::Missing);
                f.error = Some(e);
                f.hint = Some(format!(
                    "to write it from the actual frame: {BLESS_VAR}=1 cargo test ({BLESS_VAR}=new: \
                     missing references only), then review and commit it"
                ));
                f
            }
            Err(e) => {
                if bless == Bless::All {
                    return bless_now(&format!("replaced: {e}"));
                }
                let mut f = self.failure(FailureKind::BadReference);
                f.error = Some(e);
                f.hint = Some(bless_hint);
                f
            }
        };
        failure.actual = write_artefact(actual, &self.actual_path(), false, &mut failure.notes);
        failure.notes.extend(env_note);
        Err(failure)
    }

    /// [`Golden::check`], panicking with the [`Failure`]'s message (the figures and the
    /// paths of the images written); returns what happened otherwise.
    #[track_caller]
    pub fn assert(&self, actual: &Framebuffer) -> Outcome {
        match self.check(actual) {
            Ok(outcome) => outcome,
            Err(failure) => panic!("{failure}"),
        }
    }
}

/// `Golden::new(reference).tolerance(*tolerance).assert(actual)`: the one-line golden test.
///
/// ```no_run
/// # use phong_raster::prelude::*;
/// # let fb = Framebuffer::new(4, 4).unwrap();
/// use phong_raster::testing::{assert_golden, Tolerance};
/// assert_golden(&fb, "tests/golden/ball.png", &Tolerance::exact());
/// ```
#[track_caller]
pub fn assert_golden(actual: &Framebuffer, reference: impl AsRef<Path>, tolerance: &Tolerance) -> Outcome {
    Golden::new(reference).tolerance(*tolerance).assert(actual)
}

/// Compares `actual` with the exact answer `exact` ([`compare_exact`]) held to `tolerance`.
/// On failure writes, at `artefacts` (say `target/failures/ball.png`, its directory made),
/// `ball.actual.png`, `ball.exact.png` (the exact image) and `ball.diff.png`, and names them
/// in the [`Failure`]; on success removes those an earlier failure left. Nothing is ever
/// blessed: the reference is the truth.
///
/// ```
/// use phong_raster::prelude::*;
/// use phong_raster::testing::{check_exact, ExactScene, Tolerance};
///
/// let (mut world, _) = scene::seed(16, 8, &SceneOptions::default()).unwrap();
/// let mut fb = Framebuffer::new(80, 60).unwrap();
/// Renderer::new().render(&mut world, &mut fb).unwrap();
/// let exact = ExactScene::from_world(&world, 80, 60).unwrap();
/// let at = std::env::temp_dir().join(format!("exact-doc-{}/coarse.png", std::process::id()));
/// // A 16x8 sphere is far from the truth...
/// let failure = check_exact(&fb, &exact, &Tolerance::new().rmse(0.5), &at).unwrap_err();
/// assert!(failure.expected_path().unwrap().ends_with("coarse.exact.png"));
/// // ...within a few steps of it.
/// assert!(check_exact(&fb, &exact, &Tolerance::new().rmse(8.0).iou(0.97).margin(1.0), &at).is_ok());
/// # std::fs::remove_dir_all(at.parent().unwrap()).ok();
/// ```
pub fn check_exact(
    actual: &Framebuffer,
    exact: &ExactScene,
    tolerance: &Tolerance,
    artefacts: impl AsRef<Path>,
) -> Result<Figures, Failure> {
    check_exact_inner(actual, exact, tolerance, artefacts.as_ref()).map_err(|i| Failure(Box::new(i)))
}

#[allow(clippy::result_large_err)]
fn check_exact_inner(
    actual: &Framebuffer,
    exact: &ExactScene,
    tolerance: &Tolerance,
    at: &Path,
) -> Result<Figures, Inner> {
    check_in_memory(
        actual,
        compare_exact(actual, exact, tolerance),
        tolerance,
        at,
        EXACT,
        || {
            let (pixels, _) = exact.image();
            Framebuffer::from_pixels(exact.width(), exact.height(), &pixels)
                .map(|fb| (fb, exact.background()))
        },
    )
}

/// The body of [`check_exact`] and [`check_frame`]: `figures` held to `tolerance`; on failure
/// the actual frame, the reference (made by `reference`, with its background) and the diff
/// written at `at`'s siblings `actual`, `exact` or `expected`, and `diff`.
#[allow(clippy::result_large_err)]
fn check_in_memory(
    actual: &Framebuffer,
    figures: Result<Figures, TestingError>,
    tolerance: &Tolerance,
    at: &Path,
    label: &'static str,
    reference: impl FnOnce() -> Result<(Framebuffer, u32), TestingError>,
) -> Result<Figures, Inner> {
    let name = if label == EXACT { "exact" } else { "expected" };
    let paths = [sibling(at, "actual"), sibling(at, name), sibling(at, "diff")];
    let mut f = Inner {
        kind: FailureKind::Mismatch,
        subject: at.to_path_buf(),
        label,
        figures: None,
        violations: Vec::new(),
        tolerance: *tolerance,
        error: None,
        actual: None,
        expected: None,
        diff: None,
        notes: Vec::new(),
        hint: None,
    };
    match figures {
        Ok(figures) => {
            let violations = tolerance.violations(&figures);
            if violations.is_empty() {
                for p in &paths {
                    let _ = std::fs::remove_file(p);
                }
                return Ok(figures);
            }
            f.figures = Some(figures);
            f.violations = violations;
        }
        Err(e) => {
            f.kind = FailureKind::SizeMismatch;
            f.error = Some(e);
        }
    }
    match reference() {
        Ok((image, background)) => {
            f.expected = write_artefact(&image, &paths[1], true, &mut f.notes);
            let d = diff_image(actual, &image, background);
            f.diff = write_artefact(&d, &paths[2], true, &mut f.notes);
        }
        Err(e) => f.notes.push(format!("no {name} image: {e}")),
    }
    f.actual = write_artefact(actual, &paths[0], true, &mut f.notes);
    Err(f)
}

/// Compares `actual` with a reference frame held in memory ([`compare`]: rendered another
/// way, or computed by the test) held to `tolerance`. On failure writes, at `artefacts` (say
/// `target/failures/threads.png`, its directory made), `threads.actual.png`,
/// `threads.expected.png` (the reference) and `threads.diff.png`, and names them in the
/// [`Failure`]; on success removes those an earlier failure left.
///
/// ```
/// use phong_raster::prelude::*;
/// use phong_raster::testing::{check_frame, Tolerance};
///
/// let (mut world, _) = scene::seed(32, 16, &SceneOptions::default()).unwrap();
/// let mut one = Framebuffer::new(80, 60).unwrap();
/// Renderer::new().render(&mut world, &mut one).unwrap();
/// let mut two = Framebuffer::new(80, 60).unwrap();
/// Renderer::builder().threads(2).build().unwrap().render(&mut world, &mut two).unwrap();
/// let at = std::env::temp_dir().join(format!("frame-doc-{}/threads.png", std::process::id()));
/// assert!(check_frame(&two, &one, &Tolerance::exact(), &at).unwrap().identical());
/// ```
pub fn check_frame(
    actual: &Framebuffer,
    reference: &Framebuffer,
    tolerance: &Tolerance,
    artefacts: impl AsRef<Path>,
) -> Result<Figures, Failure> {
    check_in_memory(
        actual,
        compare(actual, reference, tolerance),
        tolerance,
        artefacts.as_ref(),
        FRAME,
        || Ok((reference.clone(), tolerance.background)),
    )
    .map_err(|i| Failure(Box::new(i)))
}

/// [`check_frame`], panicking with the [`Failure`]'s message; returns the figures otherwise.
#[track_caller]
pub fn assert_frame(
    actual: &Framebuffer,
    reference: &Framebuffer,
    tolerance: &Tolerance,
    artefacts: impl AsRef<Path>,
) -> Figures {
    match check_frame(actual, reference, tolerance, artefacts) {
        Ok(figures) => figures,
        Err(failure) => panic!("{failure}"),
    }
}

/// [`check_exact`], panicking with the [`Failure`]'s message; returns the figures otherwise.
#[track_caller]
pub fn assert_exact(
    actual: &Framebuffer,
    exact: &ExactScene,
    tolerance: &Tolerance,
    artefacts: impl AsRef<Path>,
) -> Figures {
    match check_exact(actual, exact, tolerance, artefacts) {
        Ok(figures) => figures,
        Err(failure) => panic!("{failure}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn artefact_paths() {
        assert_eq!(
            sibling(Path::new("a/b/seed.png"), "diff"),
            Path::new("a/b/seed.diff.png")
        );
        assert_eq!(
            sibling(Path::new("a/seed.PNG"), "actual"),
            Path::new("a/seed.actual.png")
        );
        assert_eq!(
            sibling(Path::new("a/seed"), "actual"),
            Path::new("a/seed.actual.png")
        );
        assert_eq!(
            sibling(Path::new("a/seed.ref"), "actual"),
            Path::new("a/seed.ref.actual.png")
        );
        let f = fallback(Path::new("/x/tests golden/seed.actual.png"));
        assert!(f.starts_with(std::env::temp_dir().join("phong-raster-failures")));
        assert_eq!(f.file_name().unwrap(), "x_tests_golden_seed.actual.png");
    }
}
