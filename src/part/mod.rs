//! Region files: one part of an image rendered alone, with its placement,
//! the settings that made it and its counters, so that parts rendered on
//! many machines can be merged ([`merge`]) into exactly the whole render.
//!
//! Format (version 1), a name ending in `.region`:
//! 1. the ASCII line `octobeam-region 1`;
//! 2. one line of JSON, the [`PartHeader`]: `render` (the scene's
//!    fingerprint and name, image size, samples, jitter seed, depth, tile,
//!    method and its options, octobeam's version: what every part of one
//!    image must share), `region` (its pixel bounds, half-open), `counters`
//!    (the region's [`TraceStats`], see [`crate::render::region`] for which
//!    counters a region holds) and `seconds`;
//! 3. the region's pixels, row by row from its top row, each three
//!    little-endian IEEE-754 `f64` (red, green, blue): the renderer's own
//!    values, so that a merged image is bitwise the whole render in every
//!    output format.
//!
//! Invariant: a region file is written atomically ([`crate::output`]), so
//! one that exists is complete; reading checks the magic line, the header
//! (at most [`MAX_HEADER_BYTES`], every field valid) and that exactly the
//! header's pixels follow.

pub mod merge;

use crate::method::Method;
use crate::output;
use crate::render::image::Image;
use crate::render::region::Region;
use crate::render::RenderSettings;
use crate::scene::Scene;
use crate::stats::TraceStats;
use serde::{Deserialize, Serialize};
use std::io::{self, BufRead, BufReader, Read, Write};
use std::path::Path;

/// The first line of a region file.
pub const MAGIC: &str = "octobeam-region 1";

/// The longest header line read.
pub const MAX_HEADER_BYTES: u64 = 1 << 20;

/// Bytes of one pixel in a region file.
pub const PIXEL_BYTES: u64 = 24;

/// What every part of one image must share: a part made with other values
/// is not a piece of the same render.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RenderRecord {
    /// [`crate::scene::Scene::fingerprint`], in hexadecimal.
    pub scene_fingerprint: String,
    /// The whole image, in pixels.
    pub width: u32,
    pub height: u32,
    pub spp: u32,
    pub jitter_seed: Option<u64>,
    pub max_depth: u32,
    pub tile: u32,
    /// How shadow rays were answered (the counters depend on it).
    pub shadows: String,
    /// The order hits were shaded in (a shadow beam's counters depend on
    /// it; empty in the files of versions that had one order).
    #[serde(default)]
    pub shading: String,
    /// The method's name and, in full, its options.
    pub method: String,
    pub method_options: String,
    /// The version of octobeam that rendered it.
    pub octobeam: String,
}

impl RenderRecord {
    /// The record of a render of `scene` with `settings` and `method`.
    pub fn new(scene: &Scene, settings: &RenderSettings, method: &Method) -> RenderRecord {
        RenderRecord {
            scene_fingerprint: format!("{:016x}", scene.fingerprint()),
            width: settings.width,
            height: settings.height,
            spp: settings.spp,
            jitter_seed: settings.jitter_seed,
            max_depth: settings.max_depth,
            tile: settings.tile_pixels,
            shadows: settings.shadows.name().to_string(),
            shading: settings.shading.name().to_string(),
            method: method.name().to_string(),
            method_options: format!("{method:?}"),
            octobeam: env!("CARGO_PKG_VERSION").to_string(),
        }
    }

    /// The first field in which `self` differs from `other`: its name, its
    /// value here and there (as JSON).
    pub fn difference(&self, other: &RenderRecord) -> Option<(String, String, String)> {
        let fields = |r: &RenderRecord| match serde_json::to_value(r) {
            Ok(serde_json::Value::Object(map)) => map,
            _ => serde_json::Map::new(),
        };
        let (mine, theirs) = (fields(self), fields(other));
        mine.iter()
            .find(|(k, v)| theirs.get(*k) != Some(v))
            .map(|(k, v)| {
                let there = theirs.get(k).map_or("none".into(), |t| t.to_string());
                (k.clone(), v.to_string(), there)
            })
    }
}

/// Whether `path` names a region file (ends in `.region`, case ignored).
pub fn is_region_path(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("region"))
}

/// Seconds a part took (summed over parts by a merge).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PartSeconds {
    pub build: f64,
    pub primary_visibility: f64,
    pub shading: f64,
}

/// The JSON line of a region file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PartHeader {
    pub render: RenderRecord,
    /// The scene as it was named on the command line (for people: parts
    /// may name one scene by different paths; the fingerprint decides).
    pub scene: String,
    pub region: Region,
    pub counters: TraceStats,
    pub seconds: PartSeconds,
}

/// Why a region file cannot be read, or parts cannot be merged.
#[derive(Debug, thiserror::Error)]
pub enum PartError {
    #[error("{path}: {source}")]
    Io { path: String, source: io::Error },
    #[error("{path}: is no octobeam region file: expected the line '{MAGIC}' first")]
    NotAPart { path: String },
    #[error("{path}: line 2: expected the JSON header of a region file: {reason}")]
    Header { path: String, reason: String },
    #[error(
        "{path}: truncated: expected {expected} bytes of pixels after the header ({pixels} \
         pixels of the region {region}), found {found}"
    )]
    Truncated {
        path: String,
        region: Region,
        pixels: u64,
        expected: u64,
        found: u64,
    },
    #[error("{path}: expected the file to end after the pixels of the region {region}, found more bytes")]
    TrailingBytes { path: String, region: Region },
}

