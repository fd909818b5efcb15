//! Run directories and the output-path policy (README.md, "What a run produces" and
//! "Reliability"), the one place every front-end's writes go through: `run`, `serve`, `robot`,
//! the viewer's Save run, sweeps and their Slurm chunks.
//!
//! * A target is a directory or absent. A symlink, a file, a FIFO, a device, or a path that ends
//!   in `.` or `..` is refused before anything runs; a path built from a name (a scenario's
//!   `scenario.name`) must be one plain path component.
//! * An existing target is replaced only when it is an earlier run directory whose manifest lists
//!   every entry in it, recursively, as a plain file that run wrote (`written`); at the swap only
//!   those listed files are removed, so a file put there meanwhile survives.
//! * Everything is written into a hidden sibling `.NAME.partial-PID-NONCE` (the nonce makes it
//!   unique across hosts and PID reuse), which holds an owner file naming host and process; it
//!   is renamed into place when complete. Nobody but its own process removes a partial
//!   directory, unless a user asks ([`clean_partials`]).

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::{SystemTime, UNIX_EPOCH};

use serde::Serialize;
use somalab_core::Error;

/// The owner file inside a partial directory: `host pid nonce`, one line.
pub const OWNER_FILE: &str = ".somalab-partial";

/// The marker between a target's name and its partial suffix.
const PARTIAL: &str = ".partial-";

/// A run directory being written.
pub struct PendingDir {
    /// Where it will end up.
    pub target: PathBuf,
    /// Where it is written now.
    pub tmp: PathBuf,
    /// Partial directories of the same target left by runs whose process is gone: reported,
    /// never deleted, since what is inside may be wanted.
    pub stale: Vec<PathBuf>,
    written: Mutex<BTreeSet<String>>,
    committed: bool,
}

fn io(path: &Path, e: std::io::Error) -> Error {
    Error::io(path, e)
}

/// This host's name (`/proc/sys/kernel/hostname`, then `$HOSTNAME`), for owner files.
pub fn host_name() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .ok()
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .or_else(|| std::env::var("HOSTNAME").ok())
        .unwrap_or_else(|| "localhost".into())
}

/// A suffix no other process on any host picks: the PID, then 64 bits mixed from the clock's
/// nanoseconds, a per-process counter and the address of a stack value.
fn unique_suffix() -> String {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let nanos = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_nanos() as u64)
        .unwrap_or(0);
    let local = 0u8;
    let mut z = nanos
        ^ COUNTER
            .fetch_add(1, Ordering::Relaxed)
            .wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ ((&local as *const u8 as u64) << 1)
        ^ u64::from(std::process::id()).rotate_left(40);
    // SplitMix64's finaliser spreads every input bit over the output.
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    format!("{}-{z:016x}", std::process::id())
}

pub use somalab_experiments::scenario::check_dir_name;

/// What kind of thing an existing path is, in words, when it cannot be an output directory.
fn not_a_directory(meta: &std::fs::Metadata) -> Option<&'static str> {
    use std::os::unix::fs::FileTypeExt;
    let t = meta.file_type();
    if t.is_symlink() {
        Some("a symbolic link (somalab does not write through or over links)")
    } else if t.is_dir() {
        None
    } else if t.is_file() {
        Some("a file")
    } else if t.is_fifo() {
        Some("a FIFO")
    } else if t.is_char_device() || t.is_block_device() {
        Some("a device")
    } else if t.is_socket() {
        Some("a socket")
    } else {
        Some("not a directory")
    }
}

/// Whether `path`'s last component as written is `.` or `..` (or there is none), which
/// `Path::file_name` would see through.
fn names_no_entry(path: &Path) -> bool {
    let text = path.as_os_str().to_string_lossy();
    let last = text.trim_end_matches('/').rsplit('/').next().unwrap_or("");
    path.file_name().is_none() || last.is_empty() || last == "." || last == ".."
}

