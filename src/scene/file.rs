//! Scene files: a whole scene written down in TOML (feature `scene-file`).
//!
//! [`load`] reads a file and [`parse`] text in memory; both return a [`Scene`]: the
//! [`World`] (camera, lights, ambient, drawable entities), the background colour and
//! image size the file asks for, each entity's animation, warnings and a summary.
//!
//! ```toml
//! # Everything is optional but at least one [[entity]].
//! size = [640, 480]             # the image, [width, height] or "640x480"
//! antialiasing = 4              # samples per pixel: 1 (default), 4, 8 or 16
//! background = [0.05, 0.05, 0.1] # a colour: [r, g, b], a grey level, or "#RRGGBB"
//! ambient = 0.3                 # the ambient light (white 1 when absent)
//!
//! [camera]                      # absent: the seed's (orthographic 1.25, eye at z = 10)
//! fov = 45                      # perspective: degrees across the smaller image dimension
//! # half_extent = 1.25          # or orthographic: world units across half of it
//! eye = [0, 1, 6]               # placed by eye, target and up ...
//! target = [0, 0, 0]
//! up = [0, 1, 0]
//! # position = [0, 0, 10]       # ... or by position and rotation (degrees about X, Y, Z)
//! # rotation = [0, 0, 0]
//! near = 0.1
//! far = 100
//!
//! [[light]]                     # any number; none means only the ambient term shows
//! towards = [-1, 1, 1]          # a directional light: the direction towards it
//! color = [1, 1, 1]
//! intensity = 0.8
//!
//! [[light]]
//! position = [3, 4, 2]          # a point light (no fall-off)
//! intensity = 0.5
//!
//! [mesh.ball]                   # named meshes, loaded once however many entities use them
//! sphere = [64, 32]             # slices, stacks (or { slices = 64, stacks = 32 })
//!
//! [mesh.teapot]
//! obj = "models/teapot.obj"     # relative to this file
//! normalize = true              # scaled into the unit sphere (as --obj does)
//! mtl = true                    # the model's own materials (the default)
//!
//! [[entity]]
//! mesh = "ball"                 # a name from [mesh.*], or a table: { sphere = [32, 16] }
//! translation = [-1.5, 0, 0]
//! rotation = [20, 0, 0]         # degrees about X, then Y, then Z (world axes)
//! scale = 0.8                   # uniform, or [x, y, z]; each > 0
//! mode = "phong"                # flat, gouraud (the default) or phong
//! material = { color = "#ff8000", ka = 0.2, kd = 0.7, ks = 0.5, shininess = 32, specular = [1, 1, 1] }
//! spin = { axis = [0, 1, 0], rate = 90 }  # degrees per second about a model axis
//! grid = { count = [10, 1, 10], spacing = [0.5, 0, 0.5] }  # copies, centred on translation
//!
//! [budget]                      # an error budget (see `phong_raster::lod`): every sphere's
//! max_error = 0.5               # mode and tessellation chosen per frame, the interior RMSE
//! max_silhouette = 0.5          # in 8-bit steps and the silhouette in pixels; an entity's
//!                               # own `mode` stays fixed
//! ```
//!
//! **Materials.** An entity's `material` sets the fields it names on top of the default
//! material (the lecture's cyan, `ka 0.4`, `kd 0.6`, `ks 0.7`, `shininess 4`, white
//! highlights); on an OBJ model with `mtl = true` it sets them on top of each of the
//! model's own materials instead (see [`crate::obj::mtl_to_phong`]), so
//! `material = { ks = 0 }` takes the highlights off every part. A model is spawned as one
//! entity per material it uses.
//!
//! **Animation.** Frame `f` is the time `f / 60` s ([`FRAMES_PER_SECOND`]);
//! [`Scene::set_frame`] turns every entity with a `spin` to
//! `rotation · R(axis, rate · f / 60)`, computed in f64 from the file's numbers, so any
//! frame can be rendered on its own and the seed scene's file renders the seed's frame
//! `f` pixel for pixel. Each entity also carries a [`Spin`], so
//! [`Renderer::frame`](crate::Renderer::frame) animates it by elapsed time.
//!
//! **Errors.** Everything wrong with a file is a [`SceneFileError`] whose message starts
//! with `file:line:column:` and says what was expected: TOML syntax, an unknown key, a
//! wrong type, a number out of range (NaN, infinite, negative where it cannot be, a
//! non-positive scale), a missing or malformed OBJ or MTL file, a reference to an
//! undefined mesh, an empty scene, a camera inside a sphere, an image of zero area, a
//! scene too big to draw. What is merely doubtful is a [`SceneWarning`] in
//! [`Scene::warnings`] (the library prints nothing): a scene without lights, a named
//! mesh no entity uses, and the OBJ warnings ([`crate::obj::ObjWarning`]: a missing MTL
//! library, an unknown material).

use crate::components::{Ambient, Camera, Light, MeshRef, ShadingMode, Spin, Transform};
use crate::framebuffer::check_size;
use crate::mesh::{Mesh, MAX_SPHERE_VERTICES};
use crate::obj::{ObjError, ObjModel};
use crate::optics::Material;
use crate::render::RendererBuilder;
use crate::scene::MaterialOverride;
use glam::{DQuat, DVec3, Vec3};
use hecs::{Entity, World};
use serde::de::{self, Deserializer, MapAccess, SeqAccess, Visitor};
use serde::Deserialize;
use std::collections::{BTreeMap, HashMap};
use std::fmt;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use toml::Spanned;

/// Frames per second of a scene's animation: frame `f` is the time `f / 60` s (the seed
/// scene turns 3° a frame at 180° a second).
pub const FRAMES_PER_SECOND: f64 = 60.0;

/// The most drawable entities a scene may have (`grid`s included).
pub const MAX_ENTITIES: u64 = 2_000_000;

/// The most working memory the renderer may need for a scene's entities (its
/// per-entity caches, estimated from their meshes' vertex and triangle counts) before
/// [`load`] refuses the scene: 4 GiB.
pub const MAX_WORKING_BYTES: u64 = 4 << 30;

/// Estimated bytes of the renderer's per-entity cache: a fixed part, and parts per
/// vertex and per triangle of the entity's mesh (see [`MAX_WORKING_BYTES`]).
const CACHE_BYTES_ENTITY: u64 = 1024;
const CACHE_BYTES_VERTEX: u64 = 80;
const CACHE_BYTES_TRIANGLE: u64 = 40;

// ---------------------------------------------------------------------------------------
// Errors and warnings
// ---------------------------------------------------------------------------------------

