//! An output folder replaced as a whole.
//!
//! A run writes its set into a fresh folder beside the output folder (`.NAME.tessera-new-PID`)
//! and swaps it in once every file is complete: one atomic exchange of the two folders where the
//! file system has it (Linux's `RENAME_EXCHANGE`), otherwise two renames with the previous set
//! parked as `.NAME.tessera-old-PID` in between. The output folder therefore holds the previous
//! complete set or the new one, never a mix, whenever the run dies.
//!
//! - Files that tessera does not write (names that are not output names) are the user's: they
//!   are carried into the new set as hard links, made just before the swap, so they are never
//!   without a name. A folder inside the output folder that is not tessera's own (tessera's hold
//!   nothing but output names) cannot be carried atomically, so such an output folder is refused
//!   before the run ([`prepare`]).
//! - Tessera's own files that this run did not write (an old chart, a `panels.glb` a `--no-glb`
//!   run did not replace, a temporary file of a killed run) leave with the previous set.
//! - A run that dies leaves its staging folder behind; the next run on the same output folder
//!   removes it (and puts back a previous set that a death between the two renames left parked).
//!   [`remove_live`] removes the staging folders of this process (the Ctrl-C handler's job).

use std::fs;
use std::io;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use super::atomic::WriteError;
use super::set::is_output_name;

