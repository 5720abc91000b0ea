//! `atomic-io`: the one way tfa writes an output file.
//!
//! Every writer of every crate goes through this crate, so a crash, a full disk or a bad `--out`
//! never leaves a half-written output, a stray temporary file, or (for a set of outputs) some files
//! of the new set beside others of the old one.
//!
//! One file ([`write_atomic`], [`PendingFile`]):
//! 1. the contents go to a hidden temporary file in the *same folder* as the target (a rename is
//!    atomic only within one file system), named `.<name>.<pid>-<n>.tmp[.<ext>]` — the target's
//!    extension is kept so libraries that pick a format from the name (plotters' PNG) still work;
//! 2. the temporary file is `fsync`ed (otherwise a power loss after the rename may leave an empty
//!    file under the final name: the rename can reach the disk before the data);
//! 3. it is renamed onto the target;
//! 4. the folder is `fsync`ed so the rename itself is durable (POSIX `rename(2)`; on non-Unix
//!    systems a folder cannot be opened and this step is skipped).
//!
//! If anything fails, or the [`PendingFile`] is dropped without [`PendingFile::commit`] (an error
//! path, a panic), the temporary file is removed.
//!
//! A set of files ([`commit_all`], [`write_all_atomic`]) is all or nothing: every file is written and
//! synced first (a failure there changes no target), then the targets are replaced one by one; if a
//! replacement fails the targets already replaced get their previous contents back (kept as hard
//! links, or copies where the file system has none) and targets that did not exist are removed.
//! Readers never see a partial file; they may briefly see some files of the new set, never a file
//! of neither set.
//!
//! ```
//! let dir = std::env::temp_dir().join(format!("atomic-io-doc-{}", std::process::id()));
//! std::fs::create_dir_all(&dir).unwrap();
//! atomic_io::write_atomic(&dir.join("a.csv"), "x\n1\n").unwrap();
//! atomic_io::write_all_atomic(&[(dir.join("b.csv"), b"y\n".to_vec()), (dir.join("c.csv"), b"z\n".to_vec())])
//!     .unwrap();
//! assert_eq!(std::fs::read_to_string(dir.join("c.csv")).unwrap(), "z\n");
//! std::fs::remove_dir_all(&dir).unwrap();
//! ```
#![forbid(unsafe_code)]
#![warn(missing_docs)]

use std::collections::BTreeSet;
use std::fs::File;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// A failed write: the file it concerns, what was being done, and the OS error. Displays on one
/// line, e.g. `runs/x/sim.csv: cannot replace the file: Is a directory (os error 21)`.
#[derive(Debug)]
pub struct WriteError {
    /// The output file (the target, not the temporary file).
    pub path: PathBuf,
    /// What failed, e.g. "is a directory (expected a file path)" or "cannot sync".
    pub problem: String,
    /// The OS error, if one caused it.
    pub source: Option<std::io::Error>,
}

impl WriteError {
    fn os(path: &Path, problem: impl Into<String>, source: std::io::Error) -> WriteError {
        WriteError {
            path: path.to_path_buf(),
            problem: problem.into(),
            source: Some(source),
        }
    }

    fn input(path: &Path, problem: impl Into<String>) -> WriteError {
        WriteError {
            path: path.to_path_buf(),
            problem: problem.into(),
            source: None,
        }
    }
}

impl WriteError {
    /// The message without the path, for errors that name the file themselves.
    pub fn reason(&self) -> String {
        match &self.source {
            Some(e) => format!("{}: {e}", self.problem),
            None => self.problem.clone(),
        }
    }

    /// [`WriteError::reason`] as an [`std::io::Error`] of the OS error's kind, for error types
    /// that hold a path and an `io::Error`.
    pub fn io_error(&self) -> std::io::Error {
        let kind = self
            .source
            .as_ref()
            .map_or(std::io::ErrorKind::InvalidInput, |s| s.kind());
        std::io::Error::new(kind, self.reason())
    }
}

impl std::fmt::Display for WriteError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.path.display(), self.reason())
    }
}

/// The OS error is part of the message, so it is not also reported as a `source` (a cause chain
/// would print it twice).
impl std::error::Error for WriteError {}

/// The whole message, path included (an `io::Error` names no file).
impl From<WriteError> for std::io::Error {
    fn from(e: WriteError) -> std::io::Error {
        std::io::Error::new(e.io_error().kind(), e.to_string())
    }
}