/// Why a scene file cannot be loaded. Every message starts with the file's name and,
/// except when the file cannot be read at all, `:line:column:` (1-based, columns in
/// characters).
#[derive(Debug, thiserror::Error)]
pub enum SceneFileError {
    /// The file could not be read.
    #[error("{path}: cannot read the scene file: {source}")]
    Io {
        /// The file.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// The text is not a scene: TOML syntax, an unknown key, a value of the wrong type
    /// or out of range, a missing key.
    #[error("{path}:{line}:{column}: {message}")]
    Syntax {
        /// The file.
        path: String,
        /// Line of the offending text.
        line: usize,
        /// Column of the offending text.
        column: usize,
        /// What is wrong, and what was expected.
        message: String,
    },
    /// The file is valid TOML of the right shape, but the scene is unusable: an
    /// undefined mesh, an empty scene, a camera inside a sphere, conflicting keys.
    #[error("{path}:{line}:{column}: {message}")]
    Invalid {
        /// The file.
        path: String,
        /// Line of the offending key or table.
        line: usize,
        /// Its column.
        column: usize,
        /// What is wrong, and what was expected.
        message: String,
    },
    /// A mesh could not be made: a missing or malformed OBJ or MTL file (the inner error
    /// names that file and its line), or a sphere that cannot be tessellated.
    #[error("{path}:{line}:{column}: cannot load the mesh: {source}")]
    Mesh {
        /// The scene file.
        path: String,
        /// Line of the mesh's definition.
        line: usize,
        /// Its column.
        column: usize,
        /// Why the mesh could not be made.
        source: MeshLoadError,
    },
}

/// Why a scene's mesh could not be made.
#[derive(Debug, thiserror::Error)]
pub enum MeshLoadError {
    /// The OBJ (or one of its MTL libraries) is missing or malformed.
    #[error(transparent)]
    Obj(#[from] ObjError),
    /// The sphere cannot be tessellated.
    #[error(transparent)]
    Sphere(#[from] crate::mesh::MeshError),
}

impl SceneFileError {
    /// The line the error points at (`None` when the file could not be read).
    pub fn line(&self) -> Option<usize> {
        match self {
            SceneFileError::Io { .. } => None,
            SceneFileError::Syntax { line, .. }
            | SceneFileError::Invalid { line, .. }
            | SceneFileError::Mesh { line, .. } => Some(*line),
        }
    }

    /// The column the error points at.
    pub fn column(&self) -> Option<usize> {
        match self {
            SceneFileError::Io { .. } => None,
            SceneFileError::Syntax { column, .. }
            | SceneFileError::Invalid { column, .. }
            | SceneFileError::Mesh { column, .. } => Some(*column),
        }
    }
}

/// Something doubtful in a scene that does not stop it loading. Displayed as
/// `file:line:column: message`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SceneWarning {
    /// The scene file.
    pub path: String,
    /// Line of what the warning is about.
    pub line: usize,
    /// Its column.
    pub column: usize,
    /// What is doubtful, and what is done.
    pub message: String,
}

impl fmt::Display for SceneWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}:{}: {}", self.path, self.line, self.column, self.message)
    }
}

/// Byte offsets to `line:column`.
struct Locator<'a> {
    text: &'a str,
    path: &'a str,
}

impl Locator<'_> {
    fn at(&self, offset: usize) -> (usize, usize) {
        let offset = offset.min(self.text.len());
        let offset = (0..=offset)
            .rev()
            .find(|&o| self.text.is_char_boundary(o))
            .unwrap_or(0);
        let before = &self.text[..offset];
        let line = before.matches('\n').count() + 1;
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        let column = before[line_start..].chars().count() + 1;
        (line, column)
    }

    fn invalid(&self, span: &Range<usize>, message: impl Into<String>) -> SceneFileError {
        let (line, column) = self.at(span.start);
        SceneFileError::Invalid {
            path: self.path.to_owned(),
            line,
            column,
            message: message.into(),
        }
    }

    fn warning(&self, span: &Range<usize>, message: impl Into<String>) -> SceneWarning {
        let (line, column) = self.at(span.start);
        SceneWarning {
            path: self.path.to_owned(),
            line,
            column,
            message: message.into(),
        }
    }
}

// ---------------------------------------------------------------------------------------
// Values that check themselves while they are read (so toml gives their position)
// ---------------------------------------------------------------------------------------

/// A number the way TOML writes it: an integer or a float.
struct NumberVisitor(&'static str);

impl Visitor<'_> for NumberVisitor {
    type Value = f64;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str(self.0)
    }
    fn visit_i64<E: de::Error>(self, v: i64) -> Result<f64, E> {
        Ok(v as f64)
    }
    fn visit_u64<E: de::Error>(self, v: u64) -> Result<f64, E> {
        Ok(v as f64)
    }
    fn visit_f64<E: de::Error>(self, v: f64) -> Result<f64, E> {
        Ok(v)
    }
}

fn number<'de, D: Deserializer<'de>>(d: D, expected: &'static str) -> Result<f64, D::Error> {
    d.deserialize_any(NumberVisitor(expected))
}

fn check<E: de::Error>(v: f64, ok: bool, expected: &str) -> Result<f64, E> {
    if ok {
        Ok(v)
    } else {
        Err(E::custom(format!("expected {expected}, found {}", show(v))))
    }
}

fn show(v: f64) -> String {
    if v.is_nan() {
        "nan".into()
    } else if v != 0.0 && v.is_finite() && !(1e-6..1e15).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

macro_rules! number_type {
    ($name:ident, $expected:literal, |$v:ident| $ok:expr) => {
        #[derive(Debug, Clone, Copy, PartialEq)]
        struct $name(f64);
        impl<'de> Deserialize<'de> for $name {
            fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                let $v = number(d, $expected)?;
                check($v, $ok, $expected).map($name)
            }
        }
    };
}

number_type!(Finite, "a finite number", |v| v.is_finite());
number_type!(NonNegative, "a finite number >= 0", |v| v.is_finite() && v >= 0.0);
number_type!(Positive, "a finite number > 0", |v| v.is_finite() && v > 0.0);
number_type!(
    FieldOfView,
    "a field of view in degrees, greater than 0 and less than 180",
    |v| v > 0.0 && v < 180.0
);

/// Three numbers `[x, y, z]` of one of the kinds above.
struct Triple<T>([T; 3]);

impl<'de, T: Deserialize<'de>> Deserialize<'de> for Triple<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V<T>(std::marker::PhantomData<T>);
        impl<'de, T: Deserialize<'de>> Visitor<'de> for V<T> {
            type Value = Triple<T>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("an array of three numbers [x, y, z]")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
                let mut out = Vec::with_capacity(3);
                while let Some(v) = seq.next_element::<T>()? {
                    out.push(v);
                    if out.len() > 3 {
                        return Err(de::Error::invalid_length(4, &self));
                    }
                }
                let n = out.len();
                out.try_into()
                    .map(Triple)
                    .map_err(|_| de::Error::invalid_length(n, &self))
            }
        }
        d.deserialize_seq(V(std::marker::PhantomData))
    }
}

type Vector = Triple<Finite>;

impl Vector {
    fn dvec(&self) -> DVec3 {
        DVec3::new(self.0[0].0, self.0[1].0, self.0[2].0)
    }
}

/// A colour: `[r, g, b]`, a grey level, or `"#RRGGBB"`; each channel finite and ≥ 0.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Color(Vec3);

