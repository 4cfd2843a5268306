//! Film output: 8-bit PNG (tagged sRGB) and binary PPM.
//!
//! NFF colours are display values, so a pixel's value is clamped to `[0, 1]`
//! and quantised (round to nearest) without a transfer curve; the PNG is
//! tagged sRGB so viewers show it as the classic renderers did.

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
        let quantise = |v: f64| (v.clamp(0.0, 1.0) * 255.0).round() as u8;
        self.pixels
            .iter()
            .flat_map(|p| [quantise(p.x), quantise(p.y), quantise(p.z)])
            .collect()
    }

    /// Writes PPM when `path` ends in `.ppm`, PNG otherwise, atomically
    /// ([`crate::output`]): on any error a previous file at `path` stays.
    pub fn save(&self, path: &Path) -> Result<(), ImageError> {
        let name = path.display().to_string();
        let is_ppm = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("ppm"));
        let mut png_error = None;
        let written = output::write_file(path, |out| {
            if is_ppm {
                write!(out, "P6\n{} {}\n255\n", self.width, self.height)?;
                return out.write_all(&self.to_rgb8());
            }
            self.encode_png(out).map_err(|e| {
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
            })
        });
        match (written, png_error) {
            (Ok(()), _) => Ok(()),
            (Err(source), None | Some(png::EncodingError::IoError(_))) => {
                Err(ImageError::Io { path: name, source })
            }
            (Err(_), Some(source)) => Err(ImageError::Png { path: name, source }),
        }
    }

    fn encode_png(&self, out: &mut impl Write) -> Result<(), png::EncodingError> {
        let mut encoder = png::Encoder::new(out, self.width, self.height);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        encoder.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
        let mut writer = encoder.write_header()?;
        writer.write_image_data(&self.to_rgb8())?;
        writer.finish()
    }
}
