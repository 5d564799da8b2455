//! The offscreen outputs' files, each written atomically ([`crate::atomic`]): PNG images and text,
//! the output folder checked before any GPU work, and numbered PNG frames ([`PngSink`]).

use super::{FrameSink, OffscreenError};
use crate::atomic::{PngCompression, PngError};
use image::RgbaImage;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The file name of frame `index`: `frame_00000.png`.
pub fn frame_file_name(index: usize) -> String {
    format!("frame_{index:05}.png")
}

/// Writes `image` to `path` as a PNG compressed for size ([`crate::atomic::write_png`]): figures.
pub fn write_png_atomic(path: &Path, image: &RgbaImage) -> Result<(), OffscreenError> {
    write_png(path, image.as_raw(), image.dimensions(), PngCompression::Small)
}

/// Writes `rgba` (`size` pixels) to `path` as a PNG, atomically, naming `path` in any error.
fn write_png(path: &Path, rgba: &[u8], size: (u32, u32), compression: PngCompression) -> Result<(), OffscreenError> {
    crate::atomic::write_png(path, rgba, size, image::ExtendedColorType::Rgba8, compression).map_err(|e| match e {
        PngError::Io(source) => OffscreenError::Write {
            path: path.to_owned(),
            source,
        },
        PngError::Encode(source) => OffscreenError::Encode {
            path: path.to_owned(),
            source,
        },
    })
}

/// Writes `text` to `path` atomically ([`crate::atomic::write_atomically`]).
pub fn write_text_atomic(path: &Path, text: &str) -> Result<(), OffscreenError> {
    crate::atomic::write_atomically(path, text.as_bytes()).map_err(|source| OffscreenError::Write {
        path: path.to_owned(),
        source,
    })
}

/// Makes sure `dir` can take frames: creates it if missing; an existing non-directory or an
/// unwritable directory is an error. Called before any GPU work.
pub fn prepare_output_dir(dir: &Path) -> Result<(), OffscreenError> {
    if dir.exists() && !dir.is_dir() {
        return Err(OffscreenError::NotADirectory(dir.to_owned()));
    }
    std::fs::create_dir_all(dir).map_err(|source| OffscreenError::CreateDir {
        path: dir.to_owned(),
        source,
    })?;
    // An unnamed temporary file: nothing to clean up, and no name another writer could take.
    let written = tempfile::tempfile_in(dir).and_then(|mut f| f.write_all(b"ok"));
    written.map_err(|source| OffscreenError::NotWritable {
        path: dir.to_owned(),
        source,
    })
}

/// Writes each frame as `DIR/frame_NNNNN.png`, atomically, with fast PNG settings.
pub struct PngSink {
    dir: PathBuf,
}

impl PngSink {
    /// A sink writing into `dir`, which [`prepare_output_dir`] has checked.
    pub fn new(dir: impl Into<PathBuf>) -> Self {
        Self { dir: dir.into() }
    }
}

impl FrameSink for PngSink {
    fn frame(&mut self, index: usize, size: (u32, u32), rgba: &[u8]) -> Result<(), OffscreenError> {
        write_png(&self.dir.join(frame_file_name(index)), rgba, size, PngCompression::Fast)
    }

    fn finish(self: Box<Self>) -> Result<(), OffscreenError> {
        Ok(())
    }
}
