//! Where a run's outputs go, checked before anything is written, and written whole or not at
//! all.
//!
//! Every verb that writes files registers its inputs and its outputs with one [`Outputs`]
//! before it writes anything. Paths are compared after canonicalisation (symlinks resolved,
//! `./m.hbm` and `m.hbm` the same file; an output that does not exist yet is its canonical
//! directory joined with its name), so an output can never replace an input of the same run or
//! another of its outputs, whatever spelling or link leads to it.
//!
//! Files are written through [`PendingFile`]: a temporary file in the target's own directory,
//! renamed over the target only once it is complete, so a run that fails half-way leaves the
//! old file as it was (and no temporary behind).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Why an output path was refused or could not be written.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// The output is one of the run's inputs.
    #[error(
        "refusing to write `{output}`: it is the input `{input}`{via}; write the output to another file"
    )]
    IsInput {
        /// The output path as given.
        output: String,
        /// The input path as given.
        input: String,
        /// `" (through a link)"` or another note on how the two paths meet, or empty.
        via: String,
    },
    /// Two outputs of the run are the same file.
    #[error(
        "refusing to write `{second}`: it is the same file as the output `{first}`; give each output its own path"
    )]
    SameOutput {
        /// The first output, as given.
        first: String,
        /// The second output, as given.
        second: String,
    },
    /// The directory of an output does not exist.
    #[error("cannot write `{path}`: the directory `{dir}` does not exist; create it first")]
    NoDirectory {
        /// The output path as given.
        path: String,
        /// Its directory.
        dir: String,
    },
    /// The output exists and the verb does not overwrite without `--force`.
    #[error("`{path}` exists; give --force to overwrite it")]
    Exists {
        /// The output path as given.
        path: String,
    },
    /// The output path names a directory.
    #[error("cannot write `{path}`: it is a directory")]
    IsDirectory {
        /// The output path as given.
        path: String,
    },
    /// The operating system refused.
    #[error("cannot write `{path}`: {source}")]
    Io {
        /// The path as given.
        path: String,
        /// What the operating system said.
        source: std::io::Error,
    },
}

/// One registered path: as given (for messages) and canonical (for comparison).
#[derive(Debug, Clone)]
struct Entry {
    given: PathBuf,
    canonical: PathBuf,
    /// Whether the given path itself is a symbolic link.
    link: bool,
}

/// The inputs and outputs of one run, checked against each other.
#[derive(Debug, Default)]
pub struct Outputs {
    inputs: Vec<Entry>,
    outputs: Vec<Entry>,
}

impl Outputs {
    /// No paths yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Register a file the run reads. A path that cannot be resolved (it does not exist) is
    /// kept as given: reading it fails on its own, with its own message.
    pub fn input(&mut self, path: &Path) {
        let canonical = resolve(path);
        self.inputs.push(Entry {
            given: path.to_path_buf(),
            canonical,
            link: is_link(path),
        });
    }

    /// Register a file the run writes, whose directory must exist; returns the canonical path
    /// to write (through any symbolic link, as a plain write would).
    ///
    /// # Errors
    /// The directory does not exist, the path is a directory, it exists and `force` is false
    /// (`force: None` means the verb overwrites without asking), or it is an input or another
    /// output of the run.
    pub fn output(&mut self, path: &Path, force: Option<bool>) -> Result<PathBuf, OutputError> {
        let given = path.display().to_string();
        let dir = parent(path);
        if !dir.is_dir() {
            return Err(OutputError::NoDirectory {
                path: given,
                dir: dir.display().to_string(),
            });
        }
        if path.is_dir() {
            return Err(OutputError::IsDirectory { path: given });
        }
        if force == Some(false) && path.exists() {
            return Err(OutputError::Exists { path: given });
        }
        self.register(path)
    }

    /// Register a file the run writes into a directory it may still have to create (`draw -o
    /// DIR`): the checks of [`output`](Self::output) except the directory's existence.
    ///
    /// # Errors
    /// As [`output`](Self::output).
    pub fn output_in(&mut self, dir: &Path, name: &str) -> Result<PathBuf, OutputError> {
        let path = dir.join(name);
        if path.is_dir() {
            return Err(OutputError::IsDirectory {
                path: path.display().to_string(),
            });
        }
        self.register(&path)
    }

