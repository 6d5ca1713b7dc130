//! Steps 6.3.4 and 6.3.5: the search for pieces and their centroids.
//!
//! The frame is scanned left to right, top to bottom. The first foreground pixel of a
//! piece starts a boundary trace in 8-connectivity, clockwise on screen, that visits only
//! the boundary (linear in the perimeter, the chapter's O(N·8·4)) and keeps the bounding
//! box. The piece's pixels are then accumulated row by row as the chapter does for the
//! centroid (6.3.5): from a pixel, the pixels to its left and right are added until a
//! black or visited pixel is met, giving the area A and the sums of i and j of eq. (1).
//! Each added pixel is painted visited, so the scan never starts a piece twice.

use image::GrayImage;

/// One connected piece of foreground.
#[derive(Clone, Debug, PartialEq)]
pub struct Blob {
    /// The boundary pixels in tracing order (clockwise on screen), starting at the first
    /// pixel the scan met.
    pub boundary: Vec<[u32; 2]>,
    /// Bounding box `[x0, y0, x1, y1)`, px.
    pub bbox_px: [u32; 4],
    /// Number of pixels, A of eq. (1).
    pub area_px: u64,
    /// Sum of the pixels' column indices j.
    pub sum_x: u64,
    /// Sum of the pixels' row indices i.
    pub sum_y: u64,
}

impl Blob {
    /// The centroid of eq. (1), at pixel centres (pixel (i, j) is centred at j + 0.5, i + 0.5).
    pub fn centroid_px(&self) -> [f64; 2] {
        let a = self.area_px.max(1) as f64;
        [self.sum_x as f64 / a + 0.5, self.sum_y as f64 / a + 0.5]
    }

    /// Whether the blob reaches the frame border, where a part may be cut.
    pub fn touches_border(&self, width: u32, height: u32) -> bool {
        let [x0, y0, x1, y1] = self.bbox_px;
        x0 == 0 || y0 == 0 || x1 >= width || y1 >= height
    }
}

/// The eight neighbours, clockwise on screen (y down) from west.
const NEIGHBOURS: [(i32, i32); 8] = [
    (-1, 0),
    (-1, -1),
    (0, -1),
    (1, -1),
    (1, 0),
    (1, 1),
    (0, 1),
    (-1, 1),
];

fn direction_of(dx: i32, dy: i32) -> usize {
    NEIGHBOURS.iter().position(|&d| d == (dx, dy)).unwrap_or(0)
}

/// Which pixels are foreground: those brighter than a level (aluminium tops on the
/// belt), or those darker than it (the holes of the female blocks in zone 2).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Foreground {
    /// Pixels brighter than the level.
    Brighter(u8),
    /// Pixels darker than the level.
    Darker(u8),
}

impl Foreground {
    #[inline]
    fn has(self, p: u8) -> bool {
        match self {
            Foreground::Brighter(level) => p > level,
            Foreground::Darker(level) => p < level,
        }
    }

    /// Whether a chunk holds no foreground pixel; a fixed-size min or max compiles to
    /// vector instructions.
    #[inline]
    fn none_in(self, chunk: &[u8]) -> bool {
        match self {
            Foreground::Brighter(level) => chunk.iter().fold(0, |m, &p| m.max(p)) <= level,
            Foreground::Darker(level) => chunk.iter().fold(255, |m, &p| m.min(p)) >= level,
        }
    }
}

/// Pixels the scan skips at once when none of them is foreground.
const SKIP: usize = 32;

/// Finds every 8-connected blob of pixels brighter than `level`, in scan order of each
/// blob's first pixel.
pub fn find_blobs(frame: &GrayImage, level: u8) -> Vec<Blob> {
    find_blobs_of(frame, Foreground::Brighter(level))
}

/// Finds every 8-connected blob of foreground pixels, in scan order of each blob's first
/// pixel.
pub fn find_blobs_of(frame: &GrayImage, fg: Foreground) -> Vec<Blob> {
    let (w, h) = (frame.width() as usize, frame.height() as usize);
    let px = frame.as_raw();
    let mut visited = vec![false; w * h];
    let mut blobs = Vec::new();
    let mut stack = Vec::new();
    for y in 0..h {
        let row = &px[y * w..(y + 1) * w];
        let mut x = 0;
        while x < w {
            // Skip background runs a chunk at a time (the common case by far).
            if x + SKIP <= w && fg.none_in(&row[x..x + SKIP]) {
                x += SKIP;
                continue;
            }
            if fg.has(row[x]) && !visited[y * w + x] {
                let boundary = trace_boundary(px, w, h, fg, x, y);
                let mut blob = Blob {
                    bbox_px: bounding_box(&boundary),
                    boundary,
                    area_px: 0,
                    sum_x: 0,
                    sum_y: 0,
                };
                accumulate(px, w, h, fg, &mut visited, &mut stack, x, y, &mut blob);
                blobs.push(blob);
            }
            x += 1;
        }
    }
    blobs
}

