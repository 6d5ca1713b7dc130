//! Helpers shared by the integration tests.
#![allow(dead_code)]

use image::GrayImage;

/// Mean grey level of the (2r+1)^2 window around pixel (x, y), clipped to the image.
pub fn window_mean(img: &GrayImage, x: f64, y: f64, r: i64) -> f64 {
    let (w, h) = (img.width() as i64, img.height() as i64);
    let (cx, cy) = (x.floor() as i64, y.floor() as i64);
    let (mut sum, mut n) = (0.0f64, 0.0f64);
    for j in (cy - r).max(0)..=(cy + r).min(h - 1) {
        for i in (cx - r).max(0)..=(cx + r).min(w - 1) {
            sum += img.get_pixel(i as u32, j as u32)[0] as f64;
            n += 1.0;
        }
    }
    sum / n.max(1.0)
}

/// Centroid (pixel centres at i + 0.5) and count of the pixels above `threshold` within
/// `radius` px of (x, y).
pub fn blob_centroid(
    img: &GrayImage,
    x: f64,
    y: f64,
    radius: f64,
    threshold: u8,
) -> ([f64; 2], usize) {
    let (mut sx, mut sy, mut n) = (0.0, 0.0, 0usize);
    let r = radius.ceil() as i64;
    for j in (y as i64 - r).max(0)..=(y as i64 + r).min(img.height() as i64 - 1) {
        for i in (x as i64 - r).max(0)..=(x as i64 + r).min(img.width() as i64 - 1) {
            let (px, py) = (i as f64 + 0.5, j as f64 + 0.5);
            if (px - x).hypot(py - y) <= radius && img.get_pixel(i as u32, j as u32)[0] > threshold
            {
                sx += px;
                sy += py;
                n += 1;
            }
        }
    }
    ([sx / n.max(1) as f64, sy / n.max(1) as f64], n)
}