    /// Register a directory the run fills with files whose names start with `prefix`
    /// (`point-`): refused when an input lives there under such a name.
    ///
    /// # Errors
    /// [`OutputError::IsInput`] naming that input.
    pub fn directory(&mut self, dir: &Path, prefix: &str) -> Result<(), OutputError> {
        let canonical = resolve(dir);
        for input in &self.inputs {
            let inside = input.canonical.parent() == Some(canonical.as_path());
            let named = input
                .canonical
                .file_name()
                .is_some_and(|n| n.to_string_lossy().starts_with(prefix));
            if inside && named {
                return Err(OutputError::IsInput {
                    output: dir.join(format!("{prefix}…")).display().to_string(),
                    input: input.given.display().to_string(),
                    via: String::new(),
                });
            }
        }
        Ok(())
    }

    fn register(&mut self, path: &Path) -> Result<PathBuf, OutputError> {
        let canonical = resolve(path);
        let link = is_link(path);
        if let Some(input) = self.inputs.iter().find(|i| i.canonical == canonical) {
            let via = if link || input.link {
                " (through a symbolic link)".to_string()
            } else if input.given != path {
                format!(" (both resolve to `{}`)", canonical.display())
            } else {
                String::new()
            };
            return Err(OutputError::IsInput {
                output: path.display().to_string(),
                input: input.given.display().to_string(),
                via,
            });
        }
        if let Some(first) = self.outputs.iter().find(|o| o.canonical == canonical) {
            return Err(OutputError::SameOutput {
                first: first.given.display().to_string(),
                second: path.display().to_string(),
            });
        }
        self.outputs.push(Entry {
            given: path.to_path_buf(),
            canonical: canonical.clone(),
            link,
        });
        Ok(canonical)
    }
}

/// The directory of `path` (`.` for a bare file name).
fn parent(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

fn is_link(path: &Path) -> bool {
    std::fs::symlink_metadata(path).is_ok_and(|m| m.file_type().is_symlink())
}

/// The canonical form of `path`: itself when it exists (links followed), else the canonical
/// form of its nearest existing ancestor joined with the rest.
fn resolve(path: &Path) -> PathBuf {
    if let Ok(canonical) = std::fs::canonicalize(path) {
        return canonical;
    }
    let absolute = if path.is_absolute() {
        path.to_path_buf()
    } else {
        std::env::current_dir()
            .map(|d| d.join(path))
            .unwrap_or_else(|_| path.to_path_buf())
    };
    let mut rest = Vec::new();
    let mut ancestor = absolute.as_path();
    loop {
        if let Ok(canonical) = std::fs::canonicalize(ancestor) {
            return rest.iter().rev().fold(canonical, |p, c| p.join(c));
        }
        match (ancestor.parent(), ancestor.file_name()) {
            (Some(up), Some(name)) => {
                rest.push(name.to_os_string());
                ancestor = up;
            }
            _ => return absolute,
        }
    }
}

/// A file being written: a temporary file beside the target, renamed over it by
/// [`commit`](Self::commit). Dropped without a commit, it removes the temporary and leaves the
/// target as it was.
#[derive(Debug)]
pub struct PendingFile {
    target: PathBuf,
    temporary: PathBuf,
    file: Option<BufWriter<File>>,
}

impl PendingFile {
    /// Start writing `target` (a path [`Outputs`] returned).
    ///
    /// # Errors
    /// The temporary file cannot be created in the target's directory.
    pub fn create(target: &Path) -> Result<Self, OutputError> {
        let name = target
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "output".into());
        let dir = parent(target);
        let io = |source| OutputError::Io {
            path: target.display().to_string(),
            source,
        };
        // A fresh name per attempt, so a stale temporary from a killed run is never reused.
        let mut attempt = 0u32;
        loop {
            let temporary = dir.join(format!(
                ".{name}.hydrobond-{}-{attempt}.tmp",
                std::process::id()
            ));
            match File::options()
                .write(true)
                .create_new(true)
                .open(&temporary)
            {
                Ok(file) => {
                    return Ok(Self {
                        target: target.to_path_buf(),
                        temporary,
                        file: Some(BufWriter::new(file)),
                    });
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && attempt < 100 => {
                    attempt += 1;
                }
                Err(e) => return Err(io(e)),
            }
        }
    }

    /// Flush, sync and rename the temporary over the target.
    ///
    /// # Errors
    /// A write, sync or rename fails (the target is then left as it was).
    pub fn commit(mut self) -> Result<(), OutputError> {
        let io = |source| OutputError::Io {
            path: self.target.display().to_string(),
            source,
        };
        if let Some(file) = self.file.take() {
            let file = file.into_inner().map_err(|e| io(e.into_error()))?;
            file.sync_all().map_err(io)?;
        }
        std::fs::rename(&self.temporary, &self.target).map_err(io)
    }
}

impl Write for PendingFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        match &mut self.file {
            Some(f) => f.write(buf),
            None => Err(std::io::Error::other("the file is already committed")),
        }
    }

    fn flush(&mut self) -> std::io::Result<()> {
        match &mut self.file {
            Some(f) => f.flush(),
            None => Ok(()),
        }
    }
}