/// Moore-neighbour tracing from the first pixel of a blob (its west neighbour is
/// background), clockwise on screen, until the trace re-enters its start the way it
/// first left it.
fn trace_boundary(
    px: &[u8],
    w: usize,
    h: usize,
    fg: Foreground,
    x: usize,
    y: usize,
) -> Vec<[u32; 2]> {
    let is_fg = |x: i32, y: i32| -> bool {
        x >= 0
            && y >= 0
            && (x as usize) < w
            && (y as usize) < h
            && fg.has(px[y as usize * w + x as usize])
    };
    let start = (x as i32, y as i32);
    let mut boundary = vec![[x as u32, y as u32]];
    let mut p = start;
    let mut back = 0usize; // west of the start is background
    let mut first_step: Option<(i32, i32)> = None;
    // A boundary pixel is visited at most four times.
    let cap = 4 * (w * h).max(16);
    for _ in 0..cap {
        let mut next = None;
        for k in 1..=8 {
            let d = (back + k) % 8;
            let q = (p.0 + NEIGHBOURS[d].0, p.1 + NEIGHBOURS[d].1);
            if is_fg(q.0, q.1) {
                // The neighbour examined just before q is background: backtrack to it.
                let prev = (back + k + 7) % 8;
                let b = (p.0 + NEIGHBOURS[prev].0, p.1 + NEIGHBOURS[prev].1);
                next = Some((q, direction_of(b.0 - q.0, b.1 - q.1)));
                break;
            }
        }
        let Some((q, b)) = next else {
            break; // an isolated pixel
        };
        if p == start {
            match first_step {
                None => first_step = Some(q),
                Some(f) if f == q => break,
                Some(_) => {}
            }
        }
        boundary.push([q.0 as u32, q.1 as u32]);
        p = q;
        back = b;
    }
    // The trace ends back at the start pixel, which is already first in the list.
    if boundary.len() > 1 && boundary.last() == boundary.first() {
        boundary.pop();
    }
    boundary
}

fn bounding_box(boundary: &[[u32; 2]]) -> [u32; 4] {
    let mut b = [u32::MAX, u32::MAX, 0, 0];
    for &[x, y] in boundary {
        b[0] = b[0].min(x);
        b[1] = b[1].min(y);
        b[2] = b[2].max(x + 1);
        b[3] = b[3].max(y + 1);
    }
    b
}

/// The chapter's row-wise accumulation of eq. (1): from a seed, add the run of unvisited
/// foreground pixels to its left and right, paint them visited, and carry on from the
/// rows above and below the run (8-connected) until no new pixel is found.
#[allow(clippy::too_many_arguments)]
fn accumulate(
    px: &[u8],
    w: usize,
    h: usize,
    fg: Foreground,
    visited: &mut [bool],
    stack: &mut Vec<(usize, usize)>,
    x: usize,
    y: usize,
    blob: &mut Blob,
) {
    stack.clear();
    stack.push((x, y));
    let open = |i: usize, visited: &[bool]| fg.has(px[i]) && !visited[i];
    while let Some((sx, sy)) = stack.pop() {
        let row = sy * w;
        if !open(row + sx, visited) {
            continue;
        }
        let mut left = sx;
        while left > 0 && open(row + left - 1, visited) {
            left -= 1;
        }
        let mut right = sx;
        while right + 1 < w && open(row + right + 1, visited) {
            right += 1;
        }
        for v in &mut visited[row + left..=row + right] {
            *v = true;
        }
        let n = (right - left + 1) as u64;
        blob.area_px += n;
        blob.sum_x += (left as u64 + right as u64) * n / 2;
        blob.sum_y += sy as u64 * n;
        // Seed every run of the rows above and below that touches this one diagonally.
        let lo = left.saturating_sub(1);
        let hi = (right + 1).min(w - 1);
        for ny in [sy.wrapping_sub(1), sy + 1] {
            if ny >= h {
                continue;
            }
            let nrow = ny * w;
            let mut in_run = false;
            for nx in lo..=hi {
                if open(nrow + nx, visited) {
                    if !in_run {
                        stack.push((nx, ny));
                        in_run = true;
                    }
                } else {
                    in_run = false;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(rows: &[&str]) -> GrayImage {
        GrayImage::from_fn(rows[0].len() as u32, rows.len() as u32, |x, y| {
            image::Luma([if rows[y as usize].as_bytes()[x as usize] == b'#' {
                200
            } else {
                10
            }])
        })
    }

    #[test]
    fn traces_clockwise_from_the_first_pixel() {
        let img = frame(&[".....", ".###.", ".###.", ".###.", "....."]);
        let blobs = find_blobs(&img, 100);
        assert_eq!(blobs.len(), 1);
        let b = &blobs[0];
        assert_eq!(b.boundary[0], [1, 1]);
        assert_eq!(
            b.boundary[1],
            [2, 1],
            "clockwise on screen goes right along the top"
        );
        assert_eq!(b.boundary.len(), 8);
        assert_eq!(b.area_px, 9);
        assert_eq!(b.bbox_px, [1, 1, 4, 4]);
        assert_eq!(b.centroid_px(), [2.5, 2.5]);
    }

    #[test]
    fn concave_and_holed_blobs_are_counted_once() {
        let img = frame(&[
            "..........",
            ".#.#.####.",
            ".#.#.#..#.",
            ".###.####.",
            "..........",
        ]);
        let blobs = find_blobs(&img, 100);
        assert_eq!(blobs.len(), 2);
        assert_eq!(blobs[0].area_px, 7);
        assert_eq!(blobs[1].area_px, 10);
    }

    #[test]
    fn single_pixels_and_diagonal_chains_are_blobs() {
        let img = frame(&["#....", ".#...", "..#..", ".....", "....#"]);
        let blobs = find_blobs(&img, 100);
        assert_eq!(blobs.len(), 2);
        assert_eq!(blobs[0].area_px, 3);
        assert_eq!(blobs[1].boundary, vec![[4, 4]]);
    }
}