/// Checks an output directory `target` given as `key` (`--out`, a sweep's directory) before
/// anything runs: a directory or absent, not ending in `.` or `..`, and when it exists, empty
/// or an earlier run directory that [`replaceable`] would replace.
pub fn check_out_dir(key: &str, target: &Path) -> Result<(), Error> {
    let refuse = |why: String| Error::BadValue {
        key: key.into(),
        value: target.display().to_string(),
        expected: why,
    };
    if names_no_entry(target) {
        return Err(refuse(
            "a directory path that names the run's own directory (not `.`, `..` or `/`)".into(),
        ));
    }
    // `a/` names `a`: looked up without the slash, so a file or link `a` is seen as itself.
    let text = target.as_os_str().to_string_lossy();
    let probe = Path::new(text.trim_end_matches('/'));
    let meta = match std::fs::symlink_metadata(probe) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(io(target, e)),
    };
    if let Some(what) = not_a_directory(&meta) {
        return Err(refuse(format!(
            "a new directory, an empty one, or an earlier somalab run directory; this is \
             {what}, and it is left as it is"
        )));
    }
    if let Some(foreign) = foreign_entry(target) {
        return Err(refuse(format!(
            "a new directory, an empty one, or an earlier somalab run directory; this one \
             holds `{foreign}`, which its manifest does not list as a plain file written by \
             the run, so nothing in it is replaced (choose another --out, or remove it yourself)"
        )));
    }
    Ok(())
}

/// Every entry under `dir`, relative to it, directories included; `None` when a directory
/// cannot be read.
fn walk(dir: &Path) -> Option<Vec<(String, std::fs::Metadata)>> {
    let mut out = Vec::new();
    let mut todo = vec![PathBuf::new()];
    while let Some(rel) = todo.pop() {
        for e in std::fs::read_dir(dir.join(&rel)).ok()? {
            let e = e.ok()?;
            let rel_e = rel.join(e.file_name());
            let meta = std::fs::symlink_metadata(e.path()).ok()?;
            if meta.file_type().is_dir() {
                todo.push(rel_e.clone());
            }
            out.push((rel_e.to_string_lossy().into_owned(), meta));
        }
    }
    out.sort_by(|a, b| a.0.cmp(&b.0));
    Some(out)
}

/// The files an earlier run directory's manifest says its run wrote (`written`).
fn written_by_run(dir: &Path) -> Option<BTreeSet<String>> {
    let text = std::fs::read_to_string(dir.join("manifest.json")).ok()?;
    let m: serde_json::Value = serde_json::from_str(&text).ok()?;
    m.get("somalab_version")?;
    let list = m.get("written")?.as_array()?;
    list.iter()
        .map(|v| v.as_str().map(String::from))
        .collect::<Option<BTreeSet<_>>>()
}

/// The first entry of an existing `dir` that a somalab run did not write, if any: `None` for
/// an empty directory, or a run directory every entry of which its `manifest.json` lists in
/// `written` as a plain file.
fn foreign_entry(dir: &Path) -> Option<String> {
    let Some(entries) = walk(dir) else {
        return Some("(an entry that cannot be read)".into());
    };
    if entries.is_empty() {
        return None;
    }
    let Some(listed) = written_by_run(dir) else {
        return Some(
            entries
                .iter()
                .find(|(r, _)| r != "manifest.json")
                .map(|(r, _)| r.clone())
                .unwrap_or_else(|| "manifest.json (no list of the files its run wrote)".into()),
        );
    };
    // The directories a run makes: `figures/` always, and those holding the files it wrote.
    let mut dirs: BTreeSet<String> = BTreeSet::from(["figures".to_string()]);
    for f in &listed {
        let mut p = Path::new(f).parent();
        while let Some(d) = p.filter(|d| !d.as_os_str().is_empty()) {
            dirs.insert(d.to_string_lossy().into_owned());
            p = d.parent();
        }
    }
    entries
        .into_iter()
        .find(|(rel, meta)| {
            let t = meta.file_type();
            !((t.is_file() && listed.contains(rel)) || (t.is_dir() && dirs.contains(rel)))
        })
        .map(|(rel, _)| rel)
}

/// Whether `dir` is an earlier run directory that a new run may replace (or is empty).
pub fn replaceable(dir: &Path) -> bool {
    foreign_entry(dir).is_none()
}

