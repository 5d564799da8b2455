//! Atomic file output, the one way every writer here (CSV, PNG frames, GIF, MP4, MCAP, screenshots,
//! saved scenarios) puts a file on disk: the bytes go to a temporary file beside the destination, made
//! by `tempfile` with a random name and `O_EXCL` (so it never follows a planted symlink and two writers
//! of one destination never share a temporary), are flushed and synced, the temporary is renamed over
//! the destination, and the folder is synced so the rename itself survives a crash. A reader never sees
//! half a file, and a failure (full disk, quota, an unwritable folder) leaves no partial file: the
//! temporary is removed. [`write_png`] is the one way a PNG is written.

use std::fs::File;
use std::io::{self, BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use tempfile::NamedTempFile;

/// A file being written under a temporary name; [`AtomicFile::commit`] moves it into place. Dropped
/// without a commit, it removes the temporary.
pub struct AtomicFile {
    dest: PathBuf,
    file: BufWriter<NamedTempFile>,
}

fn with_path(e: io::Error, what: &str, path: &Path) -> io::Error {
    io::Error::new(e.kind(), format!("{what} {}: {e}", path.display()))
}

/// The folder `dest` goes in, checked: it exists and is a folder, and `dest` is not a folder itself.
/// The errors name the path and say what to do.
pub fn target_folder(dest: &Path) -> io::Result<PathBuf> {
    if dest.is_dir() {
        return Err(io::Error::new(
            io::ErrorKind::IsADirectory,
            format!("{} is a directory; give a file name", dest.display()),
        ));
    }
    let parent = match dest.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if parent.exists() && !parent.is_dir() {
        return Err(io::Error::new(
            io::ErrorKind::NotADirectory,
            format!(
                "{} is not a folder, so {} cannot be written",
                parent.display(),
                dest.display()
            ),
        ));
    }
    if !parent.is_dir() {
        return Err(io::Error::new(
            io::ErrorKind::NotFound,
            format!("folder {} does not exist; create it first", parent.display()),
        ));
    }
    if dest.file_name().is_none() {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("{} names no file", dest.display()),
        ));
    }
    Ok(parent)
}

/// A temporary file in `dest`'s folder ([`target_folder`]), named `.NAME.XXXXXX` plus `suffix` so a
/// listing shows what it is becoming; for writers that hand the path to another program (ffmpeg)
/// and move it into place with [`persist`].
pub fn temporary_beside(dest: &Path, suffix: &str) -> io::Result<NamedTempFile> {
    let parent = target_folder(dest)?;
    let name = dest.file_name().expect("target_folder checked that dest names a file");
    let prefix = format!(".{}.", name.to_string_lossy());
    let mut builder = tempfile::Builder::new();
    builder.prefix(&prefix).suffix(suffix);
    // tempfile makes its files private (0600); an output gets the mode `File::create` gives, 0666 less
    // the umask, as it did before it was written atomically.
    #[cfg(unix)]
    builder.permissions(std::os::unix::fs::PermissionsExt::from_mode(0o666));
    builder
        .tempfile_in(&parent)
        .map_err(|e| with_path(e, "cannot write in", &parent))
}

/// Syncs `file`'s data, renames it over `dest` and syncs the folder, so after a crash `dest` is
/// either the old file or the whole new one. On failure the temporary is removed.
pub fn persist(file: NamedTempFile, dest: &Path) -> io::Result<()> {
    let result = file
        .as_file()
        .sync_all()
        .and_then(|()| file.persist(dest).map(drop).map_err(|e| e.error))
        .and_then(|()| sync_folder(dest));
    result.map_err(|e| with_path(e, "writing", dest))
}

/// Syncs the folder holding `path`, which makes a rename into it durable.
fn sync_folder(path: &Path) -> io::Result<()> {
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    File::open(parent)?.sync_all()
}

impl AtomicFile {
    /// Starts writing `dest`. Fails, with a message naming the path, when `dest` is a folder, its folder
    /// does not exist or is not a folder, or no file can be created there.
    pub fn create(dest: &Path) -> io::Result<Self> {
        let tmp = temporary_beside(dest, ".tmp")?;
        Ok(Self {
            dest: dest.to_path_buf(),
            file: BufWriter::with_capacity(1 << 18, tmp),
        })
    }

    /// The destination this file will be moved to.
    pub fn dest(&self) -> &Path {
        &self.dest
    }

    /// Flushes and syncs the data (so a full disk shows here, not later), renames the temporary into
    /// place and syncs the folder. On failure the temporary is removed and the destination is untouched.
    pub fn commit(self) -> io::Result<()> {
        let dest = self.dest;
        let tmp = self
            .file
            .into_inner()
            .map_err(|e| with_path(e.into_error(), "writing", &dest))?;
        persist(tmp, &dest)
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.file.write(buf).map_err(|e| with_path(e, "writing", &self.dest))
    }

