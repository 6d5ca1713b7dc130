//! Frames drawn only in windows: the scissor rectangles of each pass that keep every pixel
//! of a window what the whole frame would give there.
//!
//! The servo looks only at the LEDs, so its frames need only their surroundings. Each
//! pass reads its input a little way round each pixel (the lens's taps, the halo's
//! blocks and blur, the distortion's shift, the motion smear), so the passes before the
//! sensor draw a margin round each window wide enough that what the sensor reads inside
//! it is exact; the sensor pass draws the window itself. Outside the windows the frame is
//! black (the targets are cleared whole).

use super::super::camera::{CameraModel, undistort};

/// A rectangle of pixels of a frame, half-open: columns `x0_px..x1_px`, rows `y0_px..y1_px`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FrameWindow {
    /// First column, px.
    pub x0_px: u32,
    /// First row, px.
    pub y0_px: u32,
    /// One past the last column, px.
    pub x1_px: u32,
    /// One past the last row, px.
    pub y1_px: u32,
}

impl FrameWindow {
    /// The window of half-width `half_px` round the point `centre_px`, clipped to a frame
    /// of `w` x `h` px; its corners on even pixels, so that it holds whole 2x2 blocks
    /// of the vision's half-resolution frame. `None` when nothing of it is in the frame.
    pub fn around(centre_px: [f64; 2], half_px: u32, (w, h): (u32, u32)) -> Option<FrameWindow> {
        let half = f64::from(half_px);
        let lo = |c: f64| ((c - half).floor().max(0.0) as u32) & !1;
        let hi = |c: f64, n: u32| (((c + half).ceil().max(0.0) as u32 + 1) & !1).min(n);
        if !centre_px.iter().all(|c| c.is_finite()) {
            return None;
        }
        let win = FrameWindow {
            x0_px: lo(centre_px[0]).min(w),
            y0_px: lo(centre_px[1]).min(h),
            x1_px: hi(centre_px[0], w),
            y1_px: hi(centre_px[1], h),
        };
        (win.x0_px < win.x1_px && win.y0_px < win.y1_px).then_some(win)
    }

    /// Whether the pixel `(x, y)` lies in the window.
    pub fn contains(&self, x: u32, y: u32) -> bool {
        (self.x0_px..self.x1_px).contains(&x) && (self.y0_px..self.y1_px).contains(&y)
    }

    /// The window grown by `m` px on every side, clipped to `size`.
    fn grown(&self, m: u32, (w, h): (u32, u32)) -> Rect {
        Rect {
            x: self.x0_px.saturating_sub(m),
            y: self.y0_px.saturating_sub(m),
            x1: (self.x1_px + m).min(w),
            y1: (self.y1_px + m).min(h),
        }
    }
}

/// A scissor rectangle, half-open.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct Rect {
    pub x: u32,
    pub y: u32,
    pub x1: u32,
    pub y1: u32,
}

impl Rect {
    /// The pixels in both, or `None` where they do not meet.
    pub fn intersection(&self, other: &Rect) -> Option<Rect> {
        let r = Rect {
            x: self.x.max(other.x),
            y: self.y.max(other.y),
            x1: self.x1.min(other.x1),
            y1: self.y1.min(other.y1),
        };
        (r.x < r.x1 && r.y < r.y1).then_some(r)
    }

    /// Sets it as the scissor of `pass`.
    pub fn apply(&self, pass: &mut wgpu::RenderPass) {
        pass.set_scissor_rect(self.x, self.y, self.x1 - self.x, self.y1 - self.y);
    }
}

/// The scissors of one window in every pass.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) struct WindowScissors {
    /// The passes at full resolution before the sensor (lit, motion, distortion).
    pub upstream: Rect,
    /// The halo's two passes, at a quarter of the resolution.
    pub halo: Rect,
    /// The sensor pass: the window itself.
    pub output: Rect,
}

/// What the sensor pass draws: each window's own rectangle (x0, y0, x1, y1, px), or the
/// whole frame of `(w, h)` px.
pub(super) fn sensor_rects(
    windows: Option<&[WindowScissors]>,
    (w, h): (u32, u32),
) -> Vec<[u32; 4]> {
    match windows {
        None => vec![[0, 0, w, h]],
        Some(ws) => ws
            .iter()
            .map(|s| s.output)
            .filter(|r| r.x1 > r.x && r.y1 > r.y)
            .map(|r| [r.x, r.y, r.x1, r.y1])
            .collect(),
    }
}