impl<'de> Deserialize<'de> for Color {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        const EXPECTED: &str = "a colour: [r, g, b] or a grey level (numbers >= 0), or \"#RRGGBB\"";
        impl<'de> Visitor<'de> for V {
            type Value = Color;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str(EXPECTED)
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Color, E> {
                self.visit_f64(v as f64)
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Color, E> {
                self.visit_f64(v as f64)
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Color, E> {
                let v = check(v, v.is_finite() && v >= 0.0, EXPECTED)?;
                Ok(Color(Vec3::splat(v as f32)))
            }
            fn visit_str<E: de::Error>(self, s: &str) -> Result<Color, E> {
                let hex = s.strip_prefix('#').filter(|h| h.len() == 6 && h.is_ascii());
                match hex.and_then(|h| u32::from_str_radix(h, 16).ok()) {
                    Some(v) => {
                        let c = |k: u32| ((v >> k) & 0xFF) as f32 / 255.0;
                        Ok(Color(Vec3::new(c(16), c(8), c(0))))
                    }
                    None => Err(E::custom(format!("expected {EXPECTED}, found {s:?}"))),
                }
            }
            fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<Color, A::Error> {
                let t: Triple<NonNegative> =
                    Deserialize::deserialize(de::value::SeqAccessDeserializer::new(seq))?;
                Ok(Color(Vec3::new(
                    t.0[0].0 as f32,
                    t.0[1].0 as f32,
                    t.0[2].0 as f32,
                )))
            }
        }
        d.deserialize_any(V)
    }
}

/// A scale: one number (uniform) or `[x, y, z]`, each finite and > 0.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Scale(Vec3);

impl<'de> Deserialize<'de> for Scale {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        const EXPECTED: &str = "a scale: a number > 0 or [x, y, z] of numbers > 0 (a negative scale would mirror the model inside out)";
        impl<'de> Visitor<'de> for V {
            type Value = Scale;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str(EXPECTED)
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Scale, E> {
                self.visit_f64(v as f64)
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Scale, E> {
                self.visit_f64(v as f64)
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Scale, E> {
                let v = check(v, v.is_finite() && v > 0.0 && (v as f32) > 0.0, EXPECTED)?;
                Ok(Scale(Vec3::splat(v as f32)))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<Scale, A::Error> {
                let t: Triple<ScaleComponent> =
                    Deserialize::deserialize(de::value::SeqAccessDeserializer::new(seq))?;
                Ok(Scale(Vec3::new(t.0[0].0, t.0[1].0, t.0[2].0)))
            }
        }
        d.deserialize_any(V)
    }
}

struct ScaleComponent(f32);

impl<'de> Deserialize<'de> for ScaleComponent {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        const EXPECTED: &str = "a scale factor > 0 (a negative scale would mirror the model inside out)";
        let v = number(d, EXPECTED)?;
        let v = check(
            v,
            v.is_finite() && v > 0.0 && (v as f32) > 0.0 && (v as f32).is_finite(),
            EXPECTED,
        )?;
        Ok(ScaleComponent(v as f32))
    }
}

/// An image size: `[width, height]` or `"WxH"`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Size(u32, u32);

impl<'de> Deserialize<'de> for Size {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        const EXPECTED: &str = "an image size: [width, height] or \"WIDTHxHEIGHT\" (whole numbers of pixels)";
        impl<'de> Visitor<'de> for V {
            type Value = Size;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str(EXPECTED)
            }
            fn visit_str<E: de::Error>(self, s: &str) -> Result<Size, E> {
                let parsed = s
                    .split_once(['x', 'X'])
                    .and_then(|(w, h)| Some((w.trim().parse().ok()?, h.trim().parse().ok()?)));
                match parsed {
                    Some((w, h)) => Ok(Size(w, h)),
                    None => Err(E::custom(format!("expected {EXPECTED}, found {s:?}"))),
                }
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Size, A::Error> {
                let w: Option<u32> = seq.next_element()?;
                let h: Option<u32> = seq.next_element()?;
                match (w, h, seq.next_element::<de::IgnoredAny>()?) {
                    (Some(w), Some(h), None) => Ok(Size(w, h)),
                    _ => Err(de::Error::custom(format!("expected {EXPECTED}"))),
                }
            }
        }
        d.deserialize_any(V)
    }
}

/// A shading mode by name.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Mode(ShadingMode);

impl<'de> Deserialize<'de> for Mode {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        s.parse().map(Mode).map_err(|_| {
            de::Error::custom(format!(
                "expected a shading mode: \"flat\", \"gouraud\" or \"phong\", found {s:?}"
            ))
        })
    }
}

/// A sphere's tessellation: `[slices, stacks]` or `{ slices = .., stacks = .. }`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
struct Sphere {
    slices: u32,
    stacks: u32,
}

impl<'de> Deserialize<'de> for Sphere {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        const EXPECTED: &str = "a sphere's tessellation: [slices, stacks] or { slices = .., stacks = .. }";
        fn checked<E: de::Error>(slices: u32, stacks: u32) -> Result<Sphere, E> {
            if slices < 3 || stacks < 2 {
                return Err(E::custom(format!(
                    "expected at least 3 slices and 2 stacks, found {slices} slices and {stacks} stacks"
                )));
            }
            if u64::from(slices) * u64::from(stacks - 1) + 2 > MAX_SPHERE_VERTICES {
                return Err(E::custom(format!(
                    "a {slices}x{stacks} sphere would have more than {MAX_SPHERE_VERTICES} vertices"
                )));
            }
            Ok(Sphere { slices, stacks })
        }
        impl<'de> Visitor<'de> for V {
            type Value = Sphere;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str(EXPECTED)
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Sphere, A::Error> {
                let slices: Option<u32> = seq.next_element()?;
                let stacks: Option<u32> = seq.next_element()?;
                match (slices, stacks, seq.next_element::<de::IgnoredAny>()?) {
                    (Some(s), Some(t), None) => checked(s, t),
                    _ => Err(de::Error::custom(format!("expected {EXPECTED}"))),
                }
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<Sphere, A::Error> {
                #[derive(Deserialize)]
                #[serde(deny_unknown_fields)]
                struct Table {
                    slices: u32,
                    stacks: u32,
                }
                let t = Table::deserialize(de::value::MapAccessDeserializer::new(map))?;
                checked(t.slices, t.stacks)
            }
        }
        d.deserialize_any(V)
    }
}

// ---------------------------------------------------------------------------------------
// The file's shape
// ---------------------------------------------------------------------------------------

#[derive(Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a scene: a TOML table of `size`, `antialiasing`, `background`, `ambient`, `[camera]`, `[[light]]`, `[mesh.NAME]`, `[[entity]]` and `[budget]`"
)]
struct RawScene {
    size: Option<Spanned<Size>>,
    antialiasing: Option<Spanned<u32>>,
    background: Option<Color>,
    ambient: Option<Color>,
    camera: Option<Spanned<RawCamera>>,
    #[serde(default)]
    light: Vec<Spanned<RawLight>>,
    #[serde(default)]
    mesh: BTreeMap<Spanned<String>, Spanned<RawMesh>>,
    #[serde(default)]
    entity: Vec<Spanned<RawEntity>>,
    budget: Option<Spanned<RawBudget>>,
}

/// `[budget]`: the error budget (issue 13, [`crate::lod::apply_budget`]).
#[derive(Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a budget table: `max_error` (RMSE in 8-bit steps) and `max_silhouette` (pixels, default 0.5)"
)]
struct RawBudget {
    max_error: f32,
    max_silhouette: Option<f32>,
}

#[derive(Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a camera table: `fov` or `half_extent`, `eye`, `target`, `up` (or `position`, `rotation`), `near`, `far`"
)]
struct RawCamera {
    fov: Option<Spanned<FieldOfView>>,
    half_extent: Option<Spanned<Positive>>,
    eye: Option<Spanned<Vector>>,
    target: Option<Spanned<Vector>>,
    up: Option<Spanned<Vector>>,
    position: Option<Spanned<Vector>>,
    rotation: Option<Spanned<Vector>>,
    near: Option<Spanned<Positive>>,
    far: Option<Spanned<Positive>>,
}

#[derive(Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a light table: `towards` or `position`, `color`, `intensity`"
)]
struct RawLight {
    towards: Option<Spanned<Vector>>,
    position: Option<Spanned<Vector>>,
    color: Option<Color>,
    intensity: Option<NonNegative>,
}

#[derive(Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a mesh table: `sphere = [slices, stacks]` or `obj = \"file.obj\"` (with `normalize`, `mtl`)"
)]
struct RawMesh {
    sphere: Option<Spanned<Sphere>>,
    obj: Option<Spanned<String>>,
    normalize: Option<Spanned<bool>>,
    mtl: Option<Spanned<bool>>,
}

/// An entity's `mesh`: a name, or a mesh table.
enum MeshUse {
    Name(String),
    Inline(RawMesh),
}

