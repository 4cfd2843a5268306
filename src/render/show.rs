//! Pictures of what primary visibility did, instead of a shaded image:
//! `--show beams` colours every sample by the last beam that carried it (so
//! the beams are seen splitting at octree cells; ray-by-ray methods are one
//! grey), `--show cost` paints a heat map of each sample's intersection
//! tests plus traversal steps on a logarithmic scale, with a colour bar and
//! its range (0 to the largest cost, in digits) along the bottom, and
//! `--show shadow-cost` the same of the work of each sample's shadow rays
//! (at every depth of its ray tree, through the shadow stage in use).
//!
//! Invariant: the picture depends only on the traces, so it is as
//! deterministic as the traversal.

use super::image::Image;
use super::TileHits;
use crate::math::Vec3;
use crate::visibility::SampleTrace;

/// What `--show` pictures.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Show {
    /// Every sample in the colour of the last beam that carried it.
    Beams,
    /// A heat map of intersection tests plus traversal steps per sample.
    Cost,
    /// A heat map of the intersection tests plus traversal steps of each
    /// sample's shadow rays.
    ShadowCost,
}

/// The mapping from traces to colours for one image.
pub struct Picture {
    show: Show,
    max_cost: u32,
}

impl Picture {
    pub fn new(show: Show, tiles: &[TileHits]) -> Picture {
        let max_cost = tiles
            .iter()
            .flat_map(|t| t.traces.iter().map(|tr| tr.cost))
            .max()
            .unwrap_or(0);
        Picture { show, max_cost }
    }

    pub fn colour(&self, trace: &SampleTrace, hit: bool) -> Vec3 {
        match self.show {
            Show::Beams => {
                let base = if trace.beam == 0 {
                    Vec3::splat(0.6)
                } else {
                    beam_colour(trace.beam)
                };
                if hit {
                    base
                } else {
                    base * 0.35
                }
            }
            Show::Cost | Show::ShadowCost => heat(self.scale(trace.cost)),
        }
    }

    /// Position of `cost` on the logarithmic scale, in `[0, 1]`.
    fn scale(&self, cost: u32) -> f64 {
        if self.max_cost == 0 {
            0.0
        } else {
            (1.0 + cost as f64).ln() / (1.0 + self.max_cost as f64).ln()
        }
    }

    /// Draws the colour bar and its range along the bottom (cost only).
    pub fn draw_legend(&self, image: &mut Image) {
        if self.show == Show::Beams || image.width < 16 || image.height < 16 {
            return;
        }
        let scale = (image.height / 128).max(1);
        let bar = 4 * scale;
        let text = 5 * scale;
        let top = image.height - bar - text - 2 * scale;
        for y in top..image.height {
            for x in 0..image.width {
                image.pixels[(y * image.width + x) as usize] = Vec3::ZERO;
            }
        }
        for y in top..top + bar {
            for x in 0..image.width {
                image.pixels[(y * image.width + x) as usize] =
                    heat(x as f64 / (image.width - 1) as f64);
            }
        }
        let y = top + bar + scale;
        draw_number(image, 0, scale, y, scale);
        let label = self.max_cost.to_string();
        let width = label.len() as u32 * 4 * scale;
        draw_number(
            image,
            self.max_cost,
            image.width.saturating_sub(width + scale),
            y,
            scale,
        );
    }
}

/// A bright colour per beam identifier, from a hash of it.
fn beam_colour(id: u32) -> Vec3 {
    let mut h = id.wrapping_mul(0x9e37_79b9);
    h ^= h >> 15;
    h = h.wrapping_mul(0x85eb_ca6b);
    h ^= h >> 13;
    let channel = |shift: u32| 0.25 + 0.75 * ((h >> shift) & 0xff) as f64 / 255.0;
    Vec3::new(channel(0), channel(8), channel(16))
}

/// A black–blue–red–yellow–white ramp for `v` in `[0, 1]`.
fn heat(v: f64) -> Vec3 {
    let stops = [
        Vec3::new(0.0, 0.0, 0.0),
        Vec3::new(0.1, 0.1, 0.8),
        Vec3::new(0.85, 0.1, 0.2),
        Vec3::new(1.0, 0.85, 0.1),
        Vec3::new(1.0, 1.0, 1.0),
    ];
    let x = v.clamp(0.0, 1.0) * (stops.len() - 1) as f64;
    let i = (x.floor() as usize).min(stops.len() - 2);
    let f = x - i as f64;
    stops[i] * (1.0 - f) + stops[i + 1] * f
}

/// 3x5 bitmaps of the digits, one row per entry, high bit on the left.
const DIGITS: [[u8; 5]; 10] = [
    [0b111, 0b101, 0b101, 0b101, 0b111],
    [0b010, 0b110, 0b010, 0b010, 0b111],
    [0b111, 0b001, 0b111, 0b100, 0b111],
    [0b111, 0b001, 0b111, 0b001, 0b111],
    [0b101, 0b101, 0b111, 0b001, 0b001],
    [0b111, 0b100, 0b111, 0b001, 0b111],
    [0b111, 0b100, 0b111, 0b101, 0b111],
    [0b111, 0b001, 0b010, 0b010, 0b010],
    [0b111, 0b101, 0b111, 0b101, 0b111],
    [0b111, 0b101, 0b111, 0b001, 0b111],
];

/// Writes `n` in white with its top-left corner at `(x, y)`, each font pixel
/// `scale` image pixels wide; clipped to the image.
fn draw_number(image: &mut Image, n: u32, x: u32, y: u32, scale: u32) {
    for (i, digit) in n.to_string().bytes().enumerate() {
        let glyph = DIGITS[(digit - b'0') as usize];
        for (row, bits) in glyph.iter().enumerate() {
            for col in 0..3u32 {
                if bits >> (2 - col) & 1 == 0 {
                    continue;
                }
                for dy in 0..scale {
                    for dx in 0..scale {
                        let px = x + (i as u32 * 4 + col) * scale + dx;
                        let py = y + row as u32 * scale + dy;
                        if px < image.width && py < image.height {
                            image.pixels[(py * image.width + px) as usize] = Vec3::ONE;
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn heat_ramp_ends_and_beam_colours_differ() {
        assert_eq!(heat(0.0), Vec3::ZERO);
        assert_eq!(heat(1.0), Vec3::ONE);
        assert_ne!(beam_colour(1), beam_colour(2));
    }

    #[test]
    fn legend_draws_the_range() {
        let picture = Picture {
            show: Show::Cost,
            max_cost: 90,
        };
        let mut image = Image::new(64, 64);
        picture.draw_legend(&mut image);
        let bottom = &image.pixels[(60 * 64) as usize..];
        assert!(bottom.contains(&Vec3::ONE), "digits drawn");
        assert!(
            image.pixels[(55 * 64 + 63) as usize].x > 0.9,
            "bar ends in white-hot"
        );
    }
}
