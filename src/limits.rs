//! Limits: the caps on every size a user can give, in one place, checked
//! before anything is allocated, so that no input can overflow an integer,
//! exhaust memory or deepen a recursion past what the stack holds.
//!
//! - Image sides at most [`MAX_SIDE`] (command line, NFF `resolution` and
//!   bench alike), samples per pixel at most [`MAX_SPP`], tiles at most
//!   [`MAX_TILE`] pixels a side: with these, every lattice coordinate and
//!   every tile side in sub-pixel cells fits a `u32` (at most 2^24);
//!   products (samples in all, bytes) are computed in `u64`, checked.
//! - Worker threads at most [`MAX_THREADS`]; ray depth at most
//!   [`MAX_DEPTH`] (shading recurses once per bounce); scene files at most
//!   [`MAX_SCENE_BYTES`].
//! - Memory: a render keeps every sample's first hit and colour until its
//!   pixels are filtered; [`render_bytes`] estimates what it holds, and a
//!   render whose estimate exceeds the memory limit (`--memory-limit`, by
//!   default [`default_memory_limit`]: three quarters of the memory the
//!   system reports available) is refused with the estimate in the message.
//!
//! Invariant: a size that passes these checks cannot make the renderer
//! overflow an integer or its stack, and the per-sample memory of a render
//! stays within the limit. The acceleration structures are not in the
//! estimate; their builds are bounded per object instead (see
//! `accel::octree` and `accel::grid`: at most 64 nodes and references per
//! object), so a scene file's size bounds them.

/// Largest image side, in pixels.
pub const MAX_SIDE: u32 = 1 << 16;
/// Most samples per pixel (a 256 x 256 sub-lattice).
pub const MAX_SPP: u32 = 1 << 16;
/// Largest screen tile side, in pixels.
pub const MAX_TILE: u32 = 1 << 16;
/// Most worker threads (more only cost time to start on any machine).
pub const MAX_THREADS: u32 = 256;
/// Longest chain of rays, the primary ray included (shading recurses once
/// per bounce, and each bounce may branch into a reflected and a refracted
/// ray).
pub const MAX_DEPTH: u32 = 64;
/// Largest scene file, in bytes.
pub const MAX_SCENE_BYTES: u64 = 1 << 30;
/// Most samples in one screen tile (its side in pixels, clipped to the
/// image, squared, times the samples per pixel): each thread keeps a
/// tile's per-sample arrays (about 64 bytes a sample), and sample indices
/// within a tile are `u32`.
pub const MAX_TILE_SAMPLES: u64 = 1 << 22;

/// A size beyond a limit.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum LimitError {
    #[error("expected {what} from {min} to {max}, found {value}")]
    OutOfRange {
        what: &'static str,
        value: u64,
        min: u64,
        max: u64,
    },
    #[error(
        "{what} would need about {} of memory, more than the limit of {} ({origin}); \
         ask for fewer pixels or samples, or set --memory-limit",
        human(*needed), human(*limit)
    )]
    Memory {
        what: String,
        needed: u64,
        limit: u64,
        origin: &'static str,
    },
}

/// Checks that `value` lies in `min..=max`.
pub fn check(what: &'static str, value: u64, min: u64, max: u64) -> Result<(), LimitError> {
    if (min..=max).contains(&value) {
        Ok(())
    } else {
        Err(LimitError::OutOfRange {
            what,
            value,
            min,
            max,
        })
    }
}

/// The bytes a render of `width` x `height` pixels at `spp` samples per
/// pixel holds at its peak: per sample its first hit (16 bytes), its colour
/// (24) and, when `traces` (`--show`), its cost and beam (8); per pixel the
/// film (24) and the encoded image (8). Saturates rather than overflows.
pub fn render_bytes(width: u32, height: u32, spp: u32, traces: bool) -> u64 {
    let pixels = width as u64 * height as u64;
    let samples = pixels.saturating_mul(spp as u64);
    let per_sample = 40 + if traces { 8 } else { 0 };
    samples
        .saturating_mul(per_sample)
        .saturating_add(pixels.saturating_mul(32))
}

/// A memory limit and where it came from, for messages.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MemoryLimit {
    pub bytes: u64,
    pub origin: &'static str,
}

