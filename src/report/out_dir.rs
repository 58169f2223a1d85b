//! An output directory that is never left half-written: `path => OutDir` (checked, created,
//! locked, cleaned) before any computation, then every file written to a temporary name in it
//! and renamed into place, with the run marker `summary.json` last.
//!
//! - [`OutDir::open`] checks the path first and names the real cause: a regular file, a
//!   dangling symbolic link, a parent that is not a directory, a directory that cannot be
//!   written. All are [`Error::Output`] (exit 1).
//! - It takes an exclusive lock on `DIR/.rps3.lock`: a second concurrent writer to the same
//!   directory fails at once with a clear message instead of interleaving rows. Between
//!   processes the lock is a POSIX record lock (`fcntl(F_SETLK)`, released by the operating
//!   system when the process ends, also on SIGKILL); inside one process a table of the locked
//!   directories (device, inode) refuses a second [`OutDir`] on the same directory. A record
//!   lock belongs to the process and is *not* inherited by a child created with `fork`:
//!   with `flock` (a lock on the open file description) a child spawned by another thread
//!   held a copy of the lock between its fork and its exec, so the directory still looked
//!   locked for a moment after the [`OutDir`] was dropped (seen as a second run refused after
//!   the first had finished, in a program that spawns processes from several threads).
//! - It removes the previous run's files ([`RUN_FILES`]), the run marker `summary.json`
//!   first, so that a run that dies part-way never leaves a complete-looking previous summary
//!   beside its own partial files.
//! - [`OutDir::create`] gives a file at a temporary name (`.NAME.tmp`); [`OutDir::commit`]
//!   flushes it to disk and renames it to `NAME` (atomic on one file system).
//! - With a [`Rasterizer`] set ([`OutDir::set_rasterizer`], the command line's `--png`),
//!   every committed `NAME.svg` also gets `NAME.png`, rendered from the same SVG and
//!   committed first (the same temporary-name rule), so a figure's two forms never disagree.

use crate::{Error, Result};
use std::collections::HashSet;
use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The lock file's name inside the output directory.
pub const LOCK_FILE: &str = ".rps3.lock";

/// Every file a run of rps3 may write into its output directory; removed before a new run
/// writes anything (`summary.json`, the run marker, first).
pub const RUN_FILES: &[&str] = &[
    "summary.json",
    "timeseries.csv",
    "drive_forces.svg",
    "drive_forces.png",
    "tracking_error.svg",
    "tracking_error.png",
    "forward.svg",
    "forward.png",
    "report.html",
    "report.md",
    "excitation.csv",
    "excitation.json",
    "identification.json",
    "identified.toml",
    "identification.svg",
    "identification.png",
    "singular_pose.svg",
    "singular_pose.png",
    "paper_vs_ours.svg",
    "paper_vs_ours.png",
];

/// `SVG bytes => PNG bytes`: renders a figure (the CLI's is `report::plot::png::svg_to_png`,
/// which needs the `cli` feature; the library keeps only the hook).
pub type Rasterizer = fn(&[u8]) -> std::result::Result<Vec<u8>, String>;

/// A checked, locked output directory.
#[derive(Debug)]
pub struct OutDir {
    dir: PathBuf,
    /// The lock file, open (and locked) for the life of the value; `None` only while dropping.
    lock: Option<File>,
    /// The directory's identity in [`LOCKED`].
    key: DirKey,
    /// Renders `NAME.png` beside every committed `NAME.svg` (module doc); default `None`.
    raster: Option<Rasterizer>,
}

/// A directory's identity: (device, inode) on Unix, the canonical path elsewhere.
#[cfg(unix)]
type DirKey = (u64, u64);
#[cfg(not(unix))]
type DirKey = PathBuf;

/// The directories locked by this process (module doc).
static LOCKED: Mutex<Option<HashSet<DirKey>>> = Mutex::new(None);