/// A partial directory found beside a target: where, and who made it.
#[derive(Debug, Clone, PartialEq)]
pub struct Partial {
    /// The directory.
    pub path: PathBuf,
    /// The name of the run directory it was becoming.
    pub target_name: String,
    /// Host and PID from its owner file (`None`: no owner file, so not provably somalab's).
    pub owner: Option<(String, u32)>,
}

/// Whether a partial directory's owner is still at work, as far as this host can tell.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Liveness {
    /// Its process runs on this host.
    Alive,
    /// It was made on this host and its process is gone.
    Dead,
    /// It was made on another host (or has no owner file): this host cannot tell.
    Unknown,
}

impl Partial {
    /// Whether its owner still works on it.
    pub fn liveness(&self) -> Liveness {
        match &self.owner {
            Some((host, pid)) if *host == host_name() => {
                let proc = Path::new("/proc");
                if *pid == std::process::id()
                    || !proc.is_dir()
                    || proc.join(pid.to_string()).exists()
                {
                    Liveness::Alive
                } else {
                    Liveness::Dead
                }
            }
            _ => Liveness::Unknown,
        }
    }
}

/// The partial directories in `parent` (of every target, or of `only` when given).
pub fn partials_in(parent: &Path, only: Option<&str>) -> Vec<Partial> {
    let mut out: Vec<Partial> = std::fs::read_dir(parent)
        .map(|r| {
            r.filter_map(Result::ok)
                .filter_map(|e| {
                    let file = e.file_name().to_string_lossy().into_owned();
                    let (target_name, suffix) = file.strip_prefix('.')?.rsplit_once(PARTIAL)?;
                    let pid_text = suffix.split('-').next()?;
                    pid_text.parse::<u32>().ok()?;
                    if only.is_some_and(|o| o != target_name) {
                        return None;
                    }
                    let meta = std::fs::symlink_metadata(e.path()).ok()?;
                    if !meta.file_type().is_dir() {
                        return None;
                    }
                    let owner = std::fs::read_to_string(e.path().join(OWNER_FILE))
                        .ok()
                        .and_then(|t| {
                            let mut w = t.split_whitespace();
                            let host = w.next()?.to_string();
                            let pid = w.next()?.parse().ok()?;
                            Some((host, pid))
                        });
                    Some(Partial {
                        path: e.path(),
                        target_name: target_name.to_string(),
                        owner,
                    })
                })
                .collect()
        })
        .unwrap_or_default();
    out.sort_by(|a, b| a.path.cmp(&b.path));
    out
}

/// What [`clean_partials`] did.
#[derive(Debug, Default)]
pub struct Cleaned {
    /// Removed.
    pub removed: Vec<PathBuf>,
    /// Left where they are, with the reason.
    pub kept: Vec<(PathBuf, String)>,
}

/// Removes the partial directories in `parent` that a user asked to clean (`somalab clean`,
/// `sweep … --clean-partials`): those somalab made (they hold an owner file) whose process is
/// gone from this host, and those of other hosts only when `other_hosts` says their jobs are
/// over. `only` limits it to the partials of these target names. Nothing else is touched.
pub fn clean_partials(
    parent: &Path,
    only: Option<&BTreeSet<String>>,
    other_hosts: bool,
) -> Cleaned {
    let mut done = Cleaned::default();
    for p in partials_in(parent, None) {
        if only.is_some_and(|o| !o.contains(&p.target_name)) {
            continue;
        }
        let why_kept = match (p.liveness(), &p.owner) {
            (Liveness::Alive, _) => Some("its process is still running".to_string()),
            (_, None) => Some(format!(
                "it holds no {OWNER_FILE}, so somalab cannot tell it made it: remove it by hand"
            )),
            (Liveness::Unknown, Some((host, _))) if !other_hosts => Some(format!(
                "it was made on host {host}, whose processes this host cannot see"
            )),
            _ => None,
        };
        match why_kept {
            Some(why) => done.kept.push((p.path, why)),
            None => match std::fs::remove_dir_all(&p.path) {
                Ok(()) => done.removed.push(p.path),
                Err(e) => done.kept.push((p.path, format!("cannot remove it: {e}"))),
            },
        }
    }
    done
}

impl PendingDir {
    /// Starts a run directory at `target` (given as `key`, e.g. `--out`), after
    /// [`check_out_dir`]; an existing run directory there is replaced only at commit.
    pub fn start(target: PathBuf) -> Result<Self, Error> {
        Self::start_as("--out", target)
    }

