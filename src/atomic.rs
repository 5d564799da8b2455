//! Atomic file output, the one way every writer here (CSV, PNG frames, screenshots, saved scenarios)
//! puts a file on disk: the bytes go to a temporary file beside the destination, are flushed and synced,
//! and the temporary is renamed over the destination. A reader never sees half a file, and a failure
//! (full disk, quota, an unwritable folder) leaves no partial file: the temporary is removed.

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// A file being written under a temporary name; [`AtomicFile::commit`] moves it into place. Dropped
/// without a commit, it removes the temporary.
pub struct AtomicFile {
    tmp: PathBuf,
    dest: PathBuf,
    file: Option<BufWriter<File>>,
}

fn with_path(e: io::Error, what: &str, path: &Path) -> io::Error {
    io::Error::new(e.kind(), format!("{what} {}: {e}", path.display()))
}

impl AtomicFile {
    /// Starts writing `dest`. Fails, with a message naming the path, when `dest` is a folder, its folder
    /// does not exist or is not a folder, or no file can be created there.
    pub fn create(dest: &Path) -> io::Result<Self> {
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
        let name = dest
            .file_name()
            .ok_or_else(|| io::Error::new(io::ErrorKind::InvalidInput, format!("{} names no file", dest.display())))?;
        let tmp = parent.join(format!(".{}.{}.tmp", name.to_string_lossy(), std::process::id()));
        let file = File::create(&tmp).map_err(|e| with_path(e, "cannot write in", &parent))?;
        Ok(Self {
            tmp,
            dest: dest.to_path_buf(),
            file: Some(BufWriter::with_capacity(1 << 18, file)),
        })
    }

    /// The destination this file will be moved to.
    pub fn dest(&self) -> &Path {
        &self.dest
    }

    fn out(&mut self) -> &mut BufWriter<File> {
        self.file.as_mut().expect("the file is present until commit")
    }

    /// Flushes and syncs the data (so a full disk shows here, not later), then renames the temporary
    /// into place. On failure the temporary is removed and the destination is untouched.
    pub fn commit(mut self) -> io::Result<()> {
        let file = self.file.take().expect("the file is present until commit");
        let result = (|| {
            let file = file.into_inner().map_err(io::IntoInnerError::into_error)?;
            file.sync_all()?;
            drop(file);
            std::fs::rename(&self.tmp, &self.dest)
        })();
        if result.is_err() {
            // Best effort: the temporary is ours and worthless after a failure.
            let _ = std::fs::remove_file(&self.tmp);
        }
        result.map_err(|e| with_path(e, "writing", &self.dest))
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let dest = self.dest.clone();
        self.out().write(buf).map_err(|e| with_path(e, "writing", &dest))
    }

    fn flush(&mut self) -> io::Result<()> {
        let dest = self.dest.clone();
        self.out().flush().map_err(|e| with_path(e, "writing", &dest))
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if let Some(file) = self.file.take() {
            // Not committed: discard what was written (into_parts drops the buffer unwritten).
            drop(file.into_parts());
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// Writes `bytes` to `path` atomically (see the module documentation).
pub fn write_atomically(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let mut f = AtomicFile::create(path)?;
    f.write_all(bytes)?;
    f.commit()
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
}