    fn flush(&mut self) -> io::Result<()> {
        self.file.flush().map_err(|e| with_path(e, "writing", &self.dest))
    }
}

/// Seeking flushes the buffer first (`BufWriter`'s rule): for writers that patch what they wrote, such
/// as MCAP's summary offsets.
impl Seek for AtomicFile {
    fn seek(&mut self, pos: SeekFrom) -> io::Result<u64> {
        self.file.seek(pos).map_err(|e| with_path(e, "writing", &self.dest))
    }
}

/// Writes `bytes` to `path` atomically (see the module documentation).
pub fn write_atomically(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let mut f = AtomicFile::create(path)?;
    f.write_all(bytes)?;
    f.commit()
}

/// How hard [`write_png`] compresses: `Fast` for what is written by the thousand or while a window
/// waits (frames, screenshots), `Default` for the `image` crate's defaults (what its `save` writes), `Small` for what is
/// written once and kept (figures).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PngCompression {
    Fast,
    Default,
    Small,
}

/// Why [`write_png`] failed: the file, or the encoding.
#[derive(Debug, thiserror::Error)]
pub enum PngError {
    #[error(transparent)]
    Io(#[from] io::Error),
    #[error(transparent)]
    Encode(#[from] image::ImageError),
}

/// Writes `pixels` (`size.0 * size.1` pixels of `color`, row by row from the top) to `path` as a PNG,
/// atomically (see the module documentation).
pub fn write_png(
    path: &Path,
    pixels: &[u8],
    size: (u32, u32),
    color: image::ExtendedColorType,
    compression: PngCompression,
) -> Result<(), PngError> {
    use image::ImageEncoder;
    use image::codecs::png::{CompressionType, FilterType, PngEncoder};
    let (level, filter) = match compression {
        PngCompression::Fast => (CompressionType::Fast, FilterType::Up),
        PngCompression::Default => (CompressionType::default(), FilterType::default()),
        PngCompression::Small => (CompressionType::Best, FilterType::Adaptive),
    };
    let mut out = AtomicFile::create(path)?;
    PngEncoder::new_with_quality(&mut out, level, filter).write_image(pixels, size.0, size.1, color)?;
    out.commit()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("vrcsim-atomic-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn entries(d: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn commit_replaces_the_destination_and_leaves_no_temporary() {
        let d = dir("commit");
        let p = d.join("out.txt");
        std::fs::write(&p, "old").unwrap();
        write_atomically(&p, b"new").unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "new");
        assert_eq!(entries(&d), ["out.txt"]);
    }

    #[test]
    fn dropping_without_commit_leaves_the_old_file_alone() {
        let d = dir("drop");
        let p = d.join("out.txt");
        std::fs::write(&p, "old").unwrap();
        let mut f = AtomicFile::create(&p).unwrap();
        f.write_all(&[b'x'; 1 << 20]).unwrap();
        drop(f);
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "old");
        assert_eq!(entries(&d), ["out.txt"]);
    }

    #[test]
    fn unwritable_targets_are_named() {
        let d = dir("bad");
        let file = d.join("plain");
        std::fs::write(&file, "x").unwrap();
        let e = AtomicFile::create(&file.join("out.txt")).err().unwrap().to_string();
        assert!(e.contains("is not a folder"), "{e}");
        let e = AtomicFile::create(&d.join("missing/out.txt"))
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("does not exist"), "{e}");
        let e = AtomicFile::create(&d).err().unwrap().to_string();
        assert!(e.contains("is a directory"), "{e}");
        assert_eq!(entries(&d), ["plain"]);
    }

    #[cfg(unix)]
    #[test]
    fn a_written_file_has_the_mode_a_created_file_has() {
        use std::os::unix::fs::PermissionsExt;
        let d = dir("mode");
        let plain = d.join("plain.txt");
        std::fs::write(&plain, "x").unwrap();
        let p = d.join("out.txt");
        write_atomically(&p, b"x").unwrap();
        let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode(&p), mode(&plain));
    }

    #[test]
    fn two_writers_of_one_destination_never_share_a_temporary() {
        let d = dir("two");
        let p = d.join("out.txt");
        let mut a = AtomicFile::create(&p).unwrap();
        let mut b = AtomicFile::create(&p).unwrap();
        a.write_all(b"from a").unwrap();
        b.write_all(b"from b").unwrap();
        a.flush().unwrap();
        b.flush().unwrap();
        assert_eq!(entries(&d).len(), 2, "one temporary each: {:?}", entries(&d));
        a.commit().unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "from a");
        b.commit().unwrap();
        assert_eq!(
            std::fs::read_to_string(&p).unwrap(),
            "from b",
            "the last commit wins, whole"
        );
        assert_eq!(entries(&d), ["out.txt"]);
    }
}