impl PartError {
    fn io(path: &Path) -> impl FnOnce(io::Error) -> PartError + '_ {
        move |source| PartError::Io {
            path: path.display().to_string(),
            source,
        }
    }
}

impl PartHeader {
    /// Checks what JSON cannot: the region is not empty and lies in the
    /// image, the image within the limits.
    fn validate(&self) -> Result<(), String> {
        let r = &self.region;
        let (w, h) = (self.render.width, self.render.height);
        let side = crate::limits::MAX_SIDE;
        if w == 0 || h == 0 || w > side || h > side {
            return Err(format!(
                "expected an image from 1x1 to {side}x{side} pixels, found {w}x{h}"
            ));
        }
        if r.x0 >= r.x1 || r.y0 >= r.y1 {
            return Err(format!("the region {r} is empty"));
        }
        r.check_within(w, h).map_err(|e| e.to_string())
    }
}

/// Writes `image`, the pixels of `header.region`, as a region file at
/// `path`, atomically.
pub fn write(path: &Path, header: &PartHeader, image: &Image) -> io::Result<()> {
    debug_assert_eq!(image.pixels.len() as u64, header.region.len());
    let json = serde_json::to_string(header).map_err(io::Error::other)?;
    output::write_file(path, |out| {
        writeln!(out, "{MAGIC}")?;
        writeln!(out, "{json}")?;
        for p in &image.pixels {
            for v in [p.x, p.y, p.z] {
                out.write_all(&v.to_le_bytes())?;
            }
        }
        Ok(())
    })
}

/// An open region file, its header read and checked, positioned at its
/// pixels.
pub struct PartReader {
    path: String,
    pub header: PartHeader,
    input: BufReader<std::fs::File>,
}

impl PartReader {
    /// Opens a region file and reads its header; checks the file's length
    /// against the header.
    pub fn open(path: &Path) -> Result<PartReader, PartError> {
        let name = path.display().to_string();
        let file = std::fs::File::open(path).map_err(PartError::io(path))?;
        let length = file.metadata().map_err(PartError::io(path))?.len();
        let mut input = BufReader::new(file);
        let mut line = Vec::new();
        let mut limited = (&mut input).take(MAGIC.len() as u64 + 1);
        limited
            .read_until(b'\n', &mut line)
            .map_err(PartError::io(path))?;
        if line != format!("{MAGIC}\n").as_bytes() {
            return Err(PartError::NotAPart { path: name });
        }
        line.clear();
        let mut limited = (&mut input).take(MAX_HEADER_BYTES);
        limited
            .read_until(b'\n', &mut line)
            .map_err(PartError::io(path))?;
        let header_error = |reason: String| PartError::Header {
            path: name.clone(),
            reason,
        };
        if line.last() != Some(&b'\n') {
            return Err(header_error(if (line.len() as u64) < MAX_HEADER_BYTES {
                "the file ends inside it (truncated)".to_string()
            } else {
                format!("no end of line within {MAX_HEADER_BYTES} bytes")
            }));
        }
        let header: PartHeader =
            serde_json::from_slice(&line).map_err(|e| header_error(e.to_string()))?;
        header.validate().map_err(header_error)?;
        let pixels = header.region.len();
        let expected = pixels * PIXEL_BYTES;
        let found = length.saturating_sub((MAGIC.len() + 1 + line.len()) as u64);
        if found < expected {
            return Err(PartError::Truncated {
                path: name,
                region: header.region,
                pixels,
                expected,
                found,
            });
        }
        if found > expected {
            return Err(PartError::TrailingBytes {
                path: name,
                region: header.region,
            });
        }
        Ok(PartReader {
            path: name,
            header,
            input,
        })
    }

    /// Reads the region's pixels into `image` (the whole image, of the
    /// header's size), at the region's place.
    pub fn read_into(mut self, image: &mut Image) -> Result<(), PartError> {
        let r = self.header.region;
        let mut row = vec![0u8; r.width() as usize * PIXEL_BYTES as usize];
        for y in r.y0..r.y1 {
            self.input
                .read_exact(&mut row)
                .map_err(|source| PartError::Io {
                    path: self.path.clone(),
                    source,
                })?;
            let start = y as usize * image.width as usize + r.x0 as usize;
            let pixels = &mut image.pixels[start..start + r.width() as usize];
            for (pixel, bytes) in pixels
                .iter_mut()
                .zip(row.chunks_exact(PIXEL_BYTES as usize))
            {
                let channel = |i: usize| {
                    f64::from_le_bytes(bytes[8 * i..8 * i + 8].try_into().expect("8 bytes"))
                };
                *pixel = crate::math::Vec3::new(channel(0), channel(1), channel(2));
            }
        }
        Ok(())
    }

    pub fn path(&self) -> &str {
        &self.path
    }
}
