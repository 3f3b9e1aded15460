//! Atomic file writing for simulation output.
//!
//! Output files (VTK snapshots, `.pvd` collections, checkpoints) are written
//! to a hidden temporary file in the same directory as the target
//! (`.NAME.tmp-PID-N`), flushed, `fsync`ed with [`File::sync_all`] and then
//! moved over the target with [`fs::rename`]. A reader such as ParaView
//! therefore sees either the previous complete file or the new complete file,
//! never a half-written one, even if the simulation is killed mid-write. On any
//! error the temporary file is removed and the target is left untouched.
//!
//! Caveats: the new file gets default permissions (the old file's mode is not
//! copied), and if the target is a symbolic link the link itself is replaced.
//! The atomicity guarantee is that of `rename(2)` on the underlying file
//! system (POSIX local file systems; `MoveFileExW` with replace on Windows).

use std::fs::{self, File, OpenOptions};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Per-process counter so concurrent writers (threads) never share a temp file.
static TMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// Buffer size of the [`BufWriter`] handed to [`write_atomic_with`] callbacks.
const BUF_CAPACITY: usize = 1 << 20;

/// Atomically replaces (or creates) the file at `path` with `bytes`.
///
/// See the [module documentation](self) for the procedure and guarantees.
///
/// # Errors
/// Returns any I/O error from creating, writing, syncing or renaming the
/// temporary file, or [`io::ErrorKind::InvalidInput`] if `path` has no file
/// name component. The target is unchanged when an error is returned.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    write_atomic_with(path, |w| w.write_all(bytes))
}

/// Atomically replaces (or creates) the file at `path` with whatever `f`
/// writes into the supplied buffered writer.
///
/// `f` must not rely on the writer's position being anything but the start of
/// an empty file. The writer is flushed, the file synced to disk and then
/// renamed over `path`. If `f` (or any later step) fails, the temporary file is
/// removed and the error returned; `path` is left untouched.
///
/// # Errors
/// Returns the error produced by `f`, or any I/O error of the temp-file /
/// flush / sync / rename steps, or [`io::ErrorKind::InvalidInput`] if `path`
/// has no file name component.
pub fn write_atomic_with<F>(path: &Path, f: F) -> io::Result<()>
where
    F: FnOnce(&mut BufWriter<File>) -> io::Result<()>,
{
    let (tmp_path, file) = create_temp_for(path)?;
    let result = fill_and_commit(file, &tmp_path, path, f);
    if result.is_err() {
        // Best effort: the original error is more useful than a cleanup error.
        let _ = fs::remove_file(&tmp_path);
    }
    result
}

/// Writes via `f`, flushes, syncs and renames `tmp_path` onto `path`.
fn fill_and_commit<F>(file: File, tmp_path: &Path, path: &Path, f: F) -> io::Result<()>
where
    F: FnOnce(&mut BufWriter<File>) -> io::Result<()>,
{
    let mut writer = BufWriter::with_capacity(BUF_CAPACITY, file);
    f(&mut writer)?;
    let file = writer.into_inner().map_err(|e| e.into_error())?;
    file.sync_all()?;
    drop(file);
    fs::rename(tmp_path, path)?;
    sync_parent_dir(path);
    Ok(())
}

/// Directory that will hold `path` (`.` for a bare relative file name).
fn parent_dir(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// Creates a fresh, exclusively-owned temp file next to `path`.
fn create_temp_for(path: &Path) -> io::Result<(PathBuf, File)> {
    let name = path.file_name().ok_or_else(|| {
        io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("atomic write target has no file name: {}", path.display()),
        )
    })?;
    let dir = parent_dir(path);
    let pid = std::process::id();
    // `create_new` guards against stale temp files left by a crashed process
    // that happened to have the same PID: just pick the next counter value.
    let mut last_err = None;
    for _ in 0..64 {
        let n = TMP_COUNTER.fetch_add(1, Ordering::Relaxed);
        let mut tmp_name = std::ffi::OsString::from(".");
        tmp_name.push(name);
        tmp_name.push(format!(".tmp-{pid}-{n}"));
        let tmp_path = dir.join(tmp_name);
        match OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp_path)
        {
            Ok(file) => return Ok((tmp_path, file)),
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => last_err = Some(e),
            Err(e) => return Err(e),
        }
    }
    Err(last_err.unwrap_or_else(|| io::Error::other("could not create temp file")))
}