/// `directory => its identity` (no file descriptor is opened: closing one on the lock file
/// would release this process's record lock).
fn dir_key(path: &Path) -> std::io::Result<DirKey> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        let m = std::fs::metadata(path)?;
        Ok((m.dev(), m.ino()))
    }
    #[cfg(not(unix))]
    {
        std::fs::canonicalize(path)
    }
}

/// `file => Ok(true)` if this process now holds an exclusive lock on it, `Ok(false)` if another
/// process holds one (module doc: a POSIX record lock on Unix).
fn try_lock_file(file: &File) -> std::io::Result<bool> {
    #[cfg(unix)]
    {
        use std::os::unix::io::AsRawFd;
        // SAFETY: `flock` is plain data (all-zero is a valid value), and fcntl(F_SETLK) only
        // reads it; the descriptor is open for the duration of the call.
        let mut fl: libc::flock = unsafe { std::mem::zeroed() };
        fl.l_type = libc::F_WRLCK as libc::c_short;
        fl.l_whence = libc::SEEK_SET as libc::c_short;
        fl.l_start = 0;
        fl.l_len = 0; // the whole file
        let rc = unsafe { libc::fcntl(file.as_raw_fd(), libc::F_SETLK, &fl) };
        if rc == 0 {
            return Ok(true);
        }
        let e = std::io::Error::last_os_error();
        match e.raw_os_error() {
            Some(libc::EAGAIN) | Some(libc::EACCES) => Ok(false),
            _ => Err(e),
        }
    }
    #[cfg(not(unix))]
    {
        match file.try_lock() {
            Ok(()) => Ok(true),
            Err(std::fs::TryLockError::WouldBlock) => Ok(false),
            Err(std::fs::TryLockError::Error(e)) => Err(e),
        }
    }
}

impl Drop for OutDir {
    /// Close the lock file (releasing the record lock), then forget the directory.
    fn drop(&mut self) {
        drop(self.lock.take());
        if let Ok(mut g) = LOCKED.lock() {
            if let Some(set) = g.as_mut() {
                set.remove(&self.key);
            }
        }
    }
}

/// `(path, what the OS said) => Error::Output` with the cause in words.
fn cause(path: &Path, e: &std::io::Error) -> Error {
    let what = match e.kind() {
        std::io::ErrorKind::PermissionDenied => {
            "permission denied (the directory is not writable)".to_string()
        }
        std::io::ErrorKind::NotADirectory => {
            "a component of the path is not a directory".to_string()
        }
        std::io::ErrorKind::StorageFull => "no space left on the device".to_string(),
        std::io::ErrorKind::ReadOnlyFilesystem => "read-only file system".to_string(),
        _ => e.to_string(),
    };
    Error::output(path.display(), what)
}

