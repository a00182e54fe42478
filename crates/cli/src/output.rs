//! Output folders written whole or not at all (issue 16).
//!
//! A command that writes a folder (`--out DIR`, `--plots DIR`) writes into a fresh temporary
//! folder beside it, `.<DIR name>.partial-<pid>-<random>` in DIR's parent, and renames it to
//! DIR when everything is written ([`OutputDir::commit`]). So:
//!
//! - a failure (an unwritable file, an error half-way) leaves nothing: the temporary folder is
//!   removed when the [`OutputDir`] is dropped without a commit, and DIR keeps what it held;
//! - an old run's files never mix with a new one's: an existing DIR is replaced as a whole;
//! - a process killed mid-run leaves only its `.partial-` folder, which the next run in the same
//!   parent removes (its process no longer exists).
//!
//! An existing DIR is replaced only when it is empty or holds nothing but files of the kinds
//! hoverlab writes (`.csv`, `.json`, `.svg`, `.html`, `.md`, `.toml`); any other entry (a
//! subfolder, a recording) refuses the run, naming it, so a mistyped `--out .` never deletes
//! the user's files.
//!
//! A single output file (`identify --plot`, `--merge-into`) is written by
//! [`crate::common::write_atomic`].

use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};

/// File kinds hoverlab writes into an output folder: an existing folder holding only these is
/// an earlier run's and may be replaced.
const OUTPUT_EXTENSIONS: [&str; 6] = ["csv", "json", "svg", "html", "md", "toml"];

/// A temporary folder that becomes `final_dir` on [`OutputDir::commit`] and vanishes otherwise.
pub struct OutputDir {
    tmp: Option<tempfile::TempDir>,
    final_dir: PathBuf,
}

impl OutputDir {
    /// Start writing `dir`: checks that an existing `dir` may be replaced, creates its parent,
    /// removes stale `.partial-` folders of killed runs and creates the temporary folder.
    pub fn create(dir: &Path) -> Result<OutputDir> {
        let name = dir
            .file_name()
            .and_then(|n| n.to_str())
            .filter(|n| *n != "." && *n != "..")
            .with_context(|| format!("output folder {}: name a folder (not `.`, `..` or `/`)", dir.display()))?
            .to_string();
        let parent = match dir.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        if dir.exists() {
            check_replaceable(dir)?;
        }
        std::fs::create_dir_all(&parent).with_context(|| format!("cannot create directory {}", parent.display()))?;
        remove_stale_partials(&parent, &name);
        let tmp = tempfile::Builder::new()
            .prefix(&format!(".{name}.partial-{}-", std::process::id()))
            .tempdir_in(&parent)
            .with_context(|| format!("cannot create a temporary folder in {}", parent.display()))?;
        Ok(OutputDir {
            tmp: Some(tmp),
            final_dir: dir.to_path_buf(),
        })
    }

    /// Where to write now (the temporary folder).
    pub fn path(&self) -> &Path {
        self.tmp.as_ref().map_or(self.final_dir.as_path(), |t| t.path())
    }

    /// Write one file `name` (a plain file name) into the folder.
    pub fn write(&self, name: &str, contents: &[u8]) -> Result<()> {
        let p = self.path().join(name);
        std::fs::write(&p, contents).with_context(|| format!("cannot write {}", self.final_dir.join(name).display()))
    }

    /// Everything is written: the temporary folder replaces `dir` (an earlier `dir` is moved
    /// aside first and removed after, so at every moment `dir` is either the old run or the new
    /// one).
    pub fn commit(mut self) -> Result<()> {
        let Some(tmp) = self.tmp.take() else {
            return Ok(());
        };
        let tmp = tmp.keep();
        #[cfg(unix)]
        {
            // a plain folder's usual mode (tempfile creates 0700)
            use std::os::unix::fs::PermissionsExt as _;
            let _ = std::fs::set_permissions(&tmp, std::fs::Permissions::from_mode(0o755));
        }
        let old = if self.final_dir.exists() {
            check_replaceable(&self.final_dir)?;
            let aside = tmp.with_extension("old");
            std::fs::rename(&self.final_dir, &aside)
                .with_context(|| format!("cannot move the earlier {} aside", self.final_dir.display()))?;
            Some(aside)
        } else {
            None
        };
        if let Err(e) = std::fs::rename(&tmp, &self.final_dir) {
            if let Some(aside) = &old {
                let _ = std::fs::rename(aside, &self.final_dir);
            }
            let _ = std::fs::remove_dir_all(&tmp);
            return Err(e).with_context(|| format!("cannot move the finished output to {}", self.final_dir.display()));
        }
        if let Some(aside) = old {
            std::fs::remove_dir_all(&aside)
                .with_context(|| format!("cannot remove the earlier output {}", aside.display()))?;
        }
        Ok(())
    }
}