/// Makes the rename durable on POSIX by syncing the containing directory.
/// Best effort: failure (or an unsupported platform) does not undo the write.
fn sync_parent_dir(path: &Path) {
    #[cfg(unix)]
    {
        if let Ok(dir) = File::open(parent_dir(path)) {
            let _ = dir.sync_all();
        }
    }
    #[cfg(not(unix))]
    {
        let _ = path;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh, empty scratch directory unique to this test.
    fn scratch_dir(tag: &str) -> PathBuf {
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_nanos())
            .unwrap_or(0);
        let dir = std::env::temp_dir().join(format!(
            "rheosph_atomic_{tag}_{}_{nanos}",
            std::process::id()
        ));
        fs::create_dir_all(&dir).expect("create scratch dir");
        dir
    }

    fn dir_entries(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = fs::read_dir(dir)
            .expect("read_dir")
            .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn creates_new_file() {
        let dir = scratch_dir("create");
        let p = dir.join("a.txt");
        write_atomic(&p, b"hello").expect("write");
        assert_eq!(fs::read(&p).expect("read"), b"hello");
        assert_eq!(dir_entries(&dir), vec!["a.txt".to_string()]);
        fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn replaces_existing_file() {
        let dir = scratch_dir("replace");
        let p = dir.join("a.txt");
        fs::write(&p, b"old contents that are longer").expect("seed");
        write_atomic(&p, b"new").expect("write");
        assert_eq!(fs::read(&p).expect("read"), b"new");
        assert_eq!(dir_entries(&dir), vec!["a.txt".to_string()]);
        fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn write_with_closure_and_large_payload() {
        let dir = scratch_dir("with");
        let p = dir.join("big.bin");
        let payload: Vec<u8> = (0..3_000_000u32).map(|i| (i % 251) as u8).collect();
        write_atomic_with(&p, |w| {
            for chunk in payload.chunks(4096) {
                w.write_all(chunk)?;
            }
            Ok(())
        })
        .expect("write");
        assert_eq!(fs::read(&p).expect("read"), payload);
        fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn closure_error_keeps_old_file_and_removes_temp() {
        let dir = scratch_dir("err");
        let p = dir.join("keep.txt");
        fs::write(&p, b"original").expect("seed");
        let err = write_atomic_with(&p, |w| {
            w.write_all(b"partial garbage")?;
            Err(io::Error::other("boom"))
        })
        .expect_err("must fail");
        assert_eq!(err.to_string(), "boom");
        assert_eq!(fs::read(&p).expect("read"), b"original");
        assert_eq!(dir_entries(&dir), vec!["keep.txt".to_string()]);
        fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn missing_directory_is_an_error() {
        let dir = scratch_dir("missing");
        let p = dir.join("no_such_subdir").join("x.txt");
        let err = write_atomic(&p, b"x").expect_err("must fail");
        assert_eq!(err.kind(), io::ErrorKind::NotFound);
        fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn path_without_file_name_is_invalid_input() {
        let err = write_atomic(Path::new("/"), b"x").expect_err("must fail");
        assert_eq!(err.kind(), io::ErrorKind::InvalidInput);
    }

    #[test]
    fn rename_failure_cleans_up_temp() {
        // Target is an existing non-empty directory: rename must fail.
        let dir = scratch_dir("renamefail");
        let p = dir.join("occupied");
        fs::create_dir(&p).expect("mkdir");
        fs::write(p.join("inner"), b"x").expect("seed");
        assert!(write_atomic(&p, b"data").is_err());
        assert_eq!(dir_entries(&dir), vec!["occupied".to_string()]);
        fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn relative_bare_file_name_uses_current_dir() {
        assert_eq!(parent_dir(Path::new("x.vtu")), Path::new("."));
        assert_eq!(parent_dir(Path::new("out/x.vtu")), Path::new("out"));
    }

    #[test]
    fn concurrent_writers_to_same_target() {
        let dir = scratch_dir("concurrent");
        let p = dir.join("shared.txt");
        std::thread::scope(|s| {
            for t in 0..8u8 {
                let p = &p;
                s.spawn(move || {
                    let body = vec![b'a' + t; 10_000];
                    write_atomic(p, &body).expect("write");
                });
            }
        });
        let got = fs::read(&p).expect("read");
        assert_eq!(got.len(), 10_000);
        assert!(got.iter().all(|&b| b == got[0]), "file mixes writers");
        assert_eq!(dir_entries(&dir), vec!["shared.txt".to_string()]);
        fs::remove_dir_all(&dir).ok();
    }
}