/// How far each pass reads round a pixel, px: what the windows' margins add up from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct PassReach {
    /// The lens kernel's radius, px (the margin adds a pixel to it).
    pub lens_radius_px: u32,
    /// How far past the point it reads the distortion pass's taps reach, px.
    pub distortion_reach_px: u32,
    /// The halo blur's radius, quarter-resolution px.
    pub halo_radius_q: u32,
    /// The side of the halo's blocks, px.
    pub halo_block_px: u32,
    /// The longest smear of the motion pass, px (0 when nothing moves).
    pub smear_px: f64,
}

impl PassReach {
    /// The scissors of `win` in a frame of `size` seen by `cam`.
    pub fn scissors(
        &self,
        win: &FrameWindow,
        cam: &CameraModel,
        size: (u32, u32),
    ) -> WindowScissors {
        let b = self.halo_block_px.max(1);
        // The sensor reads the halo bilinearly (one block either side); the blur reads
        // the block means its radius round that; each mean reads its own block.
        let halo_q = self.halo_radius_q + 2;
        let q = |v: u32| v / b;
        let qsize = (size.0.div_ceil(b), size.1.div_ceil(b));
        let halo = Rect {
            x: q(win.x0_px).saturating_sub(halo_q),
            y: q(win.y0_px).saturating_sub(halo_q),
            x1: (win.x1_px.div_ceil(b) + halo_q).min(qsize.0),
            y1: (win.y1_px.div_ceil(b) + halo_q).min(qsize.1),
        };
        // What the sensor and the halo read of the radiance, then what the distortion
        // and the smear read of theirs.
        let read = (self.lens_radius_px + 1).max(b * (halo_q + 1));
        let shift = distortion_shift_px(cam, win, read) + self.distortion_reach_px + 1;
        let smear = self.smear_px.ceil() as u32 + 2;
        WindowScissors {
            upstream: win.grown(read + shift + smear + 2, size),
            halo,
            output: win.grown(0, size),
        }
    }
}

/// The farthest that the distortion pass reads from a pixel within `read` px of `win`,
/// px: the shift of the undistorted point at the grown window's corners and edge
/// midpoints (the shift grows with the distance from the principal point, and is
/// largest at a rectangle's rim).
fn distortion_shift_px(cam: &CameraModel, win: &FrameWindow, read: u32) -> u32 {
    if !cam.distorts() {
        return 0;
    }
    let r = f64::from(read);
    let xs = [f64::from(win.x0_px) - r, f64::from(win.x1_px) + r];
    let ys = [f64::from(win.y0_px) - r, f64::from(win.y1_px) + r];
    let mid = |a: [f64; 2]| 0.5 * (a[0] + a[1]);
    let mut rim = Vec::with_capacity(8);
    for x in [xs[0], mid(xs), xs[1]] {
        for y in [ys[0], mid(ys), ys[1]] {
            rim.push([x, y]);
        }
    }
    let [cx, cy] = cam.principal_point_px;
    let f = cam.focal_px;
    let worst = rim
        .iter()
        .map(|&[x, y]| {
            let [u, v] = undistort(&cam.distortion, (x - cx) / f, (y - cy) / f);
            (cx + f * u - x).hypot(cy + f * v - y)
        })
        .fold(0.0, f64::max);
    if worst.is_finite() {
        worst.ceil() as u32
    } else {
        cam.width_px.max(cam.height_px)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_window_is_clipped_to_the_frame_on_even_pixels() {
        let w = FrameWindow::around([3.2, 470.6], 10, (640, 480)).expect("in view");
        assert_eq!((w.x0_px, w.y0_px, w.x1_px, w.y1_px), (0, 460, 14, 480));
        assert!(FrameWindow::around([-50.0, 10.0], 10, (640, 480)).is_none());
        assert!(FrameWindow::around([f64::NAN, 10.0], 10, (640, 480)).is_none());
    }
}
