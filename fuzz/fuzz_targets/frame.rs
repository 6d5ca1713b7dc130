//! The frame decoder (PNG, PGM): an image within the size limit or a `FrameError`.

use twin::io::frame::decode;

fn main() {
    afl::fuzz!(|data: &[u8]| {
        if let Ok(img) = decode(data) {
            assert_eq!(
                img.as_raw().len() as u64,
                u64::from(img.width()) * u64::from(img.height()),
                "a decoded frame's buffer does not match its size"
            );
        }
    });
}