/// Writes `contents` to `path` atomically and durably (see the crate doc). The folder must exist.
pub fn write_atomic(path: &Path, contents: impl AsRef<[u8]>) -> Result<(), WriteError> {
    PendingFile::with_contents(path, contents.as_ref())?.commit()
}

/// Writes every `(path, contents)` pair, all or nothing (see the crate doc and [`commit_all`]).
pub fn write_all_atomic<P, C>(files: &[(P, C)]) -> Result<(), WriteError>
where
    P: AsRef<Path>,
    C: AsRef<[u8]>,
{
    let pending = files
        .iter()
        .map(|(p, c)| PendingFile::with_contents(p.as_ref(), c.as_ref()))
        .collect::<Result<Vec<_>, _>>()?;
    commit_all(pending)
}

/// Distinguishes the temporary files of one process (several writers may target one folder).
static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// An output being written: a temporary file beside `target`, renamed onto it by
/// [`PendingFile::commit`] (or as part of a set by [`commit_all`]); removed if dropped uncommitted.
#[derive(Debug)]
pub struct PendingFile {
    target: PathBuf,
    temp: PathBuf,
    /// Whether the temporary file still exists under `temp` (false once renamed).
    live: bool,
}

impl PendingFile {
    /// Checks `target` (a file name in an existing folder, not a folder itself) and creates its
    /// empty temporary file. Write to it through [`PendingFile::open`], or let a library write to
    /// [`PendingFile::temp_path`].
    pub fn create(target: &Path) -> Result<PendingFile, WriteError> {
        let name = target
            .file_name()
            .ok_or_else(|| WriteError::input(target, "expected a file path, not a folder"))?;
        if target.is_dir() {
            return Err(WriteError::input(
                target,
                "is a directory (expected a file path)",
            ));
        }
        let folder = folder_of(target);
        if !folder.is_dir() {
            return Err(WriteError::input(
                target,
                format!(
                    "folder {} does not exist (create it first)",
                    folder.display()
                ),
            ));
        }
        let n = TEMP_COUNTER.fetch_add(1, Ordering::Relaxed);
        let mut temp_name = std::ffi::OsString::from(".");
        temp_name.push(name);
        temp_name.push(format!(".{}-{n}.tmp", std::process::id()));
        if let Some(ext) = target.extension() {
            temp_name.push(".");
            temp_name.push(ext);
        }
        let temp = folder.join(temp_name);
        File::options()
            .write(true)
            .create_new(true)
            .open(&temp)
            .map_err(|e| WriteError::os(target, "cannot create its temporary file", e))?;
        Ok(PendingFile {
            target: target.to_path_buf(),
            temp,
            live: true,
        })
    }

    /// [`PendingFile::create`] with `contents` written.
    pub fn with_contents(target: &Path, contents: &[u8]) -> Result<PendingFile, WriteError> {
        let pending = PendingFile::create(target)?;
        let mut file = pending.open()?;
        file.write_all(contents)
            .map_err(|e| WriteError::os(target, "cannot write", e))?;
        Ok(pending)
    }

    /// The output file this will become.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// The temporary file (same folder, same extension as the target).
    pub fn temp_path(&self) -> &Path {
        &self.temp
    }

    /// Opens the temporary file for writing, truncated.
    pub fn open(&self) -> Result<File, WriteError> {
        File::options()
            .write(true)
            .truncate(true)
            .open(&self.temp)
            .map_err(|e| WriteError::os(&self.target, "cannot open its temporary file", e))
    }

    /// Flushes the temporary file's data to disk.
    fn sync(&self) -> Result<(), WriteError> {
        // fsync reaches the file's data through any descriptor on Linux and the BSDs; opening for
        // reading keeps this usable after a library wrote the file by its path.
        File::open(&self.temp)
            .and_then(|f| f.sync_all())
            .map_err(|e| WriteError::os(&self.target, "cannot sync its temporary file", e))
    }

    /// Syncs the temporary file, renames it onto the target and syncs the folder.
    pub fn commit(self) -> Result<(), WriteError> {
        commit_all(vec![self])
    }
}

impl Drop for PendingFile {
    fn drop(&mut self) {
        if self.live {
            // Best effort: the error that made us drop it is the one to report.
            let _ = std::fs::remove_file(&self.temp);
        }
    }
}

fn folder_of(path: &Path) -> &Path {
    path.parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
}

