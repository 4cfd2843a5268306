//! Parser for Eric Haines' Neutral File Format (NFF), the format of the
//! Standard Procedural Databases (Haines 1987; `docs/design/nff-and-camera.md`).
//!
//! The file is read as a stream of white-space separated tokens, newlines
//! included (SPD writes on one line what the format describes on three), and
//! each token keeps its line and column. Every malformed input is a
//! [`ParseError`] shown as `FILE:LINE:COL: what was expected, what was found`;
//! the parser never panics and never allocates from a count it has not read
//! the data for.
//!
//! Invariants of the result: all numbers finite; every object valid (or, in
//! lenient mode, skipped with a warning naming its line); a camera present.

use super::{Camera, CameraError, Light, Material, Scene, View};
use crate::geometry::{Cone, ConeDefect, Polygon, PolygonDefect, Primitive, Sphere};
use crate::math::Vec3;
use std::fmt::Display;

/// What a token was expected to be: a phrase and one more word ("cone
/// base" and "x"), joined only when an error message is written, not for
/// every number read.
#[derive(Clone, Copy)]
struct Then<D>(D, &'static str);

impl<D: Display> Display for Then<D> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} {}", self.0, self.1)
    }
}

/// Largest vertex count accepted for one polygon.
pub const MAX_VERTICES: u64 = 1 << 20;
/// Largest image side accepted in a `resolution` field (the same cap as
/// the command line's, [`crate::limits::MAX_SIDE`]).
pub const MAX_RESOLUTION: u64 = crate::limits::MAX_SIDE as u64;
/// Largest magnitude of any number in a scene: far beyond any scene's
/// scale, and small enough that squares and products of coordinates (the
/// scene's diagonal, a sphere's quadratic) stay finite.
pub const MAX_MAGNITUDE: f64 = 1e150;
/// Smallest magnitude of a sphere's radius, and of the larger of a cone's
/// two: its square, in the intersection test's quadratic, stays a normal
/// number. Below it the quadratic loses its precision and every method,
/// brute force included, would hit such an object where it is not (the
/// messages in [`parse`] name this value).
pub const MIN_RADIUS: f64 = 1e-150;
/// The longest part of a token an error message shows.
const SHOWN_TOKEN: usize = 40;

/// A token as error messages show it: whole, or its first
/// [`SHOWN_TOKEN`] bytes and its length (tokens are printable ASCII).
fn shown(text: &str) -> String {
    match text.get(..SHOWN_TOKEN) {
        Some(start) if text.len() > SHOWN_TOKEN => {
            format!("{start}... ({} bytes)", text.len())
        }
        _ => text.to_string(),
    }
}

/// How strict the parser is.
#[derive(Clone, Debug, Default)]
pub struct ParseOptions {
    /// Skip degenerate objects with a warning instead of failing.
    pub lenient: bool,
}

/// What went wrong, and where.
#[derive(Debug, thiserror::Error)]
#[error("{file}:{line}:{column}: {kind}")]
pub struct ParseError {
    pub file: String,
    pub line: usize,
    pub column: usize,
    pub kind: ParseErrorKind,
}