impl<'de> Deserialize<'de> for MeshUse {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = MeshUse;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str(
                    "a mesh: the name of a [mesh.NAME] table, or a table such as { sphere = [64, 32] } or { obj = \"model.obj\" }",
                )
            }
            fn visit_str<E: de::Error>(self, s: &str) -> Result<MeshUse, E> {
                Ok(MeshUse::Name(s.to_owned()))
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<MeshUse, A::Error> {
                RawMesh::deserialize(de::value::MapAccessDeserializer::new(map)).map(MeshUse::Inline)
            }
        }
        d.deserialize_any(V)
    }
}

#[derive(Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "an entity table: `mesh`, `translation`, `rotation`, `scale`, `material`, `mode`, `spin`, `grid`, `texture`, `texture_filter`"
)]
struct RawEntity {
    mesh: Spanned<MeshUse>,
    /// A texture file (PNG or JPEG), relative to the scene file (issue 15).
    texture: Option<Spanned<String>>,
    /// `nearest`, `bilinear` (the default) or `trilinear`.
    texture_filter: Option<Spanned<String>>,
    translation: Option<Vector>,
    rotation: Option<Vector>,
    scale: Option<Scale>,
    material: Option<RawMaterial>,
    mode: Option<Mode>,
    spin: Option<RawSpin>,
    grid: Option<Spanned<RawGrid>>,
}

#[derive(Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a material table such as { color = [1, 0, 0], ka = 0.2, kd = 0.7, ks = 0.5, shininess = 32, specular = [1, 1, 1] }"
)]
struct RawMaterial {
    color: Option<Color>,
    ka: Option<NonNegative>,
    kd: Option<NonNegative>,
    ks: Option<NonNegative>,
    shininess: Option<NonNegative>,
    specular: Option<Color>,
}

impl RawMaterial {
    fn overrides(&self) -> MaterialOverride {
        let f = |v: Option<NonNegative>| v.map(|v| v.0 as f32);
        MaterialOverride {
            color: self.color.map(|c| c.0),
            ka: f(self.ka),
            kd: f(self.kd),
            ks: f(self.ks),
            shininess: f(self.shininess),
            specular: self.specular.map(|c| c.0),
        }
    }
}

#[derive(Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a spin table: { axis = [x, y, z], rate = degrees per second }"
)]
struct RawSpin {
    axis: Spanned<Vector>,
    rate: Finite,
}

#[derive(Deserialize)]
#[serde(
    deny_unknown_fields,
    expecting = "a grid table: { count = [nx, ny, nz], spacing = [dx, dy, dz] }"
)]
struct RawGrid {
    count: Triple<GridCount>,
    spacing: Vector,
}

struct GridCount(u32);

impl<'de> Deserialize<'de> for GridCount {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let n = u32::deserialize(d)?;
        if n == 0 {
            return Err(de::Error::custom("expected a count of at least 1, found 0"));
        }
        Ok(GridCount(n))
    }
}

// ---------------------------------------------------------------------------------------
// The loaded scene
// ---------------------------------------------------------------------------------------

/// One drawable entity of a scene and how it moves.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneEntity {
    /// The entity in [`Scene::world`].
    pub entity: Entity,
    /// Which `[[entity]]` table of the file it comes from (0-based).
    pub table: usize,
    /// The rotation the file gives, composed in f64.
    pub rotation: DQuat,
    /// Its spin: unit axis in model space and rate in degrees per second.
    pub spin: Option<(DVec3, f64)>,
    /// The tessellation `(slices, stacks)` when its mesh is a sphere of the file
    /// (`sphere = ...`).
    pub sphere: Option<(u32, u32)>,
}

/// Counts of what a scene holds.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SceneSummary {
    /// `[[entity]]` tables.
    pub tables: usize,
    /// Drawable entities in the world (a `grid` makes many of one table, a model with
    /// materials one per material).
    pub entities: usize,
    /// Distinct meshes loaded (each loaded once however many entities draw it).
    pub meshes: usize,
    /// Triangles of the distinct meshes (what is held in memory).
    pub mesh_triangles: usize,
    /// Triangles drawn a frame, over all entities (before culling).
    pub triangles: u64,
    /// Lights.
    pub lights: usize,
}

impl fmt::Display for SceneSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = |n: usize| if n == 1 { "" } else { "s" };
        write!(
            f,
            "{} entit{} from {} table{}, {} mesh{} ({} triangles), {} triangles a frame, {} light{}",
            self.entities,
            if self.entities == 1 { "y" } else { "ies" },
            self.tables,
            s(self.tables),
            self.meshes,
            if self.meshes == 1 { "" } else { "es" },
            self.mesh_triangles,
            self.triangles,
            self.lights,
            s(self.lights)
        )
    }
}

/// A scene loaded from a file: [`load`] or [`parse`].
pub struct Scene {
    /// The world: one [`Camera`], the [`Light`]s, an [`Ambient`] if the file gives one,
    /// and the drawable entities.
    pub world: World,
    /// The background colour (black when the file gives none).
    pub background: Vec3,
    /// The image size the file asks for, if any.
    pub size: Option<(u32, u32)>,
    /// The samples per pixel the file asks for (`antialiasing = 4`), if any.
    pub antialiasing: Option<crate::Samples>,
    /// The camera as the file places it (also in the world).
    pub camera: Camera,
    /// Every drawable entity, in the order of the file.
    pub entities: Vec<SceneEntity>,
    /// What was doubtful, in the order met.
    pub warnings: Vec<SceneWarning>,
    /// Counts.
    pub summary: SceneSummary,
    /// A sphere enclosing every entity at frame 0 (world space): centre and radius.
    pub bounds: (DVec3, f64),
}

impl fmt::Debug for Scene {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Scene")
            .field("world", &format_args!("World({} entities)", self.world.len()))
            .field("background", &self.background)
            .field("size", &self.size)
            .field("camera", &self.camera)
            .field("summary", &self.summary)
            .field("warnings", &self.warnings)
            .finish_non_exhaustive()
    }
}

impl Scene {
    /// Turns every spinning entity to where it is at frame `frame` (the time
    /// `frame / 60` s): `rotation · R(axis, rate · frame / 60)`, composed in f64.
    pub fn set_frame(&mut self, frame: f64) {
        for e in &self.entities {
            let Some((axis, rate)) = e.spin else { continue };
            let angle = (rate * frame / FRAMES_PER_SECOND).to_radians();
            let q = (e.rotation * DQuat::from_axis_angle(axis, angle)).as_quat();
            if let Ok(mut t) = self.world.get::<&mut Transform>(e.entity) {
                t.rotation = q;
            }
        }
    }

    /// Gives every drawable entity the shading mode `mode`.
    pub fn set_mode(&mut self, mode: ShadingMode) {
        for e in &self.entities {
            if let Ok(mut m) = self.world.get::<&mut ShadingMode>(e.entity) {
                *m = mode;
            }
        }
    }

    /// Sets the fields of `overrides` on every entity's material.
    pub fn override_materials(&mut self, overrides: &MaterialOverride) {
        for e in &self.entities {
            if let Ok(mut m) = self.world.get::<&mut Material>(e.entity) {
                *m = overrides.apply(*m);
            }
        }
    }

    /// Draws every sphere of the file (`sphere = ...`) with one `slices × stacks` sphere
    /// instead (one mesh, shared).
    pub fn set_sphere_tessellation(
        &mut self,
        slices: u32,
        stacks: u32,
    ) -> Result<(), crate::mesh::MeshError> {
        let mesh = MeshRef::new(Mesh::uv_sphere(slices, stacks)?);
        // Textured spheres keep their texture coordinates (issue 15).
        let mut textured = None;
        for e in self.entities.iter_mut().filter(|e| e.sphere.is_some()) {
            if let Ok(mut m) = self.world.get::<&mut MeshRef>(e.entity) {
                *m = if m.0.uvs().is_some() {
                    match &textured {
                        Some(t) => MeshRef::clone(t),
                        None => textured
                            .insert(MeshRef::new(Mesh::uv_sphere_textured(slices, stacks)?))
                            .clone(),
                    }
                } else {
                    mesh.clone()
                };
                e.sphere = Some((slices, stacks));
            }
        }
        Ok(())
    }