/// Makes a rename or removal in `folder` durable.
fn sync_folder(folder: &Path, target: &Path) -> Result<(), WriteError> {
    #[cfg(unix)]
    {
        File::open(folder)
            .and_then(|d| d.sync_all())
            .map_err(|e| WriteError::os(target, "cannot sync its folder", e))
    }
    #[cfg(not(unix))]
    {
        let _ = (folder, target);
        Ok(())
    }
}

/// The previous contents of a target being replaced in a set, kept until the set is complete.
struct Backup {
    target: PathBuf,
    /// `None`: the target did not exist before.
    saved: Option<PathBuf>,
}

impl Backup {
    fn take(target: &Path) -> Result<Backup, WriteError> {
        if target.is_dir() {
            return Err(WriteError::input(
                target,
                "is a directory (expected a file path)",
            ));
        }
        if !target.exists() {
            return Ok(Backup {
                target: target.to_path_buf(),
                saved: None,
            });
        }
        let n = TEMP_COUNTER.fetch_add(1, Ordering::Relaxed);
        let mut name = std::ffi::OsString::from(".");
        name.push(target.file_name().unwrap_or_default());
        name.push(format!(".{}-{n}.old.tmp", std::process::id()));
        let saved = folder_of(target).join(name);
        std::fs::hard_link(target, &saved)
            .or_else(|_| std::fs::copy(target, &saved).map(|_| ()))
            .map_err(|e| WriteError::os(target, "cannot keep its previous contents", e))?;
        Ok(Backup {
            target: target.to_path_buf(),
            saved: Some(saved),
        })
    }

    /// Puts the previous contents back (or removes a target that did not exist).
    fn restore(&self) {
        // Best effort during a rollback: the original error is the one reported.
        match &self.saved {
            Some(saved) => {
                let _ = std::fs::rename(saved, &self.target);
                // rename(2) does nothing when both names are links to one file (the target whose
                // own replacement failed); the backup name must still go.
                let _ = std::fs::remove_file(saved);
            }
            None => {
                let _ = std::fs::remove_file(&self.target);
            }
        }
    }

    fn discard(&self) {
        if let Some(saved) = &self.saved {
            let _ = std::fs::remove_file(saved);
        }
    }
}