/// The kinds of malformed input.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ParseErrorKind {
    #[error("expected {expected}, found end of file")]
    UnexpectedEnd { expected: String },
    #[error("expected {expected}, found '{found}'")]
    NotANumber { expected: String, found: String },
    #[error("expected {expected} as a finite number, found '{found}'")]
    NotFinite { expected: String, found: String },
    #[error("expected {expected} of magnitude at most {max:e}, found '{found}'")]
    TooLarge {
        expected: String,
        found: String,
        max: f64,
    },
    #[error("expected {expected} as a whole number, found '{found}'")]
    NotAnInteger { expected: String, found: String },
    #[error("expected a keyword (v, b, l, f, c, s, p, pp or #), found unknown keyword '{0}'")]
    UnknownKeyword(String),
    #[error("expected a keyword (v, b, l, f, c, s, p, pp or #), found extra field '{0}'")]
    ExtraField(String),
    #[error("expected a vertex count from 3 to {max}, found '{found}'")]
    BadVertexCount { found: String, max: u64 },
    #[error("expected a resolution from 1 to {max}, found '{found}'")]
    BadResolution { found: String, max: u64 },
    #[error("expected NFF text, found binary data (byte 0x{0:02x})")]
    Binary(u8),
    #[error("expected the camera field '{0}' once, found it twice")]
    DuplicateCameraField(&'static str),
    #[error("expected the camera field '{0}' in this 'v' entity, found it missing")]
    MissingCameraField(&'static str),
    #[error("expected the camera ('v') before any object, found it after one")]
    CameraAfterObjects,
    #[error("expected one camera ('v'), found a second one")]
    SecondCamera,
    #[error("expected a camera ('v') in the file, found none")]
    NoCamera,
    #[error("{0}")]
    Camera(CameraError),
    #[error("expected a non-degenerate {what}, found {defect}")]
    Degenerate {
        what: &'static str,
        defect: &'static str,
    },
}

/// Errors of loading a scene: from disk, or by name ([`super::Scene::open`]).
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error("{path}: cannot read the file: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    /// A FIFO, device, socket or directory where a scene file was expected.
    #[error("{path}: expected a regular file, found {what}")]
    NotAFile { path: String, what: &'static str },
    /// A file larger than [`crate::limits::MAX_SCENE_BYTES`].
    #[error(
        "{path}: the file has {bytes} bytes, more than the limit of {limit} bytes for a scene"
    )]
    TooLarge {
        path: String,
        bytes: u64,
        limit: u64,
    },
    #[error(transparent)]
    Parse(#[from] ParseError),
    /// A generated scene's `NAME:SEED` whose seed is not a number.
    #[error("{0}")]
    Seed(String),
    /// A name that is no generated scene, no file and no `scenes/NAME.nff`.
    #[error("{spec}: no such scene: expected a generated scene ({generators}), an NFF file or the name of one in {dir}/")]
    NotFound {
        spec: String,
        generators: String,
        dir: &'static str,
    },
}

#[derive(Clone, Copy, Debug)]
struct Token<'a> {
    text: &'a str,
    line: usize,
    column: usize,
}

/// Splits the input into tokens, dropping `#` comments (a `#` token to the end
/// of its line). Non-text bytes outside comments are an error.
struct Tokenizer<'a> {
    bytes: &'a [u8],
    /// The same input as text, when all of it is UTF-8 (it may not be
    /// inside comments): tokens are then sliced from it, not checked one by
    /// one.
    text: Option<&'a str>,
    pos: usize,
    line: usize,
    line_start: usize,
}

impl<'a> Tokenizer<'a> {
    fn new(bytes: &'a [u8]) -> Tokenizer<'a> {
        Tokenizer {
            bytes,
            text: std::str::from_utf8(bytes).ok(),
            pos: 0,
            line: 1,
            line_start: 0,
        }
    }

    fn column(&self) -> usize {
        self.pos - self.line_start + 1
    }

    /// The next token, `Ok(None)` at the end, or the position of a bad byte.
    fn next(&mut self) -> std::result::Result<Option<Token<'a>>, (usize, usize, u8)> {
        loop {
            let Some(&byte) = self.bytes.get(self.pos) else {
                return Ok(None);
            };
            match byte {
                b'\n' => {
                    self.pos += 1;
                    self.line += 1;
                    self.line_start = self.pos;
                }
                b' ' | b'\t' | b'\r' | 0x0c | 0x0b => self.pos += 1,
                b'#' => {
                    while self.bytes.get(self.pos).is_some_and(|&b| b != b'\n') {
                        self.pos += 1;
                    }
                }
                0x21..=0x7e => {
                    let (line, column, start) = (self.line, self.column(), self.pos);
                    while self
                        .bytes
                        .get(self.pos)
                        .is_some_and(|b| (0x21..=0x7e).contains(b))
                    {
                        self.pos += 1;
                    }
                    // Only printable ASCII reached here, so this is valid
                    // UTF-8, and both ends are character boundaries.
                    let text = match self.text {
                        Some(all) => &all[start..self.pos],
                        None => std::str::from_utf8(&self.bytes[start..self.pos]).unwrap_or(""),
                    };
                    return Ok(Some(Token { text, line, column }));
                }
                other => return Err((self.line, self.column(), other)),
            }
        }
    }
}