    /// Replaces the world's camera (and [`Scene::camera`]) by `camera`.
    pub fn set_camera(&mut self, camera: Camera) {
        for c in self.world.query_mut::<&mut Camera>() {
            *c = camera;
        }
        self.camera = camera;
    }

    /// The first entity (an index into [`Scene::entities`]) whose sphere holds the
    /// camera's eye, at the current frame: the camera would see nothing of that sphere
    /// (its inside faces are back faces). [`load`] refuses such scenes; this is for a
    /// camera placed afterwards.
    pub fn camera_inside_sphere(&self) -> Option<usize> {
        let eye = self.camera.position;
        self.entities.iter().position(|e| {
            e.sphere.is_some()
                && self
                    .world
                    .get::<&Transform>(e.entity)
                    .is_ok_and(|t| inside_sphere(eye, &t))
        })
    }

    /// A renderer builder with the scene's background and anti-aliasing.
    pub fn renderer_builder(&self) -> RendererBuilder {
        crate::Renderer::builder()
            .background(self.background)
            .antialiasing(self.antialiasing.unwrap_or_default())
    }
}

impl Scene {
    /// The seed scene ([`crate::scene::seed`]) as a [`Scene`]: frame `f` of
    /// [`Scene::set_frame`] is the seed's frame `f`, pixel for pixel.
    pub fn seed(
        slices: u32,
        stacks: u32,
        opts: &crate::scene::SceneOptions,
    ) -> Result<Scene, crate::mesh::MeshError> {
        let mesh = Mesh::uv_sphere(slices, stacks)?;
        let mut scene = Scene::model(&ObjModel::from_mesh(mesh), opts, &MaterialOverride::default());
        for e in &mut scene.entities {
            e.sphere = Some((slices, stacks));
        }
        Ok(scene)
    }

    /// A model in the seed scene's place ([`crate::scene::obj_model`]) as a [`Scene`].
    pub fn model(model: &ObjModel, opts: &crate::scene::SceneOptions, overrides: &MaterialOverride) -> Scene {
        let (world, spawned) = crate::scene::obj_model(model, opts, overrides);
        let tilt = DQuat::from_rotation_x(crate::scene::SEED_TILT_DEG.to_radians());
        let rate = crate::scene::SEED_DEG_PER_FRAME * FRAMES_PER_SECOND;
        let entities = spawned
            .into_iter()
            .map(|entity| SceneEntity {
                entity,
                table: 0,
                rotation: tilt,
                spin: Some((DVec3::Y, rate)),
                sphere: None,
            })
            .collect::<Vec<_>>();
        let bounds = scene_bounds(&world);
        let summary = SceneSummary {
            tables: 1,
            entities: entities.len(),
            meshes: model.parts.len(),
            mesh_triangles: model.triangles(),
            triangles: model.triangles() as u64,
            lights: 1,
        };
        let mut scene = Scene {
            world,
            background: Vec3::ZERO,
            size: None,
            antialiasing: None,
            camera: crate::scene::seed_camera(),
            entities,
            warnings: Vec::new(),
            summary,
            bounds,
        };
        scene.set_frame(opts.frame);
        scene
    }
}

// ---------------------------------------------------------------------------------------
// Loading
// ---------------------------------------------------------------------------------------

/// Loads the scene file at `path`; OBJ paths in it are relative to its folder.
///
/// ```no_run
/// use phong_raster::prelude::*;
/// let mut scene = phong_raster::scene::file::load("assets/scenes/modes.toml")?;
/// for w in &scene.warnings {
///     eprintln!("warning: {w}");
/// }
/// let (w, h) = scene.size.unwrap_or((640, 480));
/// let mut fb = Framebuffer::new(w, h)?;
/// scene.renderer_builder().build()?.render(&mut scene.world, &mut fb)?;
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn load(path: impl AsRef<Path>) -> Result<Scene, SceneFileError> {
    let path = path.as_ref();
    let name = path.display().to_string();
    let bytes = crate::input_file::read(path).map_err(|source| SceneFileError::Io {
        path: name.clone(),
        source,
    })?;
    let text = match String::from_utf8(bytes) {
        Ok(t) => t,
        Err(e) => {
            let valid = e.utf8_error().valid_up_to();
            let bytes = e.into_bytes();
            let good = String::from_utf8_lossy(&bytes[..valid]).into_owned();
            let (line, column) = Locator {
                text: &good,
                path: &name,
            }
            .at(valid);
            return Err(SceneFileError::Syntax {
                path: name,
                line,
                column,
                message: format!("not UTF-8 text (bad byte at offset {valid}): expected a TOML scene file"),
            });
        }
    };
    parse(&text, &name, path.parent().unwrap_or(Path::new("")))
}

/// Parses scene text held in memory; `name` stands for the file in messages, and OBJ
/// paths are relative to `dir`.
///
/// ```
/// use phong_raster::scene::file::parse;
/// let text = "[[entity]]\nmesh = { sphere = [32, 16] }\nmode = \"phong\"\n";
/// let scene = parse(text, "ball.toml", ".".as_ref()).unwrap();
/// assert_eq!(scene.summary.entities, 1);
/// // No light: only the ambient term shows, which is worth a warning.
/// assert_eq!(scene.warnings[0].to_string(), "ball.toml:1:1: the scene has no lights: only the ambient term shows");
/// let e = parse("[[entity]]\nmesh = { sphere = [32, 16] }\nscale = -1\n", "bad.toml", ".".as_ref()).unwrap_err();
/// assert!(e.to_string().starts_with("bad.toml:3:9: expected a scale: a number > 0"), "{e}");
/// ```
pub fn parse(text: &str, name: &str, dir: &Path) -> Result<Scene, SceneFileError> {
    let loc = Locator { text, path: name };
    let raw: RawScene = toml::from_str(text).map_err(|e| {
        let (line, column) = loc.at(e.span().map_or(0, |s| s.start));
        SceneFileError::Syntax {
            path: name.to_owned(),
            line,
            column,
            message: tidy(e.message()),
        }
    })?;
    Builder {
        loc: &loc,
        dir,
        warnings: Vec::new(),
        meshes: HashMap::new(),
    }
    .build(raw)
}

/// toml's message on one line, without its "expected nothing".
fn tidy(message: &str) -> String {
    let m = message.trim().replace('\n', "; ");
    m.strip_suffix(", expected nothing")
        .map(str::to_owned)
        .unwrap_or(m)
}

/// A loaded mesh: the model (a sphere is a model of one part without a material).
struct Loaded {
    model: Arc<ObjModel>,
    sphere: Option<(u32, u32)>,
}

#[derive(Clone, PartialEq, Eq, Hash)]
enum MeshKey {
    Sphere(Sphere),
    Obj {
        path: PathBuf,
        normalize: bool,
        mtl: bool,
    },
}

struct Builder<'a> {
    loc: &'a Locator<'a>,
    dir: &'a Path,
    warnings: Vec<SceneWarning>,
    meshes: HashMap<MeshKey, Loaded>,
}

