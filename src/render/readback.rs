//! Reading textures back from the GPU: a texture is copied into a mappable buffer whose rows are
//! padded to `wgpu::COPY_BYTES_PER_ROW_ALIGNMENT` (256 bytes), the buffer is mapped once its
//! submission is done, and the padding is stripped row by row. The offscreen renderer, the window's
//! screenshots and the software presenter all read back this way.

/// Bytes per row of a readback buffer: `width * 4` rounded up to 256.
pub fn padded_bytes_per_row(width: u32) -> u32 {
    let align = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    (width * 4).div_ceil(align) * align
}

/// A buffer to read a frame of `size` (BGRA or RGBA, 8 bits a channel) back through, its rows padded to
/// [`padded_bytes_per_row`].
pub fn readback_buffer(device: &wgpu::Device, label: &str, size: (u32, u32)) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: u64::from(padded_bytes_per_row(size.0)) * u64::from(size.1),
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    })
}

/// Records a copy of the top-left `size` of `texture` into `buffer` (a [`readback_buffer`] of that
/// size), its rows padded to [`padded_bytes_per_row`].
pub fn copy_to_readback(
    encoder: &mut wgpu::CommandEncoder,
    texture: &wgpu::Texture,
    buffer: &wgpu::Buffer,
    size: (u32, u32),
) {
    encoder.copy_texture_to_buffer(
        texture.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(padded_bytes_per_row(size.0)),
                rows_per_image: Some(size.1),
            },
        },
        wgpu::Extent3d {
            width: size.0,
            height: size.1,
            depth_or_array_layers: 1,
        },
    );
}

/// Maps all of `buffer` for reading once `submission` (which fills it) is done, and waits for both.
pub fn map_when_done(
    device: &wgpu::Device,
    buffer: &wgpu::Buffer,
    submission: wgpu::SubmissionIndex,
) -> Result<(), String> {
    let (tx, rx) = std::sync::mpsc::channel();
    buffer.slice(..).map_async(wgpu::MapMode::Read, move |r| {
        // The receiver waits below; if it is gone there is nobody to tell.
        let _ = tx.send(r);
    });
    device
        .poll(wgpu::PollType::Wait {
            submission_index: Some(submission),
            timeout: None,
        })
        .map_err(|e| e.to_string())?;
    rx.recv()
        .map_err(|_| "the buffer was never mapped".to_owned())?
        .map_err(|e| e.to_string())
}

/// Appends the rows of a mapped readback buffer of `size` to `out`, each without its padding.
pub fn strip_padding(padded: &[u8], size: (u32, u32), out: &mut Vec<u8>) {
    let row = size.0 as usize * 4;
    out.reserve(row * size.1 as usize);
    for chunk in padded
        .chunks(padded_bytes_per_row(size.0) as usize)
        .take(size.1 as usize)
    {
        out.extend_from_slice(&chunk[..row]);
    }
}