impl OutDir {
    /// `path => OutDir`: check that `path` is (or can be created as) a writable directory,
    /// create it, lock it, remove the previous run's [`RUN_FILES`]. Call it before computing.
    pub fn open(path: &Path) -> Result<OutDir> {
        let bad = |why: String| Error::output(path.display(), why);
        match std::fs::symlink_metadata(path) {
            Ok(m) if m.file_type().is_symlink() => {
                let target = std::fs::read_link(path)
                    .map(|t| t.display().to_string())
                    .unwrap_or_default();
                match std::fs::metadata(path) {
                    Err(_) => {
                        return Err(bad(format!(
                            "the output directory is a dangling symbolic link (to {target:?}, which does not exist)"
                        )))
                    }
                    Ok(t) if !t.is_dir() => {
                        return Err(bad(format!(
                            "the output directory is a symbolic link to {target:?}, which is not a directory"
                        )))
                    }
                    Ok(_) => {}
                }
            }
            Ok(m) if !m.is_dir() => {
                return Err(bad(
                    "exists and is not a directory (a regular file or a device); give a directory"
                        .into(),
                ))
            }
            Ok(_) => {}
            Err(_) => {
                // Find the nearest existing ancestor for a precise cause.
                let mut anc = path.parent();
                while let Some(a) = anc {
                    if a.as_os_str().is_empty() || a.exists() {
                        break;
                    }
                    anc = a.parent();
                }
                if let Some(a) = anc.filter(|a| !a.as_os_str().is_empty()) {
                    if !a.is_dir() {
                        return Err(bad(format!(
                            "cannot create it: {} is not a directory",
                            a.display()
                        )));
                    }
                }
                std::fs::create_dir_all(path).map_err(|e| cause(path, &e))?;
            }
        }
        let lock_path = path.join(LOCK_FILE);
        let busy = || {
            bad(format!(
                "another rps3 run is writing to this directory (it holds {}); wait for it or choose another --out",
                lock_path.display()
            ))
        };
        let key = dir_key(path).map_err(|e| cause(path, &e))?;
        // In this process: refuse before opening the lock file at all (module doc).
        {
            let mut g = LOCKED.lock().unwrap_or_else(|p| p.into_inner());
            #[allow(clippy::clone_on_copy)] // DirKey is Copy on Unix only
            let k = key.clone();
            if !g.get_or_insert_with(HashSet::new).insert(k) {
                return Err(busy());
            }
        }
        let unregister = |key: &DirKey| {
            let mut g = LOCKED.lock().unwrap_or_else(|p| p.into_inner());
            if let Some(set) = g.as_mut() {
                set.remove(key);
            }
        };
        let lock = match OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(&lock_path)
        {
            Ok(f) => f,
            Err(e) => {
                unregister(&key);
                return Err(cause(path, &e));
            }
        };
        match try_lock_file(&lock) {
            Ok(true) => {}
            Ok(false) => {
                drop(lock);
                unregister(&key);
                return Err(busy());
            }
            Err(e) => {
                drop(lock);
                unregister(&key);
                return Err(cause(&lock_path, &e));
            }
        }
        // From here on the value owns the lock: an early return drops it (Drop unregisters).
        let out = OutDir {
            dir: path.to_path_buf(),
            lock: Some(lock),
            key,
            raster: None,
        };
        for name in RUN_FILES {
            let p = path.join(name);
            match std::fs::remove_file(&p) {
                Ok(()) => {}
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                Err(e) => return Err(cause(&p, &e)),
            }
        }
        Ok(out)
    }

    /// The directory.
    pub fn path(&self) -> &Path {
        &self.dir
    }