struct Parser<'a> {
    tokens: Tokenizer<'a>,
    peeked: Option<Token<'a>>,
    file: &'a str,
    options: &'a ParseOptions,
    /// Position of the end of input, for errors at the end.
    end: (usize, usize),
}

type Result<T> = std::result::Result<T, ParseError>;

impl<'a> Parser<'a> {
    fn error_at(&self, line: usize, column: usize, kind: ParseErrorKind) -> ParseError {
        ParseError {
            file: self.file.to_string(),
            line,
            column,
            kind,
        }
    }

    fn error(&self, token: &Token, kind: ParseErrorKind) -> ParseError {
        self.error_at(token.line, token.column, kind)
    }

    fn fetch(&mut self) -> Result<Option<Token<'a>>> {
        match self.tokens.next() {
            Ok(Some(t)) => Ok(Some(t)),
            Ok(None) => {
                self.end = (self.tokens.line, self.tokens.column());
                Ok(None)
            }
            Err((line, column, byte)) => {
                Err(self.error_at(line, column, ParseErrorKind::Binary(byte)))
            }
        }
    }

    fn peek(&mut self) -> Result<Option<Token<'a>>> {
        if self.peeked.is_none() {
            self.peeked = self.fetch()?;
        }
        Ok(self.peeked)
    }

    fn next(&mut self) -> Result<Option<Token<'a>>> {
        match self.peeked.take() {
            Some(t) => Ok(Some(t)),
            None => self.fetch(),
        }
    }

    fn expect_token(&mut self, expected: impl Display) -> Result<Token<'a>> {
        match self.next()? {
            Some(t) => Ok(t),
            None => Err(self.error_at(
                self.end.0,
                self.end.1,
                ParseErrorKind::UnexpectedEnd {
                    expected: expected.to_string(),
                },
            )),
        }
    }

    fn number(&mut self, expected: impl Display + Copy) -> Result<f64> {
        let token = self.expect_token(expected)?;
        let value: f64 = token.text.parse().map_err(|_| {
            self.error(
                &token,
                ParseErrorKind::NotANumber {
                    expected: expected.to_string(),
                    found: shown(token.text),
                },
            )
        })?;
        if !value.is_finite() {
            return Err(self.error(
                &token,
                ParseErrorKind::NotFinite {
                    expected: expected.to_string(),
                    found: shown(token.text),
                },
            ));
        }
        if value.abs() > MAX_MAGNITUDE {
            return Err(self.error(
                &token,
                ParseErrorKind::TooLarge {
                    expected: expected.to_string(),
                    found: shown(token.text),
                    max: MAX_MAGNITUDE,
                },
            ));
        }
        Ok(value)
    }

    fn vec3(&mut self, expected: impl Display + Copy) -> Result<Vec3> {
        Ok(Vec3::new(
            self.number(Then(expected, "x"))?,
            self.number(Then(expected, "y"))?,
            self.number(Then(expected, "z"))?,
        ))
    }

    /// A whole number in `1..=max`; `bad` builds the error for out-of-range values.
    fn count(
        &mut self,
        expected: impl Display + Copy,
        min: u64,
        max: u64,
        bad: fn(String, u64) -> ParseErrorKind,
    ) -> Result<u64> {
        let token = self.expect_token(expected)?;
        let value: f64 = token.text.parse().map_err(|_| {
            self.error(
                &token,
                ParseErrorKind::NotANumber {
                    expected: expected.to_string(),
                    found: shown(token.text),
                },
            )
        })?;
        if value.fract() != 0.0 || !value.is_finite() {
            return Err(self.error(
                &token,
                ParseErrorKind::NotAnInteger {
                    expected: expected.to_string(),
                    found: shown(token.text),
                },
            ));
        }
        if value < min as f64 || value > max as f64 {
            return Err(self.error(&token, bad(shown(token.text), max)));
        }
        Ok(value as u64)
    }

    fn next_is_number(&mut self) -> Result<bool> {
        Ok(self.peek()?.is_some_and(|t| t.text.parse::<f64>().is_ok()))
    }
}

