//! Safe writes: a file is written to a temporary file beside it (a short name, so that a
//! target name of up to 255 bytes works) and renamed over the target; a target that is not a
//! regular file (a FIFO, a character device such as `/dev/null`, a terminal) is written into,
//! never renamed over; a symbolic link is followed (the file it names is replaced, the link
//! kept). Nothing is left behind on an error:
//!
//! - the writers stream into the temporary file through a 64 KiB buffer (no whole-file buffer
//!   in memory), and reserve every buffer they need fallibly (`super::try_collect`), so a
//!   write short of memory fails with "out of memory" and removes its temporary file instead
//!   of aborting and leaving it;
//! - the process's file-size limit (`ulimit -f`, read from `/proc/self/limits`) is checked
//!   before each write, so a write that would pass it fails with "file too large" (EFBIG)
//!   instead of raising SIGXFSZ, which would kill the process and leave the temporary file;
//! - a set of files (Triangle's five) is replaced all or none: each existing part is first
//!   kept under a backup name (a hard link, or a copy), and on any failed rename the parts
//!   already replaced are put back.

use std::fs::{File, OpenOptions};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use super::IoError;
use crate::limits::file_size_limit;

/// A unique short name for a temporary or backup file beside `target`.
fn sibling(target: &Path, kind: &str) -> PathBuf {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    target.with_file_name(format!(".kmg-{}-{n}.{kind}", std::process::id()))
}

/// The file actually replaced when `target` is written: a symbolic link's target.
fn resolve(target: &Path) -> PathBuf {
    match std::fs::symlink_metadata(target) {
        Ok(m) if m.file_type().is_symlink() => {
            std::fs::canonicalize(target).unwrap_or_else(|_| target.to_owned())
        }
        _ => target.to_owned(),
    }
}

/// What sits at a path now.
enum Existing {
    None,
    Regular(std::fs::Permissions),
    Folder,
    /// A FIFO, a device, a socket: written into, not replaced.
    Special,
}

fn existing(path: &Path) -> Existing {
    match std::fs::metadata(path) {
        Err(_) => Existing::None,
        Ok(m) if m.is_file() => Existing::Regular(m.permissions()),
        Ok(m) if m.is_dir() => Existing::Folder,
        Ok(_) => Existing::Special,
    }
}

fn too_large(limit: u64) -> io::Error {
    io::Error::new(
        io::ErrorKind::FileTooLarge,
        format!("file too large: the process's file-size limit (ulimit -f) is {limit} bytes"),
    )
}

/// The writer behind every format: the file (created at the first write), the file-size
/// limit checked before each write.
pub(crate) struct Sink {
    file: Option<BufWriter<File>>,
    /// Where the file goes: a fresh temporary file, or the special file itself.
    dest: PathBuf,
    /// Whether `dest` is a temporary file this sink creates (and must remove on error).
    temporary: bool,
    limit: Option<u64>,
    written: u64,
}

impl Sink {
    fn open(&mut self) -> io::Result<&mut BufWriter<File>> {
        if self.file.is_none() {
            let f = if self.temporary {
                OpenOptions::new()
                    .write(true)
                    .create_new(true)
                    .open(&self.dest)?
            } else {
                OpenOptions::new().write(true).open(&self.dest)?
            };
            self.file = Some(BufWriter::with_capacity(1 << 16, f));
        }
        Ok(self.file.as_mut().expect("opened above"))
    }

    fn finish(mut self) -> io::Result<()> {
        let temporary = self.temporary;
        let w = self.open()?;
        w.flush()?;
        if temporary {
            w.get_ref().sync_all()?;
        }
        Ok(())
    }
}

impl Write for Sink {
    fn write(&mut self, data: &[u8]) -> io::Result<usize> {
        if let Some(limit) = self.limit
            && self.written + data.len() as u64 > limit
        {
            return Err(too_large(limit));
        }
        self.open()?.write_all(data)?;
        self.written += data.len() as u64;
        Ok(data.len())
    }

    fn flush(&mut self) -> io::Result<()> {
        match &mut self.file {
            Some(f) => f.flush(),
            None => Ok(()),
        }
    }
}

/// What the format writers write into: a buffer in front of the sink, so that their many small
/// writes reach the sink (and its checks) in 64 KiB pieces; a concrete type, so the writers
/// are compiled for it.
pub(crate) type Out<'a> = BufWriter<&'a mut Sink>;

/// A file being written: either a temporary file to rename over `target`, or (for a special
/// file) `target` itself, already written.
pub(crate) struct Staged {
    /// The file to replace.
    pub target: PathBuf,
    /// The temporary file, if the target is to be replaced by renaming.
    pub temp: Option<PathBuf>,
    permissions: Option<std::fs::Permissions>,
}

impl Staged {
    /// Removes the temporary file.
    pub fn discard(&self) {
        if let Some(t) = &self.temp {
            let _ = std::fs::remove_file(t);
        }
    }
}