/// Commits a set of pending files all or nothing (see the crate doc): on an error no target has
/// changed and no temporary file is left.
pub fn commit_all(mut files: Vec<PendingFile>) -> Result<(), WriteError> {
    let mut seen = BTreeSet::new();
    for f in &files {
        let key = std::path::absolute(&f.target).unwrap_or_else(|_| f.target.clone());
        if !seen.insert(key) {
            return Err(WriteError::input(
                &f.target,
                "named twice among the outputs of one command",
            ));
        }
    }
    for f in &files {
        f.sync()?;
    }
    // A single file needs no backup: the rename either happens or not.
    let need_backup = files.len() > 1;
    let mut backups: Vec<Backup> = Vec::with_capacity(files.len());
    for file in files.iter_mut() {
        let replaced = (|| {
            if need_backup {
                backups.push(Backup::take(&file.target)?);
            }
            std::fs::rename(&file.temp, &file.target)
                .map_err(|e| WriteError::os(&file.target, "cannot replace the file", e))
        })();
        if let Err(e) = replaced {
            for b in backups.iter().rev() {
                b.restore();
            }
            return Err(e);
        }
        file.live = false;
    }
    for b in &backups {
        b.discard();
    }
    let folders: BTreeSet<&Path> = files.iter().map(|f| folder_of(&f.target)).collect();
    for folder in folders {
        let target = files
            .iter()
            .find(|f| folder_of(&f.target) == folder)
            .map_or(folder, |f| f.target.as_path());
        sync_folder(folder, target)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh scratch folder under the system temp dir, removed on drop.
    struct Scratch(PathBuf);
    impl Scratch {
        fn new(tag: &str) -> Scratch {
            let n = TEMP_COUNTER.fetch_add(1, Ordering::Relaxed);
            let dir = std::env::temp_dir()
                .join(format!("atomic-io-test-{tag}-{}-{n}", std::process::id()));
            let _ = std::fs::remove_dir_all(&dir);
            std::fs::create_dir_all(&dir).unwrap();
            Scratch(dir)
        }
        /// Every entry name in the folder, sorted (temporary files are hidden: `ls -a`).
        fn entries(&self) -> Vec<String> {
            let mut v: Vec<String> = std::fs::read_dir(&self.0)
                .unwrap()
                .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect();
            v.sort();
            v
        }
    }
    impl Drop for Scratch {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }

    #[test]
    fn writes_and_replaces_leaving_only_the_target() {
        let s = Scratch::new("replace");
        let path = s.0.join("out.csv");
        write_atomic(&path, "a\n").unwrap();
        write_atomic(&path, b"b\n").unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "b\n");
        assert_eq!(s.entries(), vec!["out.csv"]);
    }

    #[test]
    fn a_directory_target_is_refused_and_leaves_no_temporary_file() {
        let s = Scratch::new("dir");
        let dir = s.0.join("runs");
        std::fs::create_dir(&dir).unwrap();
        let err = write_atomic(&dir, "x").unwrap_err().to_string();
        assert!(
            err.contains("is a directory") && !err.contains('\n'),
            "{err}"
        );
        assert_eq!(s.entries(), vec!["runs"]);
        assert!(std::fs::read_dir(&dir).unwrap().next().is_none());
        // A missing folder is named, and nothing is created.
        let err = write_atomic(&s.0.join("nope/out.csv"), "x")
            .unwrap_err()
            .to_string();
        assert!(err.contains("does not exist"), "{err}");
        assert_eq!(s.entries(), vec!["runs"]);
    }

    #[test]
    fn the_os_error_is_reported_once() {
        let s = Scratch::new("once");
        let pending = PendingFile::with_contents(&s.0.join("a.csv"), b"x").unwrap();
        std::fs::create_dir_all(s.0.join("a.csv/inside")).unwrap();
        let e = pending.commit().unwrap_err();
        assert!(std::error::Error::source(&e).is_none());
        let text = e.to_string();
        assert!(text.contains("cannot replace the file: "), "{text}");
        let os = e.source.as_ref().unwrap().to_string();
        assert_eq!(text.matches(&os).count(), 1, "{text}");
        assert_eq!(s.entries(), vec!["a.csv"]);
    }

    #[test]
    fn dropping_an_uncommitted_file_removes_its_temporary_file() {
        let s = Scratch::new("drop");
        let target = s.0.join("fig.png");
        let pending = PendingFile::with_contents(&target, b"png").unwrap();
        assert!(pending.temp_path().exists());
        assert_eq!(pending.temp_path().extension().unwrap(), "png");
        assert_eq!(pending.temp_path().parent(), Some(s.0.as_path()));
        drop(pending);
        assert!(s.entries().is_empty(), "{:?}", s.entries());
    }

    #[test]
    fn a_set_failing_to_write_its_second_file_changes_nothing() {
        let s = Scratch::new("set-write");
        let first = s.0.join("so.csv");
        let second = s.0.join("missing/id.csv");
        let err = write_all_atomic(&[(&first, "new"), (&second, "new")]).unwrap_err();
        assert_eq!(err.path, second);
        assert!(s.entries().is_empty(), "{:?}", s.entries());
    }

    #[test]
    fn a_set_failing_to_replace_its_second_file_restores_the_first() {
        let s = Scratch::new("set-rename");
        let (a, b, c) = (s.0.join("a.csv"), s.0.join("b.mot"), s.0.join("c.csv"));
        std::fs::write(&a, "old a").unwrap();
        let pending: Vec<PendingFile> = [(&a, "new a"), (&c, "new c"), (&b, "new b")]
            .iter()
            .map(|(p, t)| PendingFile::with_contents(p, t.as_bytes()).unwrap())
            .collect();
        // `b` turns into a folder after its temporary file was made: replacing it fails after `a`
        // and `c` were replaced.
        std::fs::create_dir_all(b.join("inside")).unwrap();
        let err = commit_all(pending).unwrap_err();
        assert_eq!(err.path, b, "{err}");
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "old a");
        assert!(!c.exists());
        assert_eq!(s.entries(), vec!["a.csv", "b.mot"]);
    }

    #[test]
    fn a_set_replaces_every_file_and_keeps_no_backup() {
        let s = Scratch::new("set-ok");
        let (a, b) = (s.0.join("a.csv"), s.0.join("b.csv"));
        std::fs::write(&a, "old").unwrap();
        write_all_atomic(&[(&a, "new a"), (&b, "new b")]).unwrap();
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "new a");
        assert_eq!(std::fs::read_to_string(&b).unwrap(), "new b");
        assert_eq!(s.entries(), vec!["a.csv", "b.csv"]);
        let err = write_all_atomic(&[(&a, "x"), (&s.0.join(".").join("a.csv"), "y")])
            .unwrap_err()
            .to_string();
        assert!(err.contains("named twice"), "{err}");
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "new a");
    }
}