/// What the parser has gathered so far.
#[derive(Default)]
struct Builder {
    objects: Vec<Primitive>,
    object_material: Vec<u32>,
    materials: Vec<Material>,
    lights: Vec<(Vec3, Option<Vec3>)>,
    background: Vec3,
    view: Option<View>,
    warnings: Vec<String>,
}

/// Parses NFF text. `file` names the source in error messages.
pub fn parse(bytes: &[u8], file: &str, options: &ParseOptions) -> Result<Scene> {
    // A UTF-8 byte-order mark, as some editors write, is not part of the text.
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    let mut p = Parser {
        tokens: Tokenizer::new(bytes),
        peeked: None,
        file,
        options,
        end: (1, 1),
    };
    let mut b = Builder {
        materials: vec![Material::default()],
        ..Builder::default()
    };
    while let Some(token) = p.next()? {
        match token.text {
            "v" => {
                if b.view.is_some() {
                    return Err(p.error(&token, ParseErrorKind::SecondCamera));
                }
                if !b.objects.is_empty() {
                    return Err(p.error(&token, ParseErrorKind::CameraAfterObjects));
                }
                b.view = Some(parse_view(&mut p, &token)?);
            }
            "b" => b.background = p.vec3("background colour")?,
            "l" => {
                let position = p.vec3("light position")?;
                let colour = if p.next_is_number()? {
                    Some(p.vec3("light colour")?)
                } else {
                    None
                };
                b.lights.push((position, colour));
            }
            "f" => {
                let material = Material {
                    colour: p.vec3("material colour")?,
                    diffuse: p.number("diffuse weight Kd")?,
                    specular: p.number("specular weight Ks")?,
                    shine: p.number("Phong exponent Shine")?,
                    transmittance: p.number("transmittance T")?,
                    ior: p.number("index of refraction")?,
                };
                b.materials.push(material);
            }
            "s" => {
                let centre = p.vec3("sphere centre")?;
                let radius = p.number("sphere radius")?;
                let shape = if radius == 0.0 {
                    Err("zero radius")
                } else if radius.abs() < MIN_RADIUS {
                    Err("a radius of magnitude below 1e-150")
                } else {
                    Ok(Primitive::Sphere(Sphere::new(centre, radius)))
                };
                add_object(&p, &mut b, &token, "sphere", shape)?;
            }
            "c" => {
                let base = p.vec3("cone base")?;
                let base_radius = p.number("cone base radius")?;
                let apex = p.vec3("cone apex")?;
                let apex_radius = p.number("cone apex radius")?;
                let larger = base_radius.abs().max(apex_radius.abs());
                let shape = Cone::new(base, base_radius, apex, apex_radius)
                    .map_err(|d| match d {
                        ConeDefect::BaseIsApex => "base equal to apex",
                        ConeDefect::ZeroRadii => "both radii zero",
                        ConeDefect::MixedSigns => "radii of opposite signs",
                    })
                    .and_then(|cone| {
                        if larger < MIN_RADIUS {
                            Err("radii of magnitude below 1e-150")
                        } else {
                            Ok(Primitive::Cone(cone))
                        }
                    });
                add_object(&p, &mut b, &token, "cone", shape)?;
            }
            "p" | "pp" => {
                let patch = token.text == "pp";
                let what = if patch { "patch" } else { "polygon" };
                let n = p.count(Then(what, "vertex count"), 3, MAX_VERTICES, |found, max| {
                    ParseErrorKind::BadVertexCount { found, max }
                })?;
                // Grows with what is actually read, never from the count alone.
                let mut vertices = Vec::with_capacity(n.min(1024) as usize);
                let mut normals = Vec::with_capacity(if patch { n.min(1024) as usize } else { 0 });
                for _ in 0..n {
                    vertices.push(p.vec3(Then(what, "vertex"))?);
                    if patch {
                        normals.push(p.vec3("patch vertex normal")?);
                    }
                }
                let shape = Polygon::new(vertices, patch.then_some(normals))
                    .map(Primitive::Polygon)
                    .map_err(|d| match d {
                        PolygonDefect::ZeroArea => "zero area",
                        PolygonDefect::SelfIntersecting => {
                            "a self-intersecting outline whose loops cancel (zero net area)"
                        }
                        PolygonDefect::ZeroVertexNormal => "a zero vertex normal",
                    });
                add_object(&p, &mut b, &token, what, shape)?;
            }
            other if other.parse::<f64>().is_ok() => {
                return Err(p.error(&token, ParseErrorKind::ExtraField(shown(other))))
            }
            other => return Err(p.error(&token, ParseErrorKind::UnknownKeyword(shown(other)))),
        }
    }
    let Some(view) = b.view else {
        return Err(p.error_at(p.end.0, p.end.1, ParseErrorKind::NoCamera));
    };
    let default_intensity = 1.0 / (b.lights.len().max(1) as f64).sqrt();
    let lights = b
        .lights
        .into_iter()
        .map(|(position, colour)| Light {
            position,
            colour: colour.unwrap_or(Vec3::splat(default_intensity)),
        })
        .collect();
    let bounds = crate::geometry::bounds_of(&b.objects);
    Ok(Scene {
        objects: b.objects,
        object_material: b.object_material,
        materials: b.materials,
        lights,
        background: b.background,
        view,
        bounds,
        warnings: b.warnings,
    })
}