impl Builder<'_> {
    fn build(mut self, raw: RawScene) -> Result<Scene, SceneFileError> {
        let loc = self.loc;
        let size = match &raw.size {
            Some(s) => {
                let Size(w, h) = *s.get_ref();
                check_size(w, h).map_err(|e| loc.invalid(&s.span(), e.to_string()))?;
                Some((w, h))
            }
            None => None,
        };
        let antialiasing = match &raw.antialiasing {
            Some(n) => Some(
                crate::Samples::try_from(*n.get_ref()).map_err(|e| loc.invalid(&n.span(), e.to_string()))?,
            ),
            None => None,
        };
        let camera = match &raw.camera {
            Some(c) => camera(loc, c)?,
            None => crate::scene::seed_camera(),
        };
        let mut world = World::new();
        world.spawn((camera,));
        if let Some(a) = raw.ambient {
            world.spawn((Ambient(a.0),));
        }
        for l in &raw.light {
            world.spawn((light(loc, l)?,));
        }
        if raw.light.is_empty() {
            self.warnings
                .push(loc.warning(&(0..0), "the scene has no lights: only the ambient term shows"));
        }
        if raw.entity.is_empty() {
            return Err(loc.invalid(
                &(0..0),
                "the scene has no entities: expected at least one [[entity]] table with a mesh",
            ));
        }

        // Count the entities before making any: a grid can ask for billions.
        let mut count: u64 = 0;
        for e in &raw.entity {
            count = count.saturating_add(grid_count(e.get_ref()));
            if count > MAX_ENTITIES {
                return Err(loc.invalid(
                    &e.get_ref().grid.as_ref().map_or(e.span(), |g| g.span()),
                    format!("the scene has more than {MAX_ENTITIES} drawable entities (counting each grid's copies): expected fewer"),
                ));
            }
        }

        let names: HashMap<&str, &Spanned<RawMesh>> =
            raw.mesh.iter().map(|(k, v)| (k.get_ref().as_str(), v)).collect();
        let mut used_names: Vec<&str> = Vec::new();
        let mut entities = Vec::new();
        let mut working: u64 = 0;
        let mut triangles: u64 = 0;
        let eye = camera.position;
        let mut fixed_modes = Vec::new();
        let mut textures = super::file_texture::Textures::default();
        for (table, e) in raw.entity.iter().enumerate() {
            let first_spawned = entities.len();
            let span = e.span();
            let e = e.get_ref();
            let mesh_span = e.mesh.span();
            let key_source = match e.mesh.get_ref() {
                MeshUse::Name(n) => {
                    let Some(m) = names.get(n.as_str()) else {
                        let defined: Vec<&str> = names.keys().copied().collect();
                        let mut defined = defined;
                        defined.sort_unstable();
                        return Err(loc.invalid(
                            &mesh_span,
                            if defined.is_empty() {
                                format!("no mesh is called {n:?}: expected the name of a [mesh.NAME] table (there are none), or a table such as {{ sphere = [64, 32] }}")
                            } else {
                                format!("no mesh is called {n:?}: expected one of {}", defined.iter().map(|d| format!("{d:?}")).collect::<Vec<_>>().join(", "))
                            },
                        ));
                    };
                    if !used_names.contains(&n.as_str()) {
                        used_names.push(n.as_str());
                    }
                    (m.get_ref(), m.span())
                }
                MeshUse::Inline(m) => (m, mesh_span.clone()),
            };
            let key = self.load_mesh(key_source.0, &key_source.1)?;
            let loaded = &self.meshes[&key];
            let model = loaded.model.clone();
            let sphere = loaded.sphere;

            let degrees = e.rotation.as_ref().map_or(DVec3::ZERO, Vector::dvec);
            let rotation = euler_degrees(degrees);
            let scale = e.scale.map_or(Vec3::ONE, |s| s.0);
            let mode = e.mode.map_or(ShadingMode::default(), |m| m.0);
            let overrides = e
                .material
                .as_ref()
                .map(RawMaterial::overrides)
                .unwrap_or_default();
            let spin = match &e.spin {
                Some(s) => {
                    let axis = s.axis.get_ref().dvec();
                    let Some(axis) = axis.try_normalize() else {
                        return Err(loc.invalid(
                            &s.axis.span(),
                            "a spin axis must not be zero: expected a direction [x, y, z]",
                        ));
                    };
                    Some((axis, s.rate.0))
                }
                None => None,
            };
            let base = e.translation.as_ref().map_or(DVec3::ZERO, Vector::dvec);
            let per_copy = CACHE_BYTES_ENTITY
                + CACHE_BYTES_VERTEX * model.vertices() as u64
                + CACHE_BYTES_TRIANGLE * model.triangles() as u64
                + CACHE_BYTES_ENTITY * (model.parts.len() as u64 - 1);
            let copies = grid_count(e);
            working = working.saturating_add(per_copy.saturating_mul(copies));
            if working > MAX_WORKING_BYTES {
                return Err(loc.invalid(
                    &span,
                    format!(
                        "the scene is too big to draw: its entities would need about {:.1} GiB of the renderer's working memory (the limit is {} GiB): expected fewer entities or coarser meshes",
                        working as f64 / f64::from(1u32 << 30),
                        MAX_WORKING_BYTES >> 30
                    ),
                ));
            }
            triangles += model.triangles() as u64 * copies;
            for offset in grid_offsets(e) {
                let translation = base + offset;
                if !translation.is_finite() {
                    return Err(loc.invalid(
                        &span,
                        "the entity's position is not finite (translation and grid spacing too large)",
                    ));
                }
                let transform = Transform {
                    translation,
                    rotation: rotation.as_quat(),
                    scale,
                };
                if sphere.is_some() && inside_sphere(eye, &transform) {
                    return Err(loc.invalid(
                        &span,
                        format!(
                            "the camera (eye at [{}, {}, {}]) is inside this sphere, which would show nothing of it: expected the eye outside every sphere",
                            eye.x, eye.y, eye.z
                        ),
                    ));
                }
                let spin_component = spin.map(|(axis, rate)| Spin {
                    axis: axis.as_vec3(),
                    rate: rate.to_radians() as f32,
                });
                for entity in model.spawn(
                    &mut world,
                    transform,
                    mode,
                    spin_component,
                    Material::default(),
                    &overrides,
                ) {
                    if e.mode.is_some() {
                        fixed_modes.push((entity, mode));
                    }
                    entities.push(SceneEntity {
                        entity,
                        table,
                        rotation,
                        spin,
                        sphere,
                    });
                }
            }
            if let Some(file) = &e.texture {
                let filter = match &e.texture_filter {
                    Some(f) => f
                        .get_ref()
                        .parse()
                        .map_err(|m: String| loc.invalid(&f.span(), m))?,
                    None => crate::texture::Filter::default(),
                };
                let spawned: Vec<hecs::Entity> = entities[first_spawned..].iter().map(|s| s.entity).collect();
                let warnings = textures
                    .apply(&mut world, &spawned, sphere, self.dir, file.get_ref(), filter)
                    .map_err(|e| loc.invalid(&file.span(), e.to_string()))?;
                for w in warnings {
                    self.warnings.push(loc.warning(&file.span(), w));
                }
            }
        }
        for name in raw.mesh.keys() {
            if !used_names.contains(&name.get_ref().as_str()) {
                self.warnings.push(loc.warning(
                    &name.span(),
                    format!(
                        "mesh {:?} is defined but no entity uses it; it is not loaded",
                        name.get_ref()
                    ),
                ));
            }
        }
        if let Some(b) = &raw.budget {
            let r = b.get_ref();
            let budget = crate::budget::Budget::new(
                r.max_error,
                r.max_silhouette
                    .unwrap_or(crate::budget::Budget::DEFAULT_SILHOUETTE),
            )
            .map_err(|err| loc.invalid(&b.span(), err.to_string()))?;
            crate::lod::apply_budget(&mut world, budget);
            // A mode the file gives an entity wins over the budget's choice.
            for (entity, mode) in fixed_modes {
                if let Ok(mut d) = world.get::<&mut crate::lod::Detail>(entity) {
                    *d = crate::lod::Detail::new(d.levels().clone()).with_mode(mode);
                }
            }
        }
        let bounds = scene_bounds(&world);
        let summary = SceneSummary {
            tables: raw.entity.len(),
            entities: entities.len(),
            meshes: self.meshes.len(),
            mesh_triangles: self.meshes.values().map(|m| m.model.triangles()).sum(),
            triangles,
            lights: raw.light.len(),
        };
        Ok(Scene {
            world,
            background: raw.background.map_or(Vec3::ZERO, |c| c.0),
            size,
            antialiasing,
            camera,
            entities,
            warnings: self.warnings,
            summary,
            bounds,
        })
    }

    /// Loads the mesh `m` (defined at `span`) unless an equal one is loaded; its key.
    fn load_mesh(&mut self, m: &RawMesh, span: &Range<usize>) -> Result<MeshKey, SceneFileError> {
        let loc = self.loc;
        let mesh_error = |span: &Range<usize>, source: MeshLoadError| {
            let (line, column) = loc.at(span.start);
            SceneFileError::Mesh {
                path: loc.path.to_owned(),
                line,
                column,
                source,
            }
        };
        let (key, at) = match (&m.sphere, &m.obj) {
            (Some(_), Some(obj)) => {
                return Err(loc.invalid(
                    &obj.span(),
                    "a mesh is either a sphere or an obj: expected only one of `sphere` and `obj`",
                ))
            }
            (None, None) => {
                return Err(loc.invalid(
                    span,
                    "a mesh needs `sphere = [slices, stacks]` or `obj = \"file.obj\"`",
                ))
            }
            (Some(s), None) => {
                for (key, v) in [("normalize", &m.normalize), ("mtl", &m.mtl)] {
                    if let Some(v) = v {
                        return Err(loc.invalid(
                            &v.span(),
                            format!("`{key}` is for obj meshes only: expected no `{key}` on a sphere"),
                        ));
                    }
                }
                (MeshKey::Sphere(*s.get_ref()), s.span())
            }
            (None, Some(obj)) => {
                let path = self.dir.join(obj.get_ref());
                let canonical = std::fs::canonicalize(&path).map_err(|source| {
                    mesh_error(
                        &obj.span(),
                        MeshLoadError::Obj(ObjError::Io {
                            path: path.display().to_string(),
                            source,
                        }),
                    )
                })?;
                (
                    MeshKey::Obj {
                        path: canonical,
                        normalize: m.normalize.as_ref().is_some_and(|v| *v.get_ref()),
                        mtl: m.mtl.as_ref().is_none_or(|v| *v.get_ref()),
                    },
                    obj.span(),
                )
            }
        };
        if self.meshes.contains_key(&key) {
            return Ok(key);
        }
        let loaded = match &key {
            MeshKey::Sphere(s) => {
                let mesh = Mesh::uv_sphere(s.slices, s.stacks).map_err(|e| mesh_error(&at, e.into()))?;
                Loaded {
                    model: Arc::new(ObjModel::from_mesh(mesh)),
                    sphere: Some((s.slices, s.stacks)),
                }
            }
            MeshKey::Obj { normalize, mtl, .. } => {
                let shown = self
                    .dir
                    .join(m.obj.as_ref().map(|o| o.get_ref().as_str()).unwrap_or_default());
                let mut model = if *mtl {
                    crate::obj::load_obj_model(&shown)
                } else {
                    crate::obj::load_obj(&shown).map(ObjModel::from_mesh)
                }
                .map_err(|e| mesh_error(&at, e.into()))?;
                for w in &model.warnings {
                    self.warnings.push(loc.warning(&at, w.to_string()));
                }
                if *normalize {
                    model = model.normalized();
                }
                // Drawn faster, and the same picture (`Mesh::spatially_ordered`).
                model = model.spatially_ordered();
                Loaded {
                    model: Arc::new(model),
                    sphere: None,
                }
            }
        };
        self.meshes.insert(key.clone(), loaded);
        Ok(key)
    }
}