/// An existing output folder may be replaced when it holds only files hoverlab writes.
fn check_replaceable(dir: &Path) -> Result<()> {
    if !dir.is_dir() {
        bail!("output folder {} exists and is not a folder", dir.display());
    }
    for e in std::fs::read_dir(dir).with_context(|| format!("cannot read {}", dir.display()))? {
        let e = e.with_context(|| format!("cannot read {}", dir.display()))?;
        let p = e.path();
        let ours = e.file_type().is_ok_and(|t| t.is_file())
            && p.extension()
                .and_then(|x| x.to_str())
                .is_some_and(|x| OUTPUT_EXTENSIONS.contains(&x));
        if !ours {
            bail!(
                "output folder {} holds {}, which hoverlab did not write: the folder is replaced as a whole, \
                 so choose a new or empty one",
                dir.display(),
                p.display()
            );
        }
    }
    Ok(())
}

/// Remove `.NAME.partial-PID-*` folders (and their `.old` twins) in `parent` whose process is
/// gone (a run killed mid-write). Only where `/proc` tells which processes live.
fn remove_stale_partials(parent: &Path, name: &str) {
    if !Path::new("/proc/self").exists() {
        return;
    }
    let prefix = format!(".{name}.partial-");
    let Ok(entries) = std::fs::read_dir(parent) else {
        return;
    };
    for e in entries.flatten() {
        let file = e.file_name();
        let Some(rest) = file.to_str().and_then(|f| f.strip_prefix(&prefix)) else {
            continue;
        };
        let Some(pid) = rest.split('-').next().and_then(|p| p.parse::<u32>().ok()) else {
            continue;
        };
        if pid != std::process::id() && !Path::new(&format!("/proc/{pid}")).exists() {
            let _ = std::fs::remove_dir_all(e.path());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::OutputDir;

    #[test]
    fn a_dropped_run_leaves_nothing_and_a_committed_one_replaces_the_old_whole() {
        let root = tempfile::tempdir().unwrap();
        let out = root.path().join("out");
        let o = OutputDir::create(&out).unwrap();
        o.write("a.csv", b"1").unwrap();
        drop(o);
        assert_eq!(std::fs::read_dir(root.path()).unwrap().count(), 0);
        let o = OutputDir::create(&out).unwrap();
        o.write("a.csv", b"1").unwrap();
        o.write("b.csv", b"2").unwrap();
        o.commit().unwrap();
        let o = OutputDir::create(&out).unwrap();
        o.write("a.csv", b"3").unwrap();
        o.commit().unwrap();
        let names: Vec<_> = std::fs::read_dir(&out)
            .unwrap()
            .flatten()
            .map(|e| e.file_name())
            .collect();
        assert_eq!(names, ["a.csv"]);
        assert_eq!(std::fs::read(out.join("a.csv")).unwrap(), b"3");
        assert_eq!(std::fs::read_dir(root.path()).unwrap().count(), 1);
    }

    #[test]
    fn a_folder_with_foreign_files_is_never_replaced() {
        let root = tempfile::tempdir().unwrap();
        std::fs::write(root.path().join("flight.ulg"), b"x").unwrap();
        let e = OutputDir::create(root.path()).err().unwrap();
        assert!(format!("{e:#}").contains("flight.ulg"), "{e:#}");
        assert!(root.path().join("flight.ulg").exists());
    }

    #[test]
    fn a_killed_runs_partial_folder_is_removed_by_the_next_run() {
        let root = tempfile::tempdir().unwrap();
        // pid 4194304 is above Linux's largest (2^22): no such process.
        let stale = root.path().join(".out.partial-4194304-abc");
        std::fs::create_dir(&stale).unwrap();
        std::fs::write(stale.join("mekf.csv"), b"half").unwrap();
        let o = OutputDir::create(&root.path().join("out")).unwrap();
        assert!(!stale.exists());
        o.commit().unwrap();
    }
}