    /// The final path of `name`.
    pub fn join(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    /// The temporary path `name` is written under until [`OutDir::commit`].
    pub fn temp_path(&self, name: &str) -> PathBuf {
        self.dir.join(format!(".{name}.tmp"))
    }

    /// `name => a new file at its temporary path` (truncated).
    pub fn create(&self, name: &str) -> Result<File> {
        let p = self.temp_path(name);
        File::create(&p).map_err(|e| cause(&p, &e))
    }

    /// Render a PNG beside every SVG committed from now on (module doc).
    pub fn set_rasterizer(&mut self, r: Option<Rasterizer>) {
        self.raster = r;
    }

    /// `name => OutDir of the subdirectory name` ([`OutDir::open`]), with this directory's
    /// rasterizer.
    pub fn child(&self, name: &str) -> Result<OutDir> {
        let mut c = OutDir::open(&self.join(name))?;
        c.raster = self.raster;
        Ok(c)
    }

    /// Flush `name`'s temporary file to disk and rename it to `name`; for `NAME.svg` with a
    /// rasterizer set, write `NAME.png` first.
    pub fn commit(&self, name: &str) -> Result<()> {
        let tmp = self.temp_path(name);
        let fin = self.join(name);
        if let (Some(raster), Some(stem)) = (self.raster, name.strip_suffix(".svg")) {
            let png_name = format!("{stem}.png");
            let written = std::fs::read(&tmp)
                .map_err(|e| cause(&tmp, &e))
                .and_then(|svg| {
                    raster(&svg).map_err(|why| Error::output(self.join(&png_name).display(), why))
                })
                .and_then(|png| self.write(&png_name, &png));
            if let Err(e) = written {
                let _ = std::fs::remove_file(&tmp);
                return Err(e);
            }
        }
        if let Ok(f) = File::open(&tmp) {
            f.sync_all().map_err(|e| cause(&tmp, &e))?;
        }
        std::fs::rename(&tmp, &fin).map_err(|e| cause(&fin, &e))
    }

    /// Write `bytes` as `name` (temporary name, then rename).
    pub fn write(&self, name: &str, bytes: &[u8]) -> Result<()> {
        let mut f = self.create(name)?;
        f.write_all(bytes)
            .and_then(|_| f.flush())
            .map_err(|e| cause(&self.temp_path(name), &e))?;
        drop(f);
        self.commit(name)
    }

    /// Write `name` with `f`, which writes to the path it is given (e.g. a plotting backend),
    /// then rename. A failure of `f` (its message) is an [`Error::Output`] naming `name`; the
    /// temporary file is removed.
    pub fn write_with(
        &self,
        name: &str,
        f: impl FnOnce(&Path) -> std::result::Result<(), String>,
    ) -> Result<()> {
        let tmp = self.temp_path(name);
        if let Err(why) = f(&tmp) {
            let _ = std::fs::remove_file(&tmp);
            return Err(Error::output(self.join(name).display(), why));
        }
        self.commit(name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn msg(e: Error) -> String {
        assert_eq!(e.exit_code(), 1);
        e.to_string()
    }

    #[test]
    fn real_causes_are_named() {
        let d = tempfile::tempdir().unwrap();
        let file = d.path().join("file");
        std::fs::write(&file, "x").unwrap();
        assert!(msg(OutDir::open(&file).unwrap_err()).contains("not a directory"));
        assert!(msg(OutDir::open(&file.join("sub")).unwrap_err()).contains("is not a directory"));
        let link = d.path().join("link");
        std::os::unix::fs::symlink(d.path().join("nowhere"), &link).unwrap();
        assert!(msg(OutDir::open(&link).unwrap_err()).contains("dangling symbolic link"));
        let flink = d.path().join("flink");
        std::os::unix::fs::symlink(&file, &flink).unwrap();
        assert!(msg(OutDir::open(&flink).unwrap_err()).contains("not a directory"));
        // A directory created on the way.
        let deep = d.path().join("a/b/c");
        assert!(OutDir::open(&deep).unwrap().path().is_dir());
    }

    #[test]
    fn second_writer_is_refused_while_the_first_holds_the_lock() {
        let d = tempfile::tempdir().unwrap();
        let first = OutDir::open(d.path()).unwrap();
        let e = msg(OutDir::open(d.path()).unwrap_err());
        assert!(e.contains("another rps3 run"), "{e}");
        drop(first);
        OutDir::open(d.path()).unwrap();
    }

    /// Regression: with `flock`, a child spawned by another thread between this process's
    /// open and drop held the lock until its exec, and a reopen right after the drop failed
    /// (30 of 300 here). A record lock is not inherited by fork: every reopen succeeds.
    #[cfg(unix)]
    #[test]
    fn the_lock_is_free_at_once_after_drop_while_other_threads_spawn_processes() {
        use std::sync::atomic::{AtomicBool, Ordering};
        use std::sync::Arc;
        let stop = Arc::new(AtomicBool::new(false));
        let spawner = {
            let stop = stop.clone();
            std::thread::spawn(move || {
                let mut n = 0;
                while !stop.load(Ordering::Relaxed) {
                    let _ = std::process::Command::new("true").output();
                    n += 1;
                }
                n
            })
        };
        let mut refused = 0;
        for _ in 0..300 {
            let d = tempfile::tempdir().unwrap();
            let held = OutDir::open(d.path()).unwrap();
            std::thread::sleep(std::time::Duration::from_millis(1));
            drop(held);
            if OutDir::open(d.path()).is_err() {
                refused += 1;
            }
        }
        stop.store(true, Ordering::Relaxed);
        let spawned = spawner.join().unwrap();
        assert!(spawned > 0);
        assert_eq!(refused, 0, "a freed directory refused ({spawned} spawns)");
    }

    #[test]
    fn a_rasterizer_writes_a_png_beside_every_svg_and_a_failure_leaves_neither() {
        fn ok(svg: &[u8]) -> std::result::Result<Vec<u8>, String> {
            Ok([b"PNG of ".as_slice(), svg].concat())
        }
        fn fail(_: &[u8]) -> std::result::Result<Vec<u8>, String> {
            Err("no pixels".into())
        }
        let d = tempfile::tempdir().unwrap();
        let mut out = OutDir::open(d.path()).unwrap();
        out.write("a.svg", b"<svg/>").unwrap();
        assert!(
            !d.path().join("a.png").exists(),
            "no PNG without a rasterizer"
        );
        out.set_rasterizer(Some(ok));
        out.write("b.svg", b"<svg/>").unwrap();
        out.write("c.csv", b"t\n").unwrap();
        assert_eq!(
            std::fs::read(d.path().join("b.png")).unwrap(),
            b"PNG of <svg/>"
        );
        assert!(!d.path().join("c.png").exists(), "only SVGs are rendered");
        let child = out.child("sub").unwrap();
        child
            .write_with("f.svg", |p| {
                std::fs::write(p, "<svg/>").map_err(|e| e.to_string())
            })
            .unwrap();
        assert!(
            d.path().join("sub/f.png").exists(),
            "a child directory inherits --png"
        );
        out.set_rasterizer(Some(fail));
        let e = msg(out.write("e.svg", b"<svg/>").unwrap_err());
        assert!(e.contains("e.png") && e.contains("no pixels"), "{e}");
        for n in ["e.svg", "e.png", ".e.svg.tmp", ".e.png.tmp"] {
            assert!(!d.path().join(n).exists(), "{n} left behind");
        }
    }

    #[test]
    fn previous_run_removed_and_files_appear_only_when_complete() {
        let d = tempfile::tempdir().unwrap();
        for n in RUN_FILES {
            std::fs::write(d.path().join(n), "old").unwrap();
        }
        std::fs::write(d.path().join("mine.txt"), "user's").unwrap();
        let out = OutDir::open(d.path()).unwrap();
        for n in RUN_FILES {
            assert!(!d.path().join(n).exists(), "{n} left from the previous run");
        }
        assert!(
            d.path().join("mine.txt").exists(),
            "other files are not touched"
        );
        let mut f = out.create("timeseries.csv").unwrap();
        f.write_all(b"t\n0\n").unwrap();
        assert!(
            !out.join("timeseries.csv").exists(),
            "visible before commit"
        );
        drop(f);
        out.commit("timeseries.csv").unwrap();
        assert_eq!(
            std::fs::read_to_string(out.join("timeseries.csv")).unwrap(),
            "t\n0\n"
        );
        assert!(!out.temp_path("timeseries.csv").exists());
        let e = out
            .write_with("drive_forces.svg", |_| Err("no".into()))
            .unwrap_err();
        assert!(msg(e).contains("drive_forces.svg"));
        assert!(!out.temp_path("drive_forces.svg").exists());
    }

    #[test]
    fn unwritable_directory_is_named() {
        let d = tempfile::tempdir().unwrap();
        let ro = d.path().join("ro");
        std::fs::create_dir(&ro).unwrap();
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o555)).unwrap();
        // Root ignores directory permissions; then the check cannot fail and is skipped.
        if std::fs::write(ro.join("probe"), "x").is_ok() {
            return;
        }
        assert!(msg(OutDir::open(&ro).unwrap_err()).contains("permission denied"));
    }
}