/// `Rz · Ry · Rx` of the angles in degrees: about X first, then Y, then Z (world axes).
fn euler_degrees(d: DVec3) -> DQuat {
    DQuat::from_rotation_z(d.z.to_radians())
        * DQuat::from_rotation_y(d.y.to_radians())
        * DQuat::from_rotation_x(d.x.to_radians())
}

fn camera(loc: &Locator, c: &Spanned<RawCamera>) -> Result<Camera, SceneFileError> {
    let span = c.span();
    let c = c.get_ref();
    let base = match (&c.fov, &c.half_extent) {
        (Some(_), Some(h)) => {
            return Err(loc.invalid(&h.span(), "a camera is either perspective (`fov`) or orthographic (`half_extent`): expected only one of them"))
        }
        (Some(f), None) => Camera::perspective(f.get_ref().0.to_radians() as f32),
        (None, Some(h)) => Camera::orthographic(h.get_ref().0 as f32),
        (None, None) => crate::scene::seed_camera(),
    };
    let look = [&c.eye, &c.target, &c.up].into_iter().flatten().next();
    let placed = [&c.position, &c.rotation].into_iter().flatten().next();
    let camera = match (look, placed) {
        (Some(_), Some(p)) => {
            return Err(loc.invalid(&p.span(), "a camera is placed either by eye, target and up or by position and rotation: expected only one of the two ways"))
        }
        (_, Some(_)) => {
            let position = c.position.as_ref().map_or(base.position, |p| p.get_ref().dvec());
            let rotation = c.rotation.as_ref().map_or(DQuat::IDENTITY, |r| euler_degrees(r.get_ref().dvec()));
            Camera {
                position,
                rotation,
                ..base
            }
        }
        _ => {
            let eye = c.eye.as_ref().map_or(base.position, |p| p.get_ref().dvec());
            let target = c.target.as_ref().map_or(DVec3::ZERO, |p| p.get_ref().dvec());
            let up = c.up.as_ref().map_or(DVec3::Y, |p| p.get_ref().dvec());
            let forward = target - eye;
            if !(forward.length() > 0.0) || !forward.is_finite() {
                let at = c.target.as_ref().or(c.eye.as_ref()).map_or(span.clone(), |t| t.span());
                return Err(loc.invalid(&at, "the camera's target is at its eye: expected a target apart from the eye"));
            }
            let forward = forward.normalize();
            let up_ok = up.try_normalize().is_some_and(|u| forward.cross(u).length() > 1e-9);
            if !up_ok {
                let at = c.up.as_ref().map_or(span.clone(), |u| u.span());
                return Err(loc.invalid(&at, "the camera's up is zero or along the view direction: expected an up direction across it"));
            }
            if look.is_none() {
                base
            } else {
                base.look_at_with_up(eye, target, up.as_vec3())
            }
        }
    };
    let near = c.near.as_ref().map_or(camera.near as f64, |n| n.get_ref().0);
    let far = c.far.as_ref().map_or(camera.far as f64, |f| f.get_ref().0);
    let (near32, far32) = (near as f32, far as f32);
    if !(near32 > 0.0 && far32 > near32 && far32.is_finite()) {
        let at = c
            .far
            .as_ref()
            .or(c.near.as_ref())
            .map_or(span.clone(), |f| f.span());
        return Err(loc.invalid(
            &at,
            format!("expected 0 < near < far (as 32-bit numbers), found near {near} and far {far}"),
        ));
    }
    Ok(camera.with_depth(near32, far32))
}