    /// [`PendingDir::start`] with the name of the option or key that gave `target`.
    pub fn start_as(key: &str, target: PathBuf) -> Result<Self, Error> {
        check_out_dir(key, &target)?;
        let parent = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        std::fs::create_dir_all(&parent).map_err(|e| io(&parent, e))?;
        let name = target
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "run".into());
        let mut tries = 0;
        let tmp = loop {
            let tmp = parent.join(format!(".{name}{PARTIAL}{}", unique_suffix()));
            match std::fs::create_dir(&tmp) {
                Ok(()) => break tmp,
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && tries < 16 => tries += 1,
                Err(e) => return Err(io(&tmp, e)),
            }
        };
        let owner = format!("{} {}\n", host_name(), std::process::id());
        let made = std::fs::write(tmp.join(OWNER_FILE), owner)
            .and_then(|()| std::fs::create_dir(tmp.join("figures")));
        let pending = Self {
            stale: partials_in(&parent, Some(&name))
                .into_iter()
                .filter(|p| p.path != tmp && p.liveness() != Liveness::Alive)
                .map(|p| p.path)
                .collect(),
            target,
            tmp,
            written: Mutex::new(BTreeSet::new()),
            committed: false,
        };
        made.map_err(|e| io(&pending.tmp, e))?;
        Ok(pending)
    }

    fn note(&self, rel: &str) {
        if let Ok(mut w) = self.written.lock() {
            w.insert(rel.to_string());
        }
    }

    /// Writes a file inside the pending directory.
    pub fn write(&self, rel: &str, contents: &[u8]) -> Result<(), Error> {
        let p = self.tmp.join(rel);
        if let Some(d) = p.parent() {
            std::fs::create_dir_all(d).map_err(|e| io(d, e))?;
        }
        std::fs::write(&p, contents).map_err(|e| io(&p, e))?;
        self.note(rel);
        Ok(())
    }

    /// Writes a file inside the pending directory through a buffered writer handed to `fill`
    /// (for files too large to build in memory first).
    pub fn write_with(
        &self,
        rel: &str,
        fill: impl FnOnce(&mut dyn std::io::Write) -> Result<(), Error>,
    ) -> Result<(), Error> {
        use std::io::Write;
        let p = self.tmp.join(rel);
        if let Some(d) = p.parent() {
            std::fs::create_dir_all(d).map_err(|e| io(d, e))?;
        }
        let file = std::fs::File::create(&p).map_err(|e| io(&p, e))?;
        self.note(rel);
        let mut w = std::io::BufWriter::with_capacity(1 << 16, file);
        fill(&mut w)?;
        w.flush().map_err(|e| io(&p, e))
    }

    /// Writes `manifest.json`: `manifest` with `written` added, the sorted list of every file
    /// the run wrote (itself included), which is what lets a later run replace this one.
    pub fn write_manifest(&self, manifest: &impl Serialize) -> Result<(), Error> {
        let mut v = serde_json::to_value(manifest)
            .map_err(|e| Error::Other(format!("manifest.json: {e}")))?;
        let mut written: Vec<String> = self
            .written
            .lock()
            .map(|w| w.iter().cloned().collect())
            .unwrap_or_default();
        if !written.iter().any(|w| w == "manifest.json") {
            written.push("manifest.json".into());
            written.sort();
        }
        if let Some(o) = v.as_object_mut() {
            o.insert("written".into(), serde_json::json!(written));
        }
        let text = serde_json::to_string_pretty(&v)
            .map_err(|e| Error::Other(format!("manifest.json: {e}")))?;
        self.write("manifest.json", text.as_bytes())
    }

    /// Moves the finished directory into place (replacing an earlier run there).
    pub fn commit(mut self) -> Result<PathBuf, Error> {
        let result = self.move_into_place();
        self.committed = result.is_ok();
        if !self.committed {
            // A run that could not be moved into place is kept where it is, and the error says
            // where; nothing of it is removed on drop.
            self.committed = true;
        }
        result.map(|_| self.target.clone())
    }

    fn move_into_place(&self) -> Result<(), Error> {
        let kept = |step: &str, e: String| Error::Io {
            path: self.target.display().to_string(),
            message: format!(
                "{step} failed ({e}); the finished run is kept in {}: move it there by hand",
                self.tmp.display()
            ),
        };
        let _ = std::fs::remove_file(self.tmp.join(OWNER_FILE));
        match std::fs::symlink_metadata(&self.target) {
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                return std::fs::rename(&self.tmp, &self.target)
                    .map_err(|e| kept("renaming the run into place", e.to_string()));
            }
            Err(e) => return Err(kept("looking at the target", e.to_string())),
            Ok(_) => {}
        }
        // What is there now may have changed since the start: look again.
        check_out_dir("--out", &self.target)
            .map_err(|e| kept("replacing the earlier run", e.to_string()))?;
        let listed = written_by_run(&self.target).unwrap_or_default();
        let old = self.tmp.with_extension("old");
        std::fs::rename(&self.target, &old)
            .map_err(|e| kept("moving the earlier run aside", e.to_string()))?;
        if let Err(e) = std::fs::rename(&self.tmp, &self.target) {
            let back = std::fs::rename(&old, &self.target);
            let mut err = kept("renaming the run into place", e.to_string());
            if let (Err(b), Error::Io { message, .. }) = (back, &mut err) {
                message.push_str(&format!("; the earlier run is in {} ({b})", old.display()));
            }
            return Err(err);
        }
        // Only what the earlier run wrote goes; anything else stays, and is named.
        for rel in &listed {
            let p = old.join(rel);
            if std::fs::symlink_metadata(&p).is_ok_and(|m| m.file_type().is_file()) {
                let _ = std::fs::remove_file(&p);
            }
        }
        remove_empty_dirs(&old);
        if old.exists() {
            return Err(Error::Io {
                path: old.display().to_string(),
                message: "the run is in place; what of the earlier run's directory it did not \
                          write was kept here: look inside and move or remove it by hand"
                    .into(),
            });
        }
        Ok(())
    }
}