impl Drop for PendingFile {
    fn drop(&mut self) {
        if self.file.take().is_some() {
            // Not committed: the target keeps its old content; a failed removal only leaves a
            // hidden temporary behind.
            let _ = std::fs::remove_file(&self.temporary);
        }
    }
}

/// Write `bytes` to `target` whole: a temporary file beside it, then a rename.
///
/// # Errors
/// As [`PendingFile::create`] and [`PendingFile::commit`].
pub fn write_whole(target: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    let mut file = PendingFile::create(target)?;
    file.write_all(bytes).map_err(|source| OutputError::Io {
        path: target.display().to_string(),
        source,
    })?;
    file.commit()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("hydrobond-output-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("a scratch directory");
        dir
    }

    #[test]
    fn an_output_that_is_an_input_by_another_spelling_is_refused() {
        let dir = scratch("spelling");
        let model = dir.join("m.hbm");
        std::fs::write(&model, "title x\n").expect("write");
        let mut outputs = Outputs::new();
        outputs.input(&model);
        std::fs::create_dir_all(dir.join("sub")).expect("a subdirectory");
        let other = dir.join("sub").join("..").join("m.hbm");
        let error = outputs.output(&other, None).expect_err("refused");
        assert!(matches!(error, OutputError::IsInput { .. }), "{error}");
        assert!(error.to_string().contains("both resolve to"), "{error}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[cfg(unix)]
    #[test]
    fn an_output_through_a_symlink_to_an_input_is_refused() {
        let dir = scratch("link");
        let model = dir.join("m.hbm");
        std::fs::write(&model, "title x\n").expect("write");
        let link = dir.join("out.csv");
        std::os::unix::fs::symlink(&model, &link).expect("symlink");
        let mut outputs = Outputs::new();
        outputs.input(&model);
        let error = outputs.output(&link, None).expect_err("refused");
        assert!(error.to_string().contains("symbolic link"), "{error}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn two_outputs_to_one_file_and_a_missing_directory_are_refused() {
        let dir = scratch("same");
        let mut outputs = Outputs::new();
        let first = outputs.output(&dir.join("x"), None).expect("first");
        assert_eq!(first, resolve(&dir).join("x"));
        let error = outputs.output(&dir.join("x"), None).expect_err("refused");
        assert!(matches!(error, OutputError::SameOutput { .. }), "{error}");
        let missing = outputs.output(&dir.join("nodir").join("p.svg"), None);
        assert!(matches!(missing, Err(OutputError::NoDirectory { .. })));
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn an_uncommitted_file_leaves_the_target_as_it_was() {
        let dir = scratch("pending");
        let target = dir.join("t.csv");
        std::fs::write(&target, "old").expect("write");
        {
            let mut file = PendingFile::create(&target).expect("create");
            file.write_all(b"new, half").expect("write");
        }
        assert_eq!(
            std::fs::read_to_string(&target).ok().as_deref(),
            Some("old")
        );
        let left: Vec<_> = std::fs::read_dir(&dir).expect("dir").collect();
        assert_eq!(left.len(), 1, "no temporary left behind");
        write_whole(&target, b"new").expect("write whole");
        assert_eq!(
            std::fs::read_to_string(&target).ok().as_deref(),
            Some("new")
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}