/// Writes through `body` into a temporary file beside `target` (or into `target` itself when
/// it is a special file and `special_ok`). `shown` is the path named in errors.
pub(crate) fn stage(
    shown: &Path,
    target: &Path,
    special_ok: bool,
    body: impl FnOnce(&mut Out<'_>) -> io::Result<()>,
) -> Result<Staged, IoError> {
    if target.file_name().is_none() {
        return Err(IoError::invalid(shown, "the path names no file"));
    }
    let real = resolve(target);
    let (dest, temporary, permissions) = match existing(&real) {
        Existing::Folder => {
            return Err(IoError::io(
                shown,
                io::Error::new(io::ErrorKind::IsADirectory, "is a folder"),
            ));
        }
        Existing::Special if special_ok => (real.clone(), false, None),
        Existing::Special => {
            return Err(IoError::invalid(
                shown,
                "is not a regular file (a FIFO or a device); this format writes several files, \
                 which must be regular files",
            ));
        }
        Existing::Regular(p) => (sibling(&real, "tmp"), true, Some(p)),
        Existing::None => (sibling(&real, "tmp"), true, None),
    };
    let mut sink = Sink {
        file: None,
        dest: dest.clone(),
        temporary,
        // The file-size limit does not apply to devices and FIFOs.
        limit: if temporary { file_size_limit() } else { None },
        written: 0,
    };
    let result = {
        let mut front = BufWriter::with_capacity(1 << 16, &mut sink);
        body(&mut front).and_then(|()| front.flush())
    }
    .and_then(|()| sink.finish());
    if let Err(e) = result {
        if temporary {
            let _ = std::fs::remove_file(&dest);
        }
        return Err(IoError::io(shown, e));
    }
    Ok(Staged {
        target: real,
        temp: temporary.then_some(dest),
        permissions,
    })
}

/// Renames a staged file over its target (nothing to do for a special file).
fn commit(staged: &Staged) -> io::Result<()> {
    let Some(temp) = &staged.temp else {
        return Ok(());
    };
    if let Some(p) = &staged.permissions {
        let _ = std::fs::set_permissions(temp, p.clone());
    }
    std::fs::rename(temp, &staged.target)
}

/// Writes one file safely (see the module's documentation).
pub(crate) fn write_one(
    path: &Path,
    body: impl FnOnce(&mut Out<'_>) -> io::Result<()>,
) -> Result<PathBuf, IoError> {
    let staged = stage(path, path, true, body)?;
    if let Err(e) = commit(&staged) {
        staged.discard();
        return Err(IoError::io(path, e));
    }
    Ok(path.to_owned())
}

/// What writes one file of a set.
pub(crate) type Body<'a> = Box<dyn FnOnce(&mut Out<'_>) -> io::Result<()> + 'a>;

/// Writes a set of files all or none: every part is staged, every existing part backed up,
/// then the parts are renamed in; on a failure the parts already replaced are restored.
pub(crate) fn write_set(parts: Vec<(PathBuf, Body<'_>)>) -> Result<Vec<PathBuf>, IoError> {
    let mut staged: Vec<(PathBuf, Staged)> = Vec::new();
    let discard_all = |staged: &[(PathBuf, Staged)]| {
        for (_, s) in staged {
            s.discard();
        }
    };
    for (path, body) in parts {
        match stage(&path, &path, false, body) {
            Ok(s) => staged.push((path, s)),
            Err(e) => {
                discard_all(&staged);
                return Err(e);
            }
        }
    }
    // Back up every part that exists, before anything is replaced.
    let mut backups: Vec<Option<PathBuf>> = Vec::new();
    let remove_backups = |backups: &[Option<PathBuf>]| {
        for b in backups.iter().flatten() {
            let _ = std::fs::remove_file(b);
        }
    };
    for (path, s) in &staged {
        if !s.target.exists() {
            backups.push(None);
            continue;
        }
        let backup = sibling(&s.target, "bak");
        let kept = std::fs::hard_link(&s.target, &backup)
            .or_else(|_| std::fs::copy(&s.target, &backup).map(|_| ()));
        if let Err(e) = kept {
            remove_backups(&backups);
            discard_all(&staged);
            return Err(IoError::io(
                path,
                io::Error::new(
                    e.kind(),
                    format!("cannot keep a copy of the old file to replace the set safely: {e}"),
                ),
            ));
        }
        backups.push(Some(backup));
    }
    for (i, (path, s)) in staged.iter().enumerate() {
        if let Err(e) = commit(s) {
            // Put back what was replaced; remove what was new.
            for (j, (_, done)) in staged[..i].iter().enumerate() {
                match &backups[j] {
                    Some(b) => {
                        let _ = std::fs::rename(b, &done.target);
                    }
                    None => {
                        let _ = std::fs::remove_file(&done.target);
                    }
                }
            }
            for (_, rest) in &staged[i..] {
                rest.discard();
            }
            remove_backups(&backups[i..]);
            return Err(IoError::io(
                path,
                io::Error::new(
                    e.kind(),
                    format!("{e}; none of the {} files was replaced", staged.len()),
                ),
            ));
        }
    }
    remove_backups(&backups);
    Ok(staged.into_iter().map(|(p, _)| p).collect())
}
