//! Film output: PNG (tagged sRGB) and binary PPM, 8 or 16 bits a channel,
//! and PFM, 32-bit floats.
//!
//! NFF colours are display values, so for PNG and PPM a pixel's value is
//! clamped to `[0, 1]` and quantised (round to nearest) without a transfer
//! curve; the PNG is tagged sRGB so viewers show it as the classic
//! renderers did. PFM (Portable Float Map: `PF`, width and height, `-1`
//! for little-endian, then rows from the bottom) keeps the radiance as it
//! is, linear and unclamped, for post-processing.

use crate::math::Vec3;
use crate::output;
use std::io::Write;
use std::path::Path;

/// A width x height image of colours, row by row from the top.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<Vec3>,
}

/// Errors writing an image.
#[derive(Debug, thiserror::Error)]
pub enum ImageError {
    #[error("{path}: cannot write the image: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("{path}: cannot encode the PNG: {source}")]
    Png {
        path: String,
        source: png::EncodingError,
    },
}

/// Bits per channel of PNG and PPM output.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum BitDepth {
    #[default]
    Eight,
    Sixteen,
}

/// The file formats, by a name's extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    Png,
    Ppm,
    Pfm,
}

impl Format {
    /// PPM for `.ppm`, PFM for `.pfm`, PNG otherwise (case ignored).
    pub fn of(path: &Path) -> Format {
        let ext = path.extension().map(|e| e.to_ascii_lowercase());
        match ext.as_ref().and_then(|e| e.to_str()) {
            Some("ppm") => Format::Ppm,
            Some("pfm") => Format::Pfm,
            _ => Format::Png,
        }
    }
}

impl Image {
    pub fn new(width: u32, height: u32) -> Image {
        Image {
            width,
            height,
            pixels: vec![Vec3::ZERO; width as usize * height as usize],
        }
    }

    /// 8-bit RGB bytes, row by row.
    pub fn to_rgb8(&self) -> Vec<u8> {
        self.quantised(255.0).map(|v| v as u8).collect()
    }

    /// 16-bit RGB values, row by row.
    pub fn to_rgb16(&self) -> Vec<u16> {
        self.quantised(65535.0).map(|v| v as u16).collect()
    }

    /// Every channel, row by row, clamped to `[0, 1]`, scaled to `0..=max`
    /// and rounded to nearest.
    fn quantised(&self, max: f64) -> impl Iterator<Item = f64> + '_ {
        self.pixels
            .iter()
            .flat_map(|p| [p.x, p.y, p.z])
            .map(move |v| (v.clamp(0.0, 1.0) * max).round())
    }

    /// The channels as big-endian bytes of `depth` bits, row by row (the
    /// byte order of both PNG and PPM).
    fn channel_bytes(&self, depth: BitDepth) -> Vec<u8> {
        match depth {
            BitDepth::Eight => self.to_rgb8(),
            BitDepth::Sixteen => self
                .to_rgb16()
                .iter()
                .flat_map(|v| v.to_be_bytes())
                .collect(),
        }
    }

    /// Writes 8-bit PPM when `path` ends in `.ppm`, PFM for `.pfm`, 8-bit
    /// PNG otherwise; see [`Image::save_with`].
    pub fn save(&self, path: &Path) -> Result<(), ImageError> {
        self.save_with(path, BitDepth::Eight)
    }

    /// Writes PPM when `path` ends in `.ppm`, PFM for `.pfm`, PNG
    /// otherwise (PNG and PPM with `depth` bits a channel; PFM is always
    /// 32-bit float), atomically ([`crate::output`]): on any error a
    /// previous file at `path` stays.
    pub fn save_with(&self, path: &Path, depth: BitDepth) -> Result<(), ImageError> {
        let name = path.display().to_string();
        let format = Format::of(path);
        let mut png_error = None;
        let written = output::write_file(path, |out| match format {
            Format::Ppm => {
                let max = if depth == BitDepth::Sixteen {
                    65535
                } else {
                    255
                };
                write!(out, "P6\n{} {}\n{max}\n", self.width, self.height)?;
                out.write_all(&self.channel_bytes(depth))
            }
            Format::Pfm => self.encode_pfm(out),
            Format::Png => self.encode_png(out, depth).map_err(|e| {
                // The encoder's own error, kept for the message; an I/O
                // error inside it is the writer's.
                let io = match &e {
                    png::EncodingError::IoError(io) => {
                        std::io::Error::new(io.kind(), io.to_string())
                    }
                    _ => std::io::Error::other("PNG encoding failed"),
                };
                png_error = Some(e);
                io
            }),
        });
        match (written, png_error) {
            (Ok(()), _) => Ok(()),
            (Err(source), None | Some(png::EncodingError::IoError(_))) => {
                Err(ImageError::Io { path: name, source })
            }
            (Err(_), Some(source)) => Err(ImageError::Png { path: name, source }),
        }
    }

    fn encode_png(&self, out: &mut impl Write, depth: BitDepth) -> Result<(), png::EncodingError> {
        let mut encoder = png::Encoder::new(out, self.width, self.height);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(match depth {
            BitDepth::Eight => png::BitDepth::Eight,
            BitDepth::Sixteen => png::BitDepth::Sixteen,
        });
        encoder.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
        let mut writer = encoder.write_header()?;
        writer.write_image_data(&self.channel_bytes(depth))?;
        writer.finish()
    }

    /// PFM: little-endian 32-bit floats, rows from the bottom.
    fn encode_pfm(&self, out: &mut impl Write) -> std::io::Result<()> {
        write!(out, "PF\n{} {}\n-1.0\n", self.width, self.height)?;
        for row in self.pixels.chunks(self.width as usize).rev() {
            for p in row {
                for v in [p.x, p.y, p.z] {
                    out.write_all(&(v as f32).to_le_bytes())?;
                }
            }
        }
        Ok(())
    }
}