/// Removes the empty directories under `dir` and `dir` itself when it ends empty.
fn remove_empty_dirs(dir: &Path) {
    if let Ok(r) = std::fs::read_dir(dir) {
        for e in r.filter_map(Result::ok) {
            if std::fs::symlink_metadata(e.path()).is_ok_and(|m| m.file_type().is_dir()) {
                remove_empty_dirs(&e.path());
            }
        }
    }
    let _ = std::fs::remove_dir(dir);
}

impl Drop for PendingDir {
    /// A run that ends in an error before it is committed leaves nothing behind (its own
    /// partial directory, nothing else).
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.tmp);
        }
    }
}

/// Checks that `path` may be written as an output file (given as `key`): absent or a plain
/// file, not a symlink, directory, FIFO or device, and not ending in `.` or `..`.
pub fn check_out_file(key: &str, path: &Path) -> Result<(), Error> {
    if names_no_entry(path) {
        return Err(Error::BadValue {
            key: key.into(),
            value: path.display().to_string(),
            expected: "a file path (not `.`, `..` or `/`)".into(),
        });
    }
    match std::fs::symlink_metadata(path) {
        Ok(m) if !m.file_type().is_file() => Err(Error::BadValue {
            key: key.into(),
            value: path.display().to_string(),
            expected: format!(
                "a new file or a plain file to replace; this is {}, and it is left as it is",
                not_a_directory(&m).unwrap_or("a directory")
            ),
        }),
        _ => Ok(()),
    }
}

/// Writes `contents` to `path` through a unique temporary file and a rename, after
/// [`check_out_file`].
pub fn write_atomic(path: &Path, contents: &[u8]) -> Result<(), Error> {
    check_out_file(&path.display().to_string(), path)?;
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("out");
    let tmp = path.with_file_name(format!(".{name}{PARTIAL}{}", unique_suffix()));
    // create_new: a file that happens to stand at the temporary name is never truncated.
    let mut file = std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&tmp)
        .map_err(|e| io(&tmp, e))?;
    if let Err(e) = std::io::Write::write_all(&mut file, contents) {
        drop(file);
        let _ = std::fs::remove_file(&tmp);
        return Err(io(&tmp, e));
    }
    drop(file);
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        io(path, e)
    })
}