/// The staging folders of this process that are not yet swapped in.
static LIVE: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Folders nested deeper than this inside an output folder are not looked into (tessera writes
/// sets one level down at most: `surface-K`, a batch's per-input folders).
const MAX_DEPTH: usize = 3;

/// A set being written: into [`StagedDir::path`], swapped in by [`StagedDir::commit`]; dropped
/// uncommitted, its folder is removed and the output folder is as it was.
#[derive(Debug)]
pub struct StagedDir {
    target: PathBuf,
    staging: PathBuf,
    committed: bool,
}

/// Readies an output folder before a run: removes what dead runs left beside it, and refuses a
/// folder that cannot be replaced as a whole (one that holds a folder tessera did not write). A
/// missing folder or one of files only is fine.
///
/// # Errors
/// A message naming the folder and what it holds.
pub fn prepare(target: &Path) -> Result<(), String> {
    let real = fs::canonicalize(target).unwrap_or_else(|_| target.to_path_buf());
    clean_dead_runs(&parent_of(&real), &file_name(&real), &real);
    let Ok(entries) = fs::read_dir(target) else { return Ok(()) };
    let mut foreign = Vec::new();
    for entry in entries.flatten() {
        let path = entry.path();
        if entry.file_type().is_ok_and(|t| t.is_dir()) && !is_tessera_folder(&path, 1) {
            foreign.push(entry.file_name().to_string_lossy().into_owned());
        }
    }
    if foreign.is_empty() {
        return Ok(());
    }
    foreign.sort();
    let shown: Vec<&str> = foreign.iter().take(5).map(String::as_str).collect();
    let more = if foreign.len() > 5 { format!(" and {} more", foreign.len() - 5) } else { String::new() };
    Err(format!(
        "{}: the output folder holds folders tessera did not write ({}{more}); a run replaces its output \
         folder as a whole, so name a new folder or one that tessera wrote",
        target.display(),
        shown.join(", ")
    ))
}

/// Whether `dir` holds only what tessera writes (output names, temporary files, such folders).
fn is_tessera_folder(dir: &Path, depth: usize) -> bool {
    let Ok(entries) = fs::read_dir(dir) else { return false };
    entries.flatten().all(|e| {
        let name = e.file_name().to_string_lossy().into_owned();
        match e.file_type() {
            Ok(t) if t.is_dir() => depth < MAX_DEPTH && is_tessera_folder(&e.path(), depth + 1),
            Ok(t) if t.is_file() => is_output_name(&name) || is_temporary(&name),
            _ => false,
        }
    })
}

/// A temporary file of tessera's per-file writes (`.NAME.tmp-PID`).
fn is_temporary(name: &str) -> bool {
    name.starts_with('.') && name.rsplit_once(".tmp-").is_some_and(|(_, pid)| pid.parse::<u32>().is_ok())
}

impl StagedDir {
    /// Starts a set for `target`: cleans up after dead runs on it, then creates a fresh staging
    /// folder beside it.
    ///
    /// # Errors
    /// [`WriteError`] when the folder beside `target` cannot be created.
    pub fn begin(target: &Path) -> Result<Self, WriteError> {
        let err = |source| WriteError { file: target.to_path_buf(), source };
        // the real folder (through links), so that the swap happens where the files are
        let target = match fs::canonicalize(target) {
            Ok(t) => t,
            Err(_) => {
                let parent = parent_of(target);
                fs::create_dir_all(&parent).map_err(err)?;
                fs::canonicalize(&parent).map_err(err)?.join(target.file_name().unwrap_or_default())
            }
        };
        let (parent, name) = (parent_of(&target), file_name(&target));
        clean_dead_runs(&parent, &name, &target);
        let staging = parent.join(format!(".{name}.tessera-new-{}", std::process::id()));
        if staging.exists() {
            fs::remove_dir_all(&staging).map_err(err)?;
        }
        fs::create_dir(&staging).map_err(|source| WriteError { file: staging.clone(), source })?;
        LIVE.lock().unwrap_or_else(|p| p.into_inner()).push(staging.clone());
        Ok(Self { target, staging, committed: false })
    }

    /// Where the set's files go.
    pub fn path(&self) -> &Path {
        &self.staging
    }

    /// Carries the user's files over and swaps the new set in; the previous set is removed.
    ///
    /// # Errors
    /// [`WriteError`] when a file cannot be carried over or the swap fails; the output folder is
    /// then as it was.
    pub fn commit(mut self) -> Result<(), WriteError> {
        let err = |file: &Path| {
            let file = file.to_path_buf();
            move |source| WriteError { file, source }
        };
        if self.target.is_dir() {
            carry_user_files(&self.target, &self.staging)?;
        }
        // the Ctrl-C handler waits while the folders change places
        let mut live = LIVE.lock().unwrap_or_else(|p| p.into_inner());
        let previous = if self.target.exists() {
            match exchange(&self.staging, &self.target) {
                Ok(()) => Some(self.staging.clone()),
                Err(_) => {
                    let parked = parent_of(&self.target).join(format!(
                        ".{}.tessera-old-{}",
                        file_name(&self.target),
                        std::process::id()
                    ));
                    fs::rename(&self.target, &parked).map_err(err(&self.target))?;
                    if let Err(source) = fs::rename(&self.staging, &self.target) {
                        let _ = fs::rename(&parked, &self.target);
                        return Err(WriteError { file: self.target.clone(), source });
                    }
                    Some(parked)
                }
            }
        } else {
            fs::rename(&self.staging, &self.target).map_err(err(&self.target))?;
            None
        };
        live.retain(|p| *p != self.staging);
        self.committed = true;
        drop(live);
        if let Some(old) = previous {
            let _ = fs::remove_dir_all(old);
        }
        Ok(())
    }
}

impl Drop for StagedDir {
    fn drop(&mut self) {
        if !self.committed {
            let _ = fs::remove_dir_all(&self.staging);
            LIVE.lock().unwrap_or_else(|p| p.into_inner()).retain(|p| *p != self.staging);
        }
    }
}

/// Removes the staging folders of this process that are not swapped in (for an interrupted run;
/// the output folders keep their previous sets).
pub fn remove_live() {
    let live = LIVE.lock().unwrap_or_else(|p| p.into_inner());
    for p in live.iter() {
        let _ = fs::remove_dir_all(p);
    }
}

/// Hard-links every file in `target` that tessera does not write (and the run did not write
/// either) into `staging`; links are recreated as links.
fn carry_user_files(target: &Path, staging: &Path) -> Result<(), WriteError> {
    let err = |file: &Path| {
        let file = file.to_path_buf();
        move |source| WriteError { file, source }
    };
    for entry in fs::read_dir(target).map_err(err(target))? {
        let entry = entry.map_err(err(target))?;
        let name = entry.file_name();
        let text = name.to_string_lossy();
        let (from, to) = (entry.path(), staging.join(&name));
        if to.exists() || is_output_name(&text) || is_temporary(&text) {
            continue;
        }
        let kind = entry.file_type().map_err(err(&from))?;
        if kind.is_dir() {
            if is_tessera_folder(&from, 1) {
                continue;
            }
            return Err(WriteError {
                file: from,
                source: io::Error::other(
                    "a folder tessera did not write appeared in the output folder during the run; \
                     the output folder is unchanged: move the folder and run again",
                ),
            });
        }
        if kind.is_symlink() {
            let link = fs::read_link(&from).map_err(err(&from))?;
            symlink(&link, &to).map_err(err(&to))?;
        } else if fs::hard_link(&from, &to).is_err() {
            fs::copy(&from, &to).map_err(err(&to))?;
        }
    }
    Ok(())
}

/// Removes what dead runs on `target` left beside it: their staging folders, and puts a parked
/// previous set back when `target` is missing (a death between the two renames).
fn clean_dead_runs(parent: &Path, name: &str, target: &Path) {
    let Ok(entries) = fs::read_dir(parent) else { return };
    let prefix = format!(".{name}.tessera-");
    let mut parked = Vec::new();
    for entry in entries.flatten() {
        let file = entry.file_name().to_string_lossy().into_owned();
        let Some(rest) = file.strip_prefix(&prefix) else { continue };
        let (kind, pid) = match rest.split_once('-') {
            Some((k, p)) => (k, p.parse::<u32>().ok()),
            None => continue,
        };
        let Some(pid) = pid else { continue };
        if pid != std::process::id() && alive(pid) {
            continue;
        }
        match kind {
            "old" => parked.push(entry.path()),
            "new" if pid != std::process::id() => {
                let _ = fs::remove_dir_all(entry.path());
            }
            _ => {}
        }
    }
    parked.sort();
    for p in parked {
        if !target.exists() && fs::rename(&p, target).is_ok() {
            continue;
        }
        let _ = fs::remove_dir_all(p);
    }
}

/// Whether process `pid` exists.
fn alive(pid: u32) -> bool {
    #[cfg(unix)]
    {
        match rustix::process::Pid::from_raw(pid as i32) {
            Some(p) => !matches!(rustix::process::test_kill_process(p), Err(rustix::io::Errno::SRCH)),
            None => false,
        }
    }
    #[cfg(not(unix))]
    {
        let _ = pid;
        true
    }
}

/// Swaps two folders in one step.
fn exchange(a: &Path, b: &Path) -> io::Result<()> {
    #[cfg(target_os = "linux")]
    {
        use rustix::fs::{renameat_with, RenameFlags, CWD};
        renameat_with(CWD, a, CWD, b, RenameFlags::EXCHANGE).map_err(io::Error::from)
    }
    #[cfg(not(target_os = "linux"))]
    {
        let _ = (a, b);
        Err(io::ErrorKind::Unsupported.into())
    }
}

fn symlink(link: &Path, at: &Path) -> io::Result<()> {
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink(link, at)
    }
    #[cfg(not(unix))]
    {
        let _ = (link, at);
        Err(io::ErrorKind::Unsupported.into())
    }
}

