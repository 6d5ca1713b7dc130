//! The sensor's 8-bit output and its copy to the host, as a greyscale image.

use super::super::error::RenderError;
use super::Result;
use image::GrayImage;

/// The buffer the sensor pass writes the frame into and the one it is copied into to be
/// mapped (a storage buffer cannot be), rows padded to whole words.
pub(super) struct Readback {
    /// What the sensor pass writes, four pixels a word.
    pub grey: wgpu::Buffer,
    buffer: wgpu::Buffer,
    /// Bytes per row in the buffers: the frame's width, rounded up to whole words.
    padded_row: u32,
}

impl Readback {
    /// A buffer for frames of `w` x `h` px.
    pub(super) fn new(device: &wgpu::Device, w: u32, h: u32) -> Readback {
        let padded_row = w.div_ceil(4) * 4;
        let buffer = |label, usage| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: u64::from(padded_row) * u64::from(h),
                usage,
                mapped_at_creation: false,
            })
        };
        use wgpu::BufferUsages as B;
        Readback {
            grey: buffer("grey", B::STORAGE | B::COPY_SRC | B::COPY_DST),
            buffer: buffer("readback", B::MAP_READ | B::COPY_DST),
            padded_row,
        }
    }

    /// The words in a row of [`Readback::grey`].
    pub(super) fn row_words(&self) -> u32 {
        self.padded_row / 4
    }

    /// Records the copy of the sensor's frame into the mapped buffer.
    pub(super) fn copy(&self, enc: &mut wgpu::CommandEncoder) {
        enc.copy_buffer_to_buffer(&self.grey, 0, &self.buffer, 0, None);
    }

    /// Waits for the submitted copy and reads the `w` x `h` px frame back.
    pub(super) fn read(&self, device: &wgpu::Device, w: u32, h: u32) -> Result<GrayImage> {
        let slice = self.buffer.slice(..);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| RenderError::device("waiting for the GPU", e))?;
        rx.recv()
            .map_err(|e| RenderError::device("the readback", e))?
            .map_err(|e| RenderError::device("mapping the readback buffer", e))?;
        let mut pixels = Vec::with_capacity((w * h) as usize);
        {
            let data = slice
                .get_mapped_range()
                .map_err(|e| RenderError::device("reading back", e))?;
            for row in data.chunks(self.padded_row as usize).take(h as usize) {
                pixels.extend_from_slice(&row[..w as usize]);
            }
        }
        self.buffer.unmap();
        GrayImage::from_raw(w, h, pixels)
            .ok_or_else(|| RenderError::device("the readback", "its size does not match the frame"))
    }
}