fn light(loc: &Locator, l: &Spanned<RawLight>) -> Result<Light, SceneFileError> {
    let span = l.span();
    let l = l.get_ref();
    let base = match (&l.towards, &l.position) {
        (Some(_), Some(p)) => return Err(loc.invalid(
            &p.span(),
            "a light is either directional (`towards`) or a point (`position`): expected only one of them",
        )),
        (None, None) => {
            return Err(loc.invalid(
                &span,
                "a light needs `towards = [x, y, z]` (directional) or `position = [x, y, z]` (point)",
            ))
        }
        (Some(t), None) => {
            // Scaled before it is normalized: `[1e38, 1e38, 1e38]` and `[1e-30, 1e-30,
            // 0]` are directions, not zero.
            match crate::math::try_unit_f64(t.get_ref().dvec()) {
                Some(d) => Light::directional(d),
                None => return Err(loc.invalid(&t.span(), "a light's direction must not be zero: expected `towards = [x, y, z]`, the direction towards the light")),
            }
        }
        (None, Some(p)) => Light::point(p.get_ref().dvec()),
    };
    let mut light = base;
    if let Some(c) = l.color {
        light = light.with_color(c.0);
    }
    if let Some(i) = l.intensity {
        light = light.with_intensity(i.0 as f32);
    }
    Ok(light)
}

fn grid_count(e: &RawEntity) -> u64 {
    e.grid.as_ref().map_or(1, |g| {
        g.get_ref()
            .count
            .0
            .iter()
            .map(|c| u64::from(c.0))
            .fold(1u64, u64::saturating_mul)
    })
}

/// The offsets of a grid's copies, centred: `(i − (n − 1)/2) · spacing` per axis.
fn grid_offsets(e: &RawEntity) -> impl Iterator<Item = DVec3> + '_ {
    let (count, spacing) = match &e.grid {
        Some(g) => {
            let g = g.get_ref();
            ([g.count.0[0].0, g.count.0[1].0, g.count.0[2].0], g.spacing.dvec())
        }
        None => ([1, 1, 1], DVec3::ZERO),
    };
    let centre = |i: u32, n: u32| f64::from(i) - f64::from(n - 1) / 2.0;
    (0..count[2]).flat_map(move |k| {
        (0..count[1]).flat_map(move |j| {
            (0..count[0]).map(move |i| {
                DVec3::new(
                    centre(i, count[0]) * spacing.x,
                    centre(j, count[1]) * spacing.y,
                    centre(k, count[2]) * spacing.z,
                )
            })
        })
    })
}

/// Whether `eye` is inside the unit sphere placed by `t` (an ellipsoid when the scale is
/// not uniform).
fn inside_sphere(eye: DVec3, t: &Transform) -> bool {
    let local = t.rotation.as_dquat().inverse() * (eye - t.translation);
    let p = local / t.scale.as_dvec3();
    p.length_squared() < 1.0
}

/// A sphere around every drawable entity's bounding sphere at frame 0.
fn scene_bounds(world: &World) -> (DVec3, f64) {
    let spheres: Vec<(DVec3, f64)> = world
        .query::<(&MeshRef, &Transform)>()
        .iter()
        .map(|(m, t)| {
            let b = m.0.bounds();
            let centre = t.world_from_model().transform_point3(b.center.as_dvec3());
            let radius = f64::from(b.radius) * f64::from(t.scale.abs().max_element());
            (centre, radius)
        })
        .collect();
    if spheres.is_empty() {
        return (DVec3::ZERO, 1.0);
    }
    let (lo, hi) = spheres.iter().fold(
        (DVec3::splat(f64::MAX), DVec3::splat(f64::MIN)),
        |(lo, hi), (c, r)| (lo.min(*c - *r), hi.max(*c + *r)),
    );
    let centre = (lo + hi) * 0.5;
    let radius = spheres
        .iter()
        .map(|(c, r)| (*c - centre).length() + r)
        .fold(0.0, f64::max);
    (centre, radius.max(1e-9))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The example of the module documentation is a valid scene (its `teapot` mesh is
    /// unused, so it is not loaded and the missing file is no error).
    #[test]
    fn the_documented_example_parses() {
        let source = include_str!("file.rs");
        let start = source.find("//! ```toml\n").unwrap() + "//! ```toml\n".len();
        let end = start + source[start..].find("//! ```\n").unwrap();
        let text: String = source[start..end]
            .lines()
            .map(|l| l.strip_prefix("//! ").or(l.strip_prefix("//!")).unwrap_or(l))
            .map(|l| format!("{l}\n"))
            .collect();
        let scene =
            parse(&text, "doc.toml", Path::new("/nonexistent")).unwrap_or_else(|e| panic!("{e}\n{text}"));
        assert_eq!(scene.summary.entities, 100, "the grid of 10 x 1 x 10");
        assert_eq!(scene.summary.lights, 2);
        assert_eq!(scene.size, Some((640, 480)));
        assert_eq!(scene.antialiasing, Some(crate::Samples::X4));
        let w: Vec<String> = scene.warnings.iter().map(|w| w.to_string()).collect();
        assert_eq!(w.len(), 1, "{w:?}");
        assert!(
            w[0].contains("mesh \"teapot\" is defined but no entity uses it"),
            "{w:?}"
        );
    }

    #[test]
    fn antialiasing_takes_a_supported_sample_count() {
        let scene = |aa: &str| {
            let text = format!("{aa}[[entity]]\nmesh = {{ sphere = [8, 4] }}\n");
            parse(&text, "aa.toml", Path::new("/nonexistent"))
        };
        assert_eq!(scene("").unwrap().antialiasing, None);
        assert_eq!(
            scene("antialiasing = 16\n").unwrap().antialiasing,
            Some(crate::Samples::X16)
        );
        let e = scene("antialiasing = 3\n").unwrap_err().to_string();
        assert!(e.contains("aa.toml:1:16") && e.contains("1, 4, 8 or 16"), "{e}");
    }

    #[test]
    fn positions_are_lines_and_columns_in_characters() {
        let text = "a = 1\n# é\nbé = [1, nan]\n";
        let loc = Locator { text, path: "x" };
        assert_eq!(loc.at(0), (1, 1));
        assert_eq!(loc.at(6), (2, 1));
        let nan = text.find("nan").unwrap();
        assert_eq!(loc.at(nan), (3, 10));
        assert_eq!(loc.at(text.len() + 10), (4, 1));
    }

    #[test]
    fn rotations_are_about_x_then_y_then_z() {
        let q = euler_degrees(DVec3::new(90.0, 90.0, 0.0));
        // +Y turned about X by 90 degrees is +Z, then about Y by 90 degrees is +X.
        assert!((q * DVec3::Y - DVec3::X).length() < 1e-12);
        let seed = crate::scene::seed_rotation(0.0);
        assert_eq!(euler_degrees(DVec3::new(20.0, 0.0, 0.0)).as_quat(), seed);
    }

    #[test]
    fn grids_are_centred_on_the_translation() {
        let text = "[[entity]]\nmesh = { sphere = [8, 4] }\ntranslation = [10, 0, 0]\n\
                    grid = { count = [3, 1, 2], spacing = [2, 5, 4] }\n";
        let scene = parse(text, "g.toml", Path::new(".")).unwrap();
        let mut xs: Vec<(f64, f64)> = scene
            .entities
            .iter()
            .map(|e| {
                let t = scene.world.get::<&Transform>(e.entity).unwrap();
                (t.translation.x, t.translation.z)
            })
            .collect();
        xs.sort_by(|a, b| a.partial_cmp(b).unwrap());
        assert_eq!(
            xs,
            [
                (8.0, -2.0),
                (8.0, 2.0),
                (10.0, -2.0),
                (10.0, 2.0),
                (12.0, -2.0),
                (12.0, 2.0)
            ]
        );
    }
}
