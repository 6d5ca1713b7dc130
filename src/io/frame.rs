//! Reading camera frames from files: the formats the spec accepts (PNG or PGM, greyscale
//! 8 or 16 bit, RGB or RGBA converted to BT.601 luma), sizes 64x64 to 4096x4096, and a
//! clear error for anything else.

use image::{DynamicImage, GrayImage, ImageFormat, ImageReader, Limits};
use std::io::Cursor;
use std::path::Path;

/// The smallest frame side the recognizer accepts, px.
pub const MIN_SIDE_PX: u32 = 64;
/// The largest frame side the recognizer accepts, px.
pub const MAX_SIDE_PX: u32 = 4096;

/// Why a frame could not be read.
#[derive(Debug, thiserror::Error)]
pub enum FrameError {
    /// The file could not be opened or read.
    #[error("cannot read the file: {0}")]
    Io(#[from] std::io::Error),
    /// The file has no bytes.
    #[error("the file is empty")]
    Empty,
    /// The bytes are not a PNG or PGM image.
    #[error("not a PNG or PGM image")]
    UnknownFormat,
    /// The image is of a format other than PNG or PGM.
    #[error("unsupported image format {0:?} (expected PNG or PGM)")]
    UnsupportedFormat(ImageFormat),
    /// The image could not be decoded (truncated, corrupt).
    #[error("cannot decode the image: {0}")]
    Decode(String),
    /// The image's pixel type is not greyscale, RGB or RGBA.
    #[error("unsupported pixel type {0:?} (expected greyscale, RGB or RGBA)")]
    PixelType(image::ColorType),
    /// The image is smaller or larger than the recognizer accepts.
    #[error("the image is {width}x{height} px; frames must be 64x64 to 4096x4096")]
    Size {
        /// Width, px.
        width: u32,
        /// Height, px.
        height: u32,
    },
}

/// Reads a frame file and returns it as 8-bit luma.
pub fn load(path: &Path) -> Result<GrayImage, FrameError> {
    decode(&std::fs::read(path)?)
}

/// Decodes the bytes of a PNG or PGM frame into 8-bit luma.
pub fn decode(bytes: &[u8]) -> Result<GrayImage, FrameError> {
    if bytes.is_empty() {
        return Err(FrameError::Empty);
    }
    let reader = ImageReader::new(Cursor::new(bytes))
        .with_guessed_format()
        .map_err(FrameError::Io)?;
    match reader.format() {
        None => return Err(FrameError::UnknownFormat),
        Some(ImageFormat::Png | ImageFormat::Pnm) => {}
        Some(other) => return Err(FrameError::UnsupportedFormat(other)),
    }
    // Check the size before decoding, so that a huge header costs nothing.
    let (width, height) = ImageReader::new(Cursor::new(bytes))
        .with_guessed_format()
        .map_err(FrameError::Io)?
        .into_dimensions()
        .map_err(|e| FrameError::Decode(e.to_string()))?;
    check_size(width, height)?;
    let mut reader = reader;
    let mut limits = Limits::default();
    limits.max_image_width = Some(MAX_SIDE_PX);
    limits.max_image_height = Some(MAX_SIDE_PX);
    reader.limits(limits);
    let img = reader
        .decode()
        .map_err(|e| FrameError::Decode(e.to_string()))?;
    to_luma(img)
}

fn check_size(width: u32, height: u32) -> Result<(), FrameError> {
    let ok = |s: u32| (MIN_SIDE_PX..=MAX_SIDE_PX).contains(&s);
    if ok(width) && ok(height) {
        Ok(())
    } else {
        Err(FrameError::Size { width, height })
    }
}

/// Converts to 8-bit luma: 16-bit grey scaled by 255/65535, colour by BT.601
/// (Y = 0.299 R + 0.587 G + 0.114 B), alpha ignored.
pub fn to_luma(img: DynamicImage) -> Result<GrayImage, FrameError> {
    let (w, h) = (img.width(), img.height());
    let luma601 = |r: f64, g: f64, b: f64| 0.299 * r + 0.587 * g + 0.114 * b;
    let from_fn = |f: &dyn Fn(u32, u32) -> f64| {
        GrayImage::from_fn(w, h, |x, y| {
            image::Luma([f(x, y).round().clamp(0.0, 255.0) as u8])
        })
    };
    Ok(match img {
        DynamicImage::ImageLuma8(g) => g,
        DynamicImage::ImageLumaA8(g) => from_fn(&|x, y| g.get_pixel(x, y).0[0] as f64),
        DynamicImage::ImageLuma16(g) => from_fn(&|x, y| g.get_pixel(x, y).0[0] as f64 / 257.0),
        DynamicImage::ImageLumaA16(g) => from_fn(&|x, y| g.get_pixel(x, y).0[0] as f64 / 257.0),
        DynamicImage::ImageRgb8(c) => from_fn(&|x, y| {
            let p = c.get_pixel(x, y).0;
            luma601(p[0] as f64, p[1] as f64, p[2] as f64)
        }),
        DynamicImage::ImageRgba8(c) => from_fn(&|x, y| {
            let p = c.get_pixel(x, y).0;
            luma601(p[0] as f64, p[1] as f64, p[2] as f64)
        }),
        DynamicImage::ImageRgb16(c) => from_fn(&|x, y| {
            let p = c.get_pixel(x, y).0;
            luma601(p[0] as f64, p[1] as f64, p[2] as f64) / 257.0
        }),
        DynamicImage::ImageRgba16(c) => from_fn(&|x, y| {
            let p = c.get_pixel(x, y).0;
            luma601(p[0] as f64, p[1] as f64, p[2] as f64) / 257.0
        }),
        other => return Err(FrameError::PixelType(other.color())),
    })
}
