//! Output files written whole or not at all: into a temporary file beside the target, renamed
//! over it once complete, so that a signal, a crash or a full disk never leaves a truncated file
//! under the final name. A target that exists and is not a regular file (`/dev/stdout`, a FIFO,
//! `/dev/full`) is written in place: renaming over it would replace the device.

use std::fs::File;
use std::io;
use std::path::{Path, PathBuf};
use tempfile::NamedTempFile;

enum Sink {
    Temp(NamedTempFile),
    Direct(File),
    /// A device written by a backend that goes by the file's suffix (a plot): it draws into a
    /// temporary file of that suffix, copied onto the device at the commit.
    Relay(NamedTempFile, File),
}

pub struct AtomicFile {
    sink: Sink,
    path: PathBuf,
}

impl AtomicFile {
    /// Opens `path` for writing; `suffix` is the temporary file's (a plot's backend goes by it).
    /// An error here is the path's: a folder that does not exist or cannot be written.
    pub fn create_with_suffix(path: &Path, suffix: &str) -> io::Result<Self> {
        // A link is followed: the file it names is replaced, never the link itself (a rename
        // over `/dev/stdout` would put a file where the system's link was).
        let resolved;
        let path = if std::fs::symlink_metadata(path).is_ok_and(|m| m.is_symlink()) {
            // A link to a file not yet there: the file it names, beside the link.
            let named = || {
                let dir = path.parent().unwrap_or(Path::new("."));
                std::fs::read_link(path).map(|t| dir.join(t))
            };
            resolved = std::fs::canonicalize(path).or_else(|_| named())?;
            resolved.as_path()
        } else {
            path
        };
        let in_place = std::fs::metadata(path).is_ok_and(|m| !m.is_file());
        let sink = if in_place && suffix != ".tmp" {
            let temp = tempfile::Builder::new().suffix(suffix).tempfile()?;
            Sink::Relay(temp, File::create(path)?)
        } else if in_place {
            Sink::Direct(File::create(path)?)
        } else {
            let dir = match path.parent() {
                Some(d) if !d.as_os_str().is_empty() => d,
                _ => Path::new("."),
            };
            let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("out");
            // `.NAME.XXXXXX.suffix` must fit in 255 bytes however long the target's name is.
            let keep = 255usize.saturating_sub(suffix.len() + 16);
            let cut = (0..=keep.min(name.len()))
                .rev()
                .find(|&i| name.is_char_boundary(i))
                .unwrap_or(0);
            let name = name.get(..cut).unwrap_or("out");
            // The folder's own error, not the temporary file's (whose name means nothing).
            std::fs::metadata(dir)?;
            Sink::Temp(
                tempfile::Builder::new()
                    .prefix(&format!(".{name}."))
                    .suffix(suffix)
                    // What File::create gives under the usual umask, not a temporary's 0600.
                    .permissions(std::os::unix::fs::PermissionsExt::from_mode(0o644))
                    .tempfile_in(dir)?,
            )
        };
        Ok(Self {
            sink,
            path: path.to_path_buf(),
        })
    }

    pub fn create(path: &Path) -> io::Result<Self> {
        Self::create_with_suffix(path, ".tmp")
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Where the bytes go until `commit` (the target itself when written in place).
    pub fn working_path(&self) -> &Path {
        match &self.sink {
            Sink::Temp(t) | Sink::Relay(t, _) => t.path(),
            Sink::Direct(_) => &self.path,
        }
    }

    pub fn file(&mut self) -> &mut File {
        match &mut self.sink {
            Sink::Temp(t) | Sink::Relay(t, _) => t.as_file_mut(),
            Sink::Direct(f) => f,
        }
    }

    /// The file under its name, complete; a write error of the system's (a full disk).
    pub fn commit(self) -> io::Result<()> {
        match self.sink {
            Sink::Temp(t) => {
                t.as_file().sync_data()?;
                t.persist(&self.path).map(|_| ()).map_err(|e| e.error)
            }
            Sink::Direct(f) => f.sync_data().or(Ok(())),
            Sink::Relay(t, mut f) => {
                std::io::copy(&mut File::open(t.path())?, &mut f)?;
                io::Write::flush(&mut f)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    #[test]
    fn the_target_appears_only_complete() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("out.csv");
        let mut a = AtomicFile::create(&p).unwrap();
        a.file().write_all(b"half").unwrap();
        assert!(
            !p.exists(),
            "nothing under the final name before the commit"
        );
        a.file().write_all(b" and whole").unwrap();
        a.commit().unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "half and whole");
        // Dropped without a commit (a failed run): the old file stays, no temporary is left.
        let mut b = AtomicFile::create(&p).unwrap();
        b.file().write_all(b"truncated").unwrap();
        drop(b);
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "half and whole");
        assert_eq!(std::fs::read_dir(d.path()).unwrap().count(), 1);
        assert!(AtomicFile::create(&d.path().join("no/such/dir/x.csv")).is_err());
    }

    #[test]
    fn a_link_is_followed_not_replaced() {
        let d = tempfile::tempdir().unwrap();
        let real = d.path().join("real.csv");
        let link = d.path().join("link.csv");
        std::os::unix::fs::symlink(&real, &link).unwrap();
        let mut a = AtomicFile::create(&link).unwrap();
        a.file().write_all(b"x").unwrap();
        a.commit().unwrap();
        assert!(std::fs::symlink_metadata(&link).unwrap().is_symlink());
        assert_eq!(std::fs::read(&real).unwrap(), b"x");
    }

    #[test]
    fn a_name_of_255_bytes_is_written() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join(format!("{}.blf", "é".repeat(125)));
        let mut a = AtomicFile::create_with_suffix(&p, ".blf").unwrap();
        a.file().write_all(b"x").unwrap();
        a.commit().unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"x");
    }

    #[test]
    fn a_device_is_written_in_place() {
        let mut a = AtomicFile::create(Path::new("/dev/null")).unwrap();
        a.file().write_all(b"x").unwrap();
        assert_eq!(a.working_path(), Path::new("/dev/null"));
        a.commit().unwrap();
        assert!(
            std::fs::metadata("/dev/null")
                .unwrap()
                .file_type()
                .is_char_device_like()
        );
    }

    trait CharDev {
        fn is_char_device_like(&self) -> bool;
    }
    impl CharDev for std::fs::FileType {
        fn is_char_device_like(&self) -> bool {
            use std::os::unix::fs::FileTypeExt;
            self.is_char_device()
        }
    }
}
