//! Guards the promise that no frame makes the recognizer panic: arbitrary grey levels,
//! saturated blocks, one-pixel lines and speckle at the smallest accepted frame sizes,
//! where boundary tracing, LED refinement and the histogram meet their edge cases
//! (blobs at the border, single pixels, no background at all).

use proptest::prelude::*;
use twin::vision::{Calibration, recognize};

fn frame_strategy() -> impl Strategy<Value = image::GrayImage> {
    (64u32..100, 64u32..100, any::<u64>(), 0u8..4).prop_map(|(w, h, seed, kind)| {
        let mut state = seed | 1;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let mut img = image::GrayImage::new(w, h);
        for p in img.pixels_mut() {
            let r = next();
            p.0[0] = match kind {
                0 => r as u8, // uniform noise
                1 => {
                    if r % 7 == 0 {
                        255
                    } else {
                        30
                    }
                } // sparse saturated speckle
                2 => {
                    if r % 3 == 0 {
                        200
                    } else {
                        20
                    }
                } // dense speckle
                _ => ((r % 4) * 85) as u8, // four levels
            };
        }
        // A few solid blocks, some touching the border.
        for _ in 0..(next() % 5) {
            let (x0, y0) = ((next() % w as u64) as u32, (next() % h as u64) as u32);
            let (bw, bh) = (1 + (next() % 30) as u32, 1 + (next() % 30) as u32);
            let v = (next() % 256) as u8;
            for y in y0..(y0 + bh).min(h) {
                for x in x0..(x0 + bw).min(w) {
                    img.put_pixel(x, y, image::Luma([v]));
                }
            }
        }
        img
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn recognize_returns_on_any_frame(img in frame_strategy()) {
        let rec = recognize(&img, &Calibration::default());
        for p in &rec.pieces {
            prop_assert!(p.descriptor.bof.iter().all(|v| v.is_finite() && *v >= 0.0 && *v <= 1.0));
            prop_assert!(p.confidence.is_finite());
        }
    }
}