/// Adds an object, or reports (strict) or skips with a warning (lenient) a degenerate one.
fn add_object(
    p: &Parser,
    b: &mut Builder,
    token: &Token,
    what: &'static str,
    shape: std::result::Result<Primitive, &'static str>,
) -> Result<()> {
    match shape {
        Ok(shape) => {
            b.objects.push(shape);
            b.object_material.push((b.materials.len() - 1) as u32);
            Ok(())
        }
        Err(defect) if p.options.lenient => {
            b.warnings.push(format!(
                "{}:{}:{}: warning: skipped a degenerate {what} ({defect})",
                p.file, token.line, token.column
            ));
            Ok(())
        }
        Err(defect) => Err(p.error(token, ParseErrorKind::Degenerate { what, defect })),
    }
}

/// The fields of a `v` entity, each introduced by its word, in any order.
fn parse_view(p: &mut Parser, v_token: &Token) -> Result<View> {
    const FIELDS: [&str; 6] = ["from", "at", "up", "angle", "hither", "resolution"];
    let mut from = None;
    let mut at = None;
    let mut up = None;
    let mut angle = None;
    let mut hither = None;
    let mut resolution = None;
    while let Some(token) = p.peek()? {
        let Some(&field) = FIELDS.iter().find(|&&f| f == token.text) else {
            break;
        };
        p.next()?;
        let already = match field {
            "from" => from.replace(p.vec3("'from' point")?).is_some(),
            "at" => at.replace(p.vec3("'at' point")?).is_some(),
            "up" => up.replace(p.vec3("'up' vector")?).is_some(),
            "angle" => angle.replace(p.number("view angle in degrees")?).is_some(),
            "hither" => hither.replace(p.number("hither distance")?).is_some(),
            _ => {
                let bad = |found, max| ParseErrorKind::BadResolution { found, max };
                let w = p.count("horizontal resolution", 1, MAX_RESOLUTION, bad)?;
                let h = p.count("vertical resolution", 1, MAX_RESOLUTION, bad)?;
                resolution.replace((w as u32, h as u32)).is_some()
            }
        };
        if already {
            return Err(p.error(&token, ParseErrorKind::DuplicateCameraField(field)));
        }
    }
    let missing = |name| p.error(v_token, ParseErrorKind::MissingCameraField(name));
    let (width, height) = resolution.ok_or_else(|| missing("resolution"))?;
    let view = View {
        from: from.ok_or_else(|| missing("from"))?,
        at: at.ok_or_else(|| missing("at"))?,
        up: up.ok_or_else(|| missing("up"))?,
        angle_degrees: angle.ok_or_else(|| missing("angle"))?,
        hither: hither.unwrap_or(1.0),
        width,
        height,
    };
    Camera::from_view(&view).map_err(|e| p.error(v_token, ParseErrorKind::Camera(e)))?;
    Ok(view)
}