impl MemoryLimit {
    /// Refuses `needed` bytes beyond the limit, naming `what` needs them.
    pub fn check(&self, what: impl FnOnce() -> String, needed: u64) -> Result<(), LimitError> {
        if needed <= self.bytes {
            return Ok(());
        }
        Err(LimitError::Memory {
            what: what(),
            needed,
            limit: self.bytes,
            origin: self.origin,
        })
    }

    /// No limit (for library callers that size their own work).
    pub const NONE: MemoryLimit = MemoryLimit {
        bytes: u64::MAX,
        origin: "no limit",
    };
}

/// Three quarters of the memory the system reports available
/// (`MemAvailable` of `/proc/meminfo`), or of its total when that is not
/// reported; 4 GiB where neither can be read.
pub fn default_memory_limit() -> MemoryLimit {
    let meminfo = std::fs::read_to_string("/proc/meminfo").unwrap_or_default();
    let field = |name: &str| {
        meminfo
            .lines()
            .find_map(|l| l.strip_prefix(name))
            .and_then(|rest| {
                rest.trim()
                    .trim_end_matches("kB")
                    .trim()
                    .parse::<u64>()
                    .ok()
            })
            .map(|kib| kib * 1024)
    };
    match field("MemAvailable:").or_else(|| field("MemTotal:")) {
        Some(bytes) => MemoryLimit {
            bytes: bytes / 4 * 3,
            origin: "three quarters of the available memory",
        },
        None => MemoryLimit {
            bytes: 4 << 30,
            origin: "the default where the available memory is unknown",
        },
    }
}

/// Parses a size in bytes with an optional unit: `512M`, `8G`, `1T`,
/// `1000000` (powers of 1024).
pub fn parse_bytes(text: &str) -> Option<u64> {
    let text = text.trim();
    let (number, shift) = match text.char_indices().last()? {
        (i, 'K' | 'k') => (&text[..i], 10),
        (i, 'M' | 'm') => (&text[..i], 20),
        (i, 'G' | 'g') => (&text[..i], 30),
        (i, 'T' | 't') => (&text[..i], 40),
        _ => (text, 0),
    };
    let value: u64 = number.parse().ok()?;
    value.checked_mul(1u64 << shift).filter(|&b| b > 0)
}

/// `bytes` in a readable unit.
pub fn human(bytes: u64) -> String {
    const UNITS: [&str; 5] = ["bytes", "KiB", "MiB", "GiB", "TiB"];
    let mut value = bytes as f64;
    let mut unit = 0;
    while value >= 1024.0 && unit + 1 < UNITS.len() {
        value /= 1024.0;
        unit += 1;
    }
    if unit == 0 {
        format!("{bytes} bytes")
    } else {
        format!("{value:.1} {}", UNITS[unit])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_largest_render_is_estimated_without_overflow() {
        let bytes = render_bytes(MAX_SIDE, MAX_SIDE, MAX_SPP, true);
        assert!(bytes > 1 << 50 && bytes < u64::MAX);
        assert_eq!(render_bytes(2, 1, 4, false), 8 * 40 + 2 * 32);
        // Lattice sides and tile sides in cells fit a u32.
        let k = (MAX_SPP as f64).sqrt() as u64;
        assert!(MAX_SIDE as u64 * k <= 1 << 24 && MAX_TILE as u64 * k <= 1 << 24);
    }

    #[test]
    fn limits_refuse_with_the_numbers() {
        let limit = MemoryLimit {
            bytes: 1 << 20,
            origin: "--memory-limit",
        };
        assert!(limit.check(|| "x".into(), 1 << 20).is_ok());
        let e = limit
            .check(|| "a render".into(), 3 << 20)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("3.0 MiB") && e.contains("1.0 MiB") && e.contains("--memory-limit"),
            "{e}"
        );
        let e = check("the width", 0, 1, 5).unwrap_err().to_string();
        assert_eq!(e, "expected the width from 1 to 5, found 0");
    }

    #[test]
    fn byte_sizes_parse() {
        assert_eq!(parse_bytes("512M"), Some(512 << 20));
        assert_eq!(parse_bytes("8g"), Some(8 << 30));
        assert_eq!(parse_bytes("1000"), Some(1000));
        assert_eq!(parse_bytes("0"), None);
        assert_eq!(parse_bytes("99999999999T"), None);
        assert_eq!(parse_bytes("lots"), None);
        assert!(default_memory_limit().bytes > 0);
    }
}