fn parent_of(p: &Path) -> PathBuf {
    match p.parent() {
        Some(q) if !q.as_os_str().is_empty() => q.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

fn file_name(p: &Path) -> String {
    p.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> =
            fs::read_dir(dir).unwrap().flatten().map(|e| e.file_name().to_string_lossy().into_owned()).collect();
        v.sort();
        v
    }

    #[test]
    fn a_commit_replaces_the_set_keeps_user_files_and_drops_stale_outputs() {
        let root = tempfile::tempdir().unwrap();
        let out = root.path().join("out");
        fs::create_dir(&out).unwrap();
        for (name, text) in [("report.json", "old"), ("schedule-22.png", "old"), ("notes.txt", "mine")] {
            fs::write(out.join(name), text).unwrap();
        }
        fs::write(out.join(".panels.glb.tmp-4242"), "junk").unwrap();
        let set = StagedDir::begin(&out).unwrap();
        fs::write(set.path().join("report.json"), "new").unwrap();
        // nothing visible changes before the commit
        assert_eq!(fs::read_to_string(out.join("report.json")).unwrap(), "old");
        set.commit().unwrap();
        assert_eq!(names(&out), ["notes.txt", "report.json"]);
        assert_eq!(fs::read_to_string(out.join("report.json")).unwrap(), "new");
        assert_eq!(fs::read_to_string(out.join("notes.txt")).unwrap(), "mine");
        assert_eq!(names(root.path()), ["out"], "no staging folder left");
    }

    #[test]
    fn an_uncommitted_set_leaves_the_folder_as_it_was() {
        let root = tempfile::tempdir().unwrap();
        let out = root.path().join("out");
        {
            let set = StagedDir::begin(&out).unwrap();
            fs::write(set.path().join("report.json"), "new").unwrap();
        }
        assert_eq!(names(root.path()), Vec::<String>::new());
    }

    #[test]
    fn dead_runs_are_cleaned_and_a_parked_set_is_put_back() {
        let root = tempfile::tempdir().unwrap();
        let out = root.path().join("out");
        // a pid that cannot be alive (above the kernel's limit)
        let dead = 4_194_305;
        let parked = root.path().join(format!(".out.tessera-old-{dead}"));
        fs::create_dir(&parked).unwrap();
        fs::write(parked.join("report.json"), "previous").unwrap();
        let staging = root.path().join(format!(".out.tessera-new-{dead}"));
        fs::create_dir(&staging).unwrap();
        let set = StagedDir::begin(&out).unwrap();
        assert_eq!(fs::read_to_string(out.join("report.json")).unwrap(), "previous");
        assert!(!staging.exists() && !parked.exists());
        drop(set);
        assert_eq!(names(root.path()), ["out"]);
    }

    #[test]
    fn a_folder_that_is_not_tesseras_is_refused_and_tesseras_own_are_not() {
        let root = tempfile::tempdir().unwrap();
        fs::create_dir_all(root.path().join("surface-0")).unwrap();
        fs::write(root.path().join("surface-0/report.json"), "{}").unwrap();
        assert!(prepare(root.path()).is_ok());
        fs::create_dir_all(root.path().join("src")).unwrap();
        fs::write(root.path().join("src/main.rs"), "").unwrap();
        let e = prepare(root.path()).unwrap_err();
        assert!(e.contains("(src)") && e.contains("did not write"), "{e}");
    }
}
