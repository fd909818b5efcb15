//! Run directories (README.md, "What a run produces"): everything is written into a hidden sibling
//! `.NAME.partial-PID` and renamed into place when complete, so an interrupted run never leaves a
//! directory that looks finished.

use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

use somalab_core::Error;

/// A run directory being written.
pub struct PendingDir {
    /// Where it will end up.
    pub target: PathBuf,
    /// Where it is written now.
    pub tmp: PathBuf,
    /// Partial directories of the same target left by runs that were killed (their process is
    /// gone): reported, never deleted, since what is inside may be wanted.
    pub stale: Vec<PathBuf>,
    committed: bool,
}

/// Whether process `pid` is alive (Linux's /proc; elsewhere every other PID counts as alive,
/// so nothing is reported stale by mistake).
fn alive(pid: u32) -> bool {
    let proc = Path::new("/proc");
    !proc.is_dir() || proc.join(pid.to_string()).exists()
}

/// `.NAME.partial-PID` siblings of `name` in `parent` whose process is gone.
fn stale_partials(parent: &Path, name: &str) -> Vec<PathBuf> {
    let prefix = format!(".{name}.partial-");
    let mut out: Vec<PathBuf> = std::fs::read_dir(parent)
        .map(|r| {
            r.filter_map(Result::ok)
                .filter_map(|e| {
                    let file = e.file_name().to_string_lossy().into_owned();
                    let pid: u32 = file.strip_prefix(&prefix)?.parse().ok()?;
                    (pid != std::process::id() && !alive(pid)).then(|| e.path())
                })
                .collect()
        })
        .unwrap_or_default();
    out.sort();
    out
}

/// Removes the `.NAME.partial-PID` directories in `parent` whose process is gone, and returns
/// them. Only for directories somalab owns whole (a sweep's `runs/`): there every partial
/// directory is a run of the sweep that was killed, and it will be run again.
pub fn remove_dead_partials(parent: &Path) -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = std::fs::read_dir(parent)
        .map(|r| {
            r.filter_map(Result::ok)
                .filter_map(|e| {
                    let file = e.file_name().to_string_lossy().into_owned();
                    let (_, pid) = file.strip_prefix('.')?.rsplit_once(".partial-")?;
                    let pid: u32 = pid.parse().ok()?;
                    (pid != std::process::id() && !alive(pid) && e.path().is_dir())
                        .then(|| e.path())
                })
                .collect()
        })
        .unwrap_or_default();
    out.sort();
    out.retain(|p| std::fs::remove_dir_all(p).is_ok());
    out
}

fn io(path: &Path, e: std::io::Error) -> Error {
    Error::io(path, e)
}

impl PendingDir {
    /// Starts a run directory at `target`. An existing `target` must be an earlier run
    /// directory (it holds `manifest.json`) or empty; it is replaced only at commit.
    pub fn start(target: PathBuf) -> Result<Self, Error> {
        if target.exists() {
            if let Some(foreign) = foreign_entry(&target) {
                return Err(Error::BadValue {
                    key: "--out".into(),
                    value: target.display().to_string(),
                    expected: format!(
                        "a new directory, an empty one, or an earlier somalab run directory; \
                         this one holds `{foreign}`, which its manifest does not list as written \
                         by a run, so nothing in it is replaced"
                    ),
                });
            }
        }
        let parent = target
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_else(|| PathBuf::from("."));
        let parent = if parent.as_os_str().is_empty() {
            PathBuf::from(".")
        } else {
            parent
        };
        std::fs::create_dir_all(&parent).map_err(|e| io(&parent, e))?;
        let name = target.file_name().and_then(|n| n.to_str()).unwrap_or("run");
        let tmp = parent.join(format!(".{name}.partial-{}", std::process::id()));
        if tmp.exists() {
            std::fs::remove_dir_all(&tmp).map_err(|e| io(&tmp, e))?;
        }
        std::fs::create_dir_all(tmp.join("figures")).map_err(|e| io(&tmp, e))?;
        Ok(Self {
            stale: stale_partials(&parent, name),
            target,
            tmp,
            committed: false,
        })
    }

    /// Writes a file inside the pending directory.
    pub fn write(&self, rel: &str, contents: &[u8]) -> Result<(), Error> {
        let p = self.tmp.join(rel);
        if let Some(d) = p.parent() {
            std::fs::create_dir_all(d).map_err(|e| io(d, e))?;
        }
        std::fs::write(&p, contents).map_err(|e| io(&p, e))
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
        let mut w = std::io::BufWriter::with_capacity(1 << 16, file);
        fill(&mut w)?;
        w.flush().map_err(|e| io(&p, e))
    }

