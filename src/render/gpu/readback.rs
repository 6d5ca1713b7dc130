//! The copy of the sensor's 8-bit output to the host, as a greyscale image.

use super::super::error::RenderError;
use super::Result;
use image::GrayImage;

/// A buffer the output is copied into, its rows padded to the copy alignment.
pub(super) struct Readback {
    buffer: wgpu::Buffer,
    /// Bytes per row in the buffer: the frame's width, rounded up to the alignment.
    padded_row: u32,
}

impl Readback {
    /// A buffer for frames of `w` x `h` px.
    pub(super) fn new(device: &wgpu::Device, w: u32, h: u32) -> Readback {
        let padded_row =
            w.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size: u64::from(padded_row) * u64::from(h),
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Readback { buffer, padded_row }
    }

    /// Records the copy of `output` (`w` x `h` px) into the buffer.
    pub(super) fn copy(
        &self,
        enc: &mut wgpu::CommandEncoder,
        output: &wgpu::Texture,
        w: u32,
        h: u32,
    ) {
        enc.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: output,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &self.buffer,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(self.padded_row),
                    rows_per_image: Some(h),
                },
            },
            wgpu::Extent3d {
                width: w,
                height: h,
                depth_or_array_layers: 1,
            },
        );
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
