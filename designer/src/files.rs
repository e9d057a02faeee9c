//! Files: controllers in any form, and atomic writes (nothing half-written survives a crash).

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow, bail};
use fsm_format::{Controller, Form, Method, automode};

/// Writes `bytes` to `path` atomically: to a temporary file beside it, flushed to disk, then
/// renamed over `path`. A crash leaves either the old file or the new one, never a mix.
///
/// A `path` that is not a regular file (a device such as /dev/stdout, a FIFO, a socket) is
/// written straight to, never replaced: its reader gets the bytes, and a write that fails
/// (/dev/full) is an error. A directory is refused.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    if let Ok(meta) = fs::metadata(path) {
        if meta.is_dir() {
            bail!("{} is a directory, not a file to write", path.display());
        }
        if !meta.is_file() {
            let mut f = fs::OpenOptions::new()
                .write(true)
                .open(path)
                .with_context(|| format!("cannot open {} for writing", path.display()))?;
            f.write_all(bytes).and_then(|()| f.flush()).with_context(|| format!("cannot write {}", path.display()))?;
            return Ok(());
        }
    }
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let name = path.file_name().ok_or_else(|| anyhow!("{}: not a file name", path.display()))?;
    let tmp: PathBuf = dir.join(format!(".{}.tmp-{}", name.to_string_lossy(), std::process::id()));
    let result = (|| {
        let mut f = fs::File::create(&tmp).with_context(|| format!("cannot create {}", tmp.display()))?;
        f.write_all(bytes).with_context(|| format!("cannot write {}", tmp.display()))?;
        f.sync_all().with_context(|| format!("cannot flush {}", tmp.display()))?;
        fs::rename(&tmp, path).with_context(|| format!("cannot move {} to {}", tmp.display(), path.display()))
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result
}

/// The form of `path`, from its extension, or an error listing the known ones.
pub fn form_of(path: &Path) -> Result<Form> {
    Form::from_path(&path.to_string_lossy()).ok_or_else(|| {
        anyhow!("{}: unknown controller file extension (expected .gfsm, .toml or .automode)", path.display())
    })
}

/// Reads a controller file of any form. Warnings of the AutoMoDe reader go to stderr.
pub fn read_controller(path: &Path, method: Option<Method>, strict: bool) -> Result<Controller> {
    let form = form_of(path)?;
    let bytes = fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    let decoded = fsm_format::decode(form, &bytes, method, automode::Options { strict })
        .with_context(|| format!("{} is not a valid controller", path.display()))?;
    for w in &decoded.warnings {
        eprintln!("warning: {}: {w}", path.display());
    }
    Ok(decoded.controller)
}

/// Reads an AutoMoDe string as a `method` controller (`what` names it in errors); its warnings
/// go to stderr.
pub fn controller_from_automode(method: Method, string: &str, strict: bool, what: &str) -> Result<Controller> {
    let parsed = automode::parse(method, string, automode::Options { strict }).with_context(|| what.to_string())?;
    for w in &parsed.warnings {
        eprintln!("warning: {w}");
    }
    Ok(parsed.controller)
}

/// Writes `controller` to `path` in the form its extension names, atomically.
pub fn write_controller(path: &Path, controller: &Controller) -> Result<()> {
    let form = form_of(path)?;
    let bytes = fsm_format::encode(form, controller).map_err(|e| anyhow!("{}: {e}", path.display()))?;
    if form == Form::AutoMoDe && controller.pfsm().is_none() {
        bail!("{}: networks have no AutoMoDe form; use .gfsm or .toml", path.display());
    }
    write_atomic(path, &bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atomic_write_replaces_and_leaves_no_temporary() {
        let dir = std::env::temp_dir().join(format!("gianduja-files-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let path = dir.join("c.toml");
        write_atomic(&path, b"one").unwrap();
        write_atomic(&path, b"two").unwrap();
        assert_eq!(fs::read(&path).unwrap(), b"two");
        let names: Vec<_> = fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(names.len(), 1, "{names:?}");
        assert!(write_atomic(&dir.join("missing/c.toml"), b"x").is_err());
        fs::remove_dir_all(&dir).unwrap();
    }
}