    /// Moves the finished directory into place (replacing an earlier run there).
    pub fn commit(mut self) -> Result<PathBuf, Error> {
        let result = self.move_into_place();
        self.committed = true;
        result.map(|_| self.target.clone())
    }

    fn move_into_place(&self) -> Result<(), Error> {
        // Issue 18, class 6: a failed rename says where the finished run is, and an earlier
        // run moved aside goes back in place.
        let kept = |step: &str, e: std::io::Error| Error::Io {
            path: self.target.display().to_string(),
            message: format!(
                "{step} failed ({e}); the finished run is kept in {}: move it there by hand",
                self.tmp.display()
            ),
        };
        if self.target.exists() {
            let old = self.tmp.with_extension("old");
            std::fs::rename(&self.target, &old)
                .map_err(|e| kept("moving the earlier run aside", e))?;
            if let Err(e) = std::fs::rename(&self.tmp, &self.target) {
                let back = std::fs::rename(&old, &self.target);
                let mut err = kept("renaming the run into place", e);
                if let (Err(b), Error::Io { message, .. }) = (back, &mut err) {
                    message.push_str(&format!("; the earlier run is in {} ({b})", old.display()));
                }
                return Err(err);
            }
            std::fs::remove_dir_all(&old).map_err(|e| Error::Io {
                path: old.display().to_string(),
                message: format!(
                    "the run is in place, but the earlier one could not be removed ({e}): \
                     remove it by hand"
                ),
            })?;
        } else {
            std::fs::rename(&self.tmp, &self.target)
                .map_err(|e| kept("renaming the run into place", e))?;
        }
        Ok(())
    }
}

/// The first entry of an existing `dir` that a somalab run did not write, if any (`None` for an
/// empty directory, or a run directory holding only what its `manifest.json` lists).
fn foreign_entry(dir: &Path) -> Option<String> {
    let names = |d: &Path| -> Vec<String> {
        std::fs::read_dir(d)
            .map(|r| {
                r.filter_map(Result::ok)
                    .map(|e| e.file_name().to_string_lossy().into_owned())
                    .collect()
            })
            .unwrap_or_default()
    };
    let top = names(dir);
    if top.is_empty() {
        return None;
    }
    let manifest: Option<serde_json::Value> = std::fs::read_to_string(dir.join("manifest.json"))
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .filter(|m: &serde_json::Value| m.get("somalab_version").is_some());
    let Some(manifest) = manifest else {
        return top.into_iter().next();
    };
    // Every path the manifest lists, relative to the run directory.
    let mut listed = std::collections::BTreeSet::new();
    fn collect(v: &serde_json::Value, out: &mut std::collections::BTreeSet<String>) {
        match v {
            serde_json::Value::String(s) => {
                out.insert(s.clone());
            }
            serde_json::Value::Array(a) => a.iter().for_each(|x| collect(x, out)),
            serde_json::Value::Object(o) => o.values().for_each(|x| collect(x, out)),
            _ => {}
        }
    }
    if let Some(files) = manifest.get("files") {
        collect(files, &mut listed);
    }
    for name in top {
        match name.as_str() {
            "manifest.json" | "scenario.toml" => {}
            "figures" | "matrices" | "snapshots" => {
                for inner in names(&dir.join(&name)) {
                    let rel = format!("{name}/{inner}");
                    let ok =
                        listed.contains(&rel) || (name == "snapshots" && inner.ends_with(".json"));
                    if !ok {
                        return Some(rel);
                    }
                }
            }
            other if listed.contains(other) => {}
            other => return Some(other.to_string()),
        }
    }
    None
}

impl Drop for PendingDir {
    /// A run that ends in an error before it is committed leaves nothing behind.
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.tmp);
        }
    }
}

/// Writes `contents` to `path` through a temporary file and a rename.
pub fn write_atomic(path: &Path, contents: &[u8]) -> Result<(), Error> {
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("out");
    let tmp = path.with_file_name(format!(".{name}.partial-{}", std::process::id()));
    std::fs::write(&tmp, contents).map_err(|e| io(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| io(path, e))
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

    /// Issue 18, class 6: when the final rename fails, the error says where the run is, and an
    /// earlier run that was moved aside is back in place.
    #[test]
    fn class_6_a_failed_final_rename_says_where_the_run_is_and_keeps_the_earlier_one() {
        let d = scratch("rename");
        let target = d.join("run");
        let earlier = PendingDir::start(target.clone()).unwrap();
        earlier
            .write("manifest.json", br#"{"somalab_version": "0", "files": {}}"#)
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