/// A unique hidden temporary sibling of `path` for a file written and then renamed into
/// place (`.NAME.partial-PID-NONCE.EXT`).
pub fn temp_sibling(path: &Path, ext: &str) -> PathBuf {
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("out");
    path.with_file_name(format!(".{name}{PARTIAL}{}.{ext}", unique_suffix()))
}

/// UTC time as `YYYYMMDD-HHMMSS` (for directory names) and RFC 3339 (for manifests).
pub fn timestamps() -> (String, String) {
    let secs = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0) as i64;
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    // Civil-from-days (H. Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    let (hh, mm, ss) = (rem / 3600, rem % 3600 / 60, rem % 60);
    (
        format!("{y:04}{m:02}{d:02}-{hh:02}{mm:02}{ss:02}"),
        format!("{y:04}-{m:02}-{d:02}T{hh:02}:{mm:02}:{ss:02}Z"),
    )
}
#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("somalab-rundir-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    /// Issue 31, class 1: a partial directory named after this very process (a killed run
    /// that had the same PID, as in a container) is left alone, and two runs of one process
    /// write apart.
    #[test]
    fn class_1_a_partial_with_this_pid_is_never_touched_and_each_run_writes_apart() {
        let d = scratch("same-pid");
        let target = d.join("run");
        let theirs = d.join(format!(".run.partial-{}", std::process::id()));
        std::fs::create_dir(&theirs).unwrap();
        std::fs::write(theirs.join("record.csv"), "t\n1\n").unwrap();
        let a = PendingDir::start(target.clone()).unwrap();
        let b = PendingDir::start(target.clone()).unwrap();
        assert_ne!(a.tmp, b.tmp);
        assert!(a.tmp != theirs && b.tmp != theirs);
        drop((a, b));
        assert_eq!(
            std::fs::read_to_string(theirs.join("record.csv")).unwrap(),
            "t\n1\n"
        );
        let _ = std::fs::remove_dir_all(&d);
    }

    /// Every entry under `dir` with a file's bytes, a link's target or a kind.
    fn tree(dir: &Path) -> std::collections::BTreeMap<String, String> {
        let mut out = std::collections::BTreeMap::new();
        for (rel, meta) in walk(dir).unwrap_or_default() {
            let p = dir.join(&rel);
            let t = meta.file_type();
            let what = if t.is_symlink() {
                format!("link {:?}", std::fs::read_link(&p).ok())
            } else if t.is_file() {
                format!("file {:?}", std::fs::read(&p).ok())
            } else if t.is_dir() {
                "dir".into()
            } else {
                "special".into()
            };
            out.insert(rel, what);
        }
        out
    }

    /// What may stand at a run's target before it starts.
    #[derive(Debug, Clone, Copy)]
    enum Before {
        Absent,
        EmptyDir,
        File,
        Link,
        Dangling,
        Fifo,
        ForeignDir,
        EarlierRun,
        EarlierRunAndUserFile,
        EarlierRunAndUserDir,
    }

    fn make(target: &Path, before: Before) {
        use std::os::unix::fs::symlink;
        let run = |t: &Path| {
            let p = PendingDir::start(t.to_path_buf()).unwrap();
            p.write("record.csv", b"t\n0\n").unwrap();
            p.write("snapshots/final.json", b"{}").unwrap();
            p.write_manifest(&serde_json::json!({"somalab_version": "0"}))
                .unwrap();
            p.commit().unwrap();
        };
        match before {
            Before::Absent => {}
            Before::EmptyDir => std::fs::create_dir(target).unwrap(),
            Before::File => std::fs::write(target, "mine").unwrap(),
            Before::Link => {
                std::fs::write(target.with_extension("real"), "mine").unwrap();
                symlink(target.with_extension("real"), target).unwrap();
            }
            Before::Dangling => symlink("nowhere", target).unwrap(),
            Before::Fifo => {
                let ok = std::process::Command::new("mkfifo")
                    .arg(target)
                    .status()
                    .is_ok_and(|s| s.success());
                if !ok {
                    std::fs::write(target, "no mkfifo").unwrap();
                }
            }
            Before::ForeignDir => {
                std::fs::create_dir(target).unwrap();
                std::fs::write(target.join("notes.txt"), "mine").unwrap();
            }
            Before::EarlierRun => run(target),
            Before::EarlierRunAndUserFile => {
                run(target);
                std::fs::write(target.join("snapshots/mine.json"), "{}").unwrap();
            }
            Before::EarlierRunAndUserDir => {
                run(target);
                std::fs::create_dir(target.join("figures/mine.png")).unwrap();
            }
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig {
            cases: 200,
            failure_persistence: None,
            ..proptest::prelude::ProptestConfig::default()
        })]

        /// Output paths (issue 31, class 1): whatever stands at the target, a run either is
        /// refused as an input error with every entry as it was, or lands there; nothing
        /// beside the target changes, and no partial or moved-aside directory is left.
        #[test]
        fn class_1_no_target_loses_a_user_s_entry(
            case in 0usize..10,
            name in "[a-z]{1,8}",
            suffix in proptest::prop_oneof![
                proptest::strategy::Just(""),
                proptest::strategy::Just("/"),
                proptest::strategy::Just("/."),
                proptest::strategy::Just("/.."),
            ],
        ) {
            let d = scratch(&format!("prop-{case}-{name}"));
            let target = d.join(&name);
            let before = [
                Before::Absent, Before::EmptyDir, Before::File, Before::Link, Before::Dangling,
                Before::Fifo, Before::ForeignDir, Before::EarlierRun,
                Before::EarlierRunAndUserFile, Before::EarlierRunAndUserDir,
            ][case];
            make(&target, before);
            let given = PathBuf::from(format!("{}{suffix}", target.display()));
            let was = tree(&d);
            match PendingDir::start(given.clone()) {
                Err(e) => {
                    proptest::prop_assert!(e.is_input_error(), "{e:?}");
                    proptest::prop_assert_eq!(tree(&d), was);
                }
                Ok(p) => {
                    let replaceable = matches!(
                        before,
                        Before::Absent | Before::EmptyDir | Before::EarlierRun
                    );
                    proptest::prop_assert!(replaceable && (suffix.is_empty() || suffix == "/"),
                        "{before:?}{suffix} was accepted");
                    p.write("record.csv", b"t\n1\n").unwrap();
                    p.write_manifest(&serde_json::json!({"somalab_version": "0"})).unwrap();
                    p.commit().unwrap();
                    let now = tree(&d);
                    let outside = |t: &std::collections::BTreeMap<String, String>| {
                        t.iter()
                            .filter(|(k, _)| *k != &name && !k.starts_with(&format!("{name}/")))
                            .map(|(k, v)| (k.clone(), v.clone()))
                            .collect::<Vec<_>>()
                    };
                    proptest::prop_assert_eq!(outside(&now), outside(&was));
                    proptest::prop_assert_eq!(
                        std::fs::read(target.join("record.csv")).unwrap(),
                        b"t\n1\n".to_vec()
                    );
                }
            }
            let _ = std::fs::remove_dir_all(&d);
        }
    }

    /// Issue 18, class 6: when the final rename fails, the error says where the run is, and an
    /// earlier run that was moved aside is back in place.
    #[test]
    fn class_6_a_failed_final_rename_says_where_the_run_is_and_keeps_the_earlier_one() {
        let d = scratch("rename");
        let target = d.join("run");
        let earlier = PendingDir::start(target.clone()).unwrap();
        earlier
            .write_manifest(&serde_json::json!({"somalab_version": "0", "files": {}}))
            .unwrap();
        earlier.commit().unwrap();
        let pending = PendingDir::start(target.clone()).unwrap();
        pending.write("record.csv", b"t\n0\n").unwrap();
        // The rename cannot work: where the run was written has gone (as on a failing disk).
        let tmp = pending.tmp.clone();
        std::fs::remove_dir_all(&tmp).unwrap();
        let e = pending.commit().unwrap_err().to_string();
        assert!(e.contains(&tmp.display().to_string()), "{e}");
        assert!(
            target.join("manifest.json").is_file(),
            "the earlier run must be back"
        );
        let _ = std::fs::remove_dir_all(&d);
    }
}
