//! Files, as every command reads and writes them:
//! - atomic writes, of one file or of several all or none ([`write_atomic`],
//!   [`write_all_atomic`], [`create_atomic`]), whose temporaries a signal removes
//!   ([`end_by_signal`]) and a later write removes if a killed process left them
//!   ([`remove_stale_beside`]), and the removal of an earlier run's outputs ([`remove_stale`]);
//! - the checks before a command writes ([`check_outputs`], [`check_extension`]);
//! - bounded reads ([`read_bounded`], [`read_text`], the sizes in [`limit`]);
//! - scratch directories ([`Scratch`], [`temp_root`]);
//! - controllers in any form ([`read_controller`], [`write_controller`]).

use std::borrow::Cow;
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow, bail};
use fsm_format::{Controller, Form, Method, automode};
use hal::host::{Stream, standard_stream};

/// `path` with `suffix` appended to its file name (`stop.gfsm` → `stop.gfsm.log`).
pub fn appended(path: &Path, suffix: &str) -> PathBuf {
    let mut name = path.as_os_str().to_owned();
    name.push(suffix);
    PathBuf::from(name)
}

/// Writes `bytes` to `path` atomically: to a temporary file beside it, flushed to disk, then
/// renamed over `path`. A crash leaves either the old file or the new one, never a mix.
///
/// A `path` that is not a regular file (a device, a FIFO, a socket) is written straight to,
/// never replaced: its reader gets the bytes, and a write that fails (/dev/full) is an error. A
/// path that leads to this process's standard output or error (`/dev/stdout`, a link to it, the
/// file the shell sent it to) is written through that stream. A symbolic link stays a link: the
/// file it leads to is replaced. A directory is refused. A file replaced keeps its mode, and the
/// directory is flushed to disk after the rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    write_all_atomic(&[(path, bytes)])
}

/// Whether a file a write makes is a program. A new file gets the umask's mode, 0755 for a
/// script; a file replaced keeps its mode (a script its owner's, with the execute bit), set on
/// its temporary before it is renamed into place, so that no script is ever there without it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// A file to read.
    Data,
    /// A script to run.
    Executable,
}

/// Writes several files as [`write_atomic`] does, all or none as far as writing goes: every
/// one is written beside its place and flushed before any is renamed into it, so that a full
/// disk or a failed write leaves every file as it was (and no temporary file behind). Only a
/// rename that fails midway (renames take no space) leaves the files before it replaced; files
/// that are not regular (devices, FIFOs) and the standard streams are written to last.
pub fn write_all_atomic(files: &[(&Path, &[u8])]) -> Result<()> {
    let data: Vec<(&Path, &[u8], Mode)> = files.iter().map(|&(path, bytes)| (path, bytes, Mode::Data)).collect();
    write_all_atomic_as(&data)
}

/// [`write_all_atomic`] of files each of its [`Mode`].
fn write_all_atomic_as(files: &[(&Path, &[u8], Mode)]) -> Result<()> {
    write_staged(files.len(), |k| Ok((files[k].0, Cow::Borrowed(files[k].1), files[k].2)))
}

/// Writes the files at `paths` as [`write_all_atomic`] does, the bytes of the `k`th made by
/// `bytes_of(k)` just before it is staged, so that one file's bytes at a time are in memory
/// (a replay's thousands of frames: found by the thirteenth session's review). A file that
/// cannot be made leaves every one as it was.
pub fn write_all_atomic_made(paths: &[PathBuf], mut bytes_of: impl FnMut(usize) -> Result<Vec<u8>>) -> Result<()> {
    write_staged(paths.len(), |k| Ok((paths[k].as_path(), Cow::Owned(bytes_of(k)?), Mode::Data)))
}

/// The work of [`write_all_atomic_as`] and [`write_all_atomic_made`]: the `count` files `file`
/// gives, staged one by one, then renamed into place.
fn write_staged<'a>(
    count: usize,
    mut file: impl FnMut(usize) -> Result<(&'a Path, Cow<'a, [u8]>, Mode)>,
) -> Result<()> {
    let mut staged: Vec<Staged> = Vec::new();
    let mut straight = Vec::new();
    for k in 0..count {
        let made = file(k).and_then(|(path, bytes, mode)| {
            if let Some(stream) = standard_stream(path) {
                straight.push((path, bytes, Some(stream)));
                return Ok(());
            }
            match stage(path, &bytes, mode)? {
                Some(file) => staged.push(file),
                None => straight.push((path, bytes, None)),
            }
            Ok(())
        });
        if let Err(e) = made {
            staged.iter().for_each(Staged::discard);
            return Err(e);
        }
    }
    for (i, file) in staged.iter().enumerate() {
        if let Err(e) = fs::rename(&file.tmp, &file.path) {
            staged[i..].iter().for_each(Staged::discard);
            return Err(e).with_context(|| format!("cannot move {} to {}", file.tmp.display(), file.path.display()));
        }
        live_temporaries().retain(|t| *t != file.tmp);
    }
    sync_directories(staged.iter().map(|f| f.path.as_path()));
    for (path, bytes, stream) in straight {
        let written = match stream {
            // Through this process's own descriptor, so that what it prints before and after
            // follows in order (a new opening of the file behind it would write from its start).
            Some(Stream::Out) => {
                let mut out = std::io::stdout().lock();
                out.write_all(&bytes).and_then(|()| out.flush())
            }
            Some(Stream::Err) => std::io::stderr().lock().write_all(&bytes),
            None => open_special(path)?.write_all(&bytes),
        };
        written.with_context(|| format!("cannot write {}", path.display()))?;
    }
    Ok(())
}

/// Writes `files` as [`write_all_atomic`] does, after making the directory `dir` (some or all of
/// them go into it) where it is missing, with its missing parents. Where the writing fails (a
/// full disk), the directories made here are removed again: a failed command leaves no empty
/// directory behind.
pub fn write_all_atomic_making(dir: &Path, files: &[(&Path, &[u8], Mode)]) -> Result<()> {
    let missing: Vec<&Path> = dir.ancestors().take_while(|d| !d.as_os_str().is_empty() && !d.exists()).collect();
    fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    write_all_atomic_as(files).inspect_err(|_| {
        // Leaf first; one that is not empty (another process wrote in it) stays.
        for made in &missing {
            let _ = fs::remove_dir(made);
        }
    })
}

/// Removes the files in `dir` that a command of ours wrote there earlier (`ours`, by name) and
/// that its latest run did not write again (`kept`), so that the directory shows that run only
/// (a glob of frames, a report's figures). Returns the files removed; one that cannot be removed
/// is left, with a warning.
pub fn remove_stale(dir: &Path, ours: impl Fn(&str) -> bool, kept: &[PathBuf]) -> Vec<PathBuf> {
    let Ok(entries) = fs::read_dir(dir) else { return Vec::new() };
    let kept: std::collections::HashSet<&PathBuf> = kept.iter().collect();
    let mut removed = Vec::new();
    for path in entries.filter_map(|e| e.ok()).map(|e| e.path()) {
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        if !ours(name) || kept.contains(&path) || !path.is_file() {
            continue;
        }
        match fs::remove_file(&path) {
            Ok(()) => removed.push(path),
            Err(e) => tracing::warn!("could not remove {} of an earlier run: {e}", path.display()),
        }
    }
    removed
}

/// This host's name as the names of temporaries and lock claims hold it: short, so that a name
/// stays within the file system's limit beside a long one, and only letters, digits and dashes.
pub(crate) fn host_in_names() -> String {
    crate::process::this_host().chars().filter(|c| c.is_ascii_alphanumeric() || *c == '-').take(16).collect()
}

/// Opens the file `path` that is not a regular one (a device, a FIFO) for writing. A FIFO no
/// process reads is refused at once: opening it would wait for a reader, deaf to Ctrl-C.
pub fn open_special(path: &Path) -> Result<fs::File> {
    use nix::fcntl::{FcntlArg, OFlag, fcntl};
    use std::os::unix::fs::OpenOptionsExt as _;
    let shown = || hal::host::shown(path);
    let file = match fs::OpenOptions::new().write(true).custom_flags(OFlag::O_NONBLOCK.bits()).open(path) {
        Ok(file) => file,
        // ENXIO is also a socket's or an absent device's answer: those are not told "no reader".
        Err(e) if e.raw_os_error() == Some(nix::errno::Errno::ENXIO as i32) && hal::host::named_fifo(path) => {
            bail!("{} is a FIFO that no process reads: start its reader first, or give a file", shown())
        }
        Err(e) => return Err(e).with_context(|| format!("cannot open {} for writing", shown())),
    };
    // Written to as any file: a full pipe waits for its reader rather than failing.
    let flags = fcntl(&file, FcntlArg::F_GETFL).map(OFlag::from_bits_truncate);
    flags
        .and_then(|flags| fcntl(&file, FcntlArg::F_SETFL(flags - OFlag::O_NONBLOCK)))
        .with_context(|| format!("cannot write {}", shown()))?;
    Ok(file)
}

/// Whether `path` is this process's standard output (`/dev/stdout`, `/proc/self/fd/1`, or the
/// file or pipe it was sent to).
pub fn is_standard_output(path: &Path) -> bool {
    matches!(standard_stream(path), Some(Stream::Out))
}

/// A file written and flushed beside its place, `path`, under the name `tmp`.
struct Staged {
    tmp: PathBuf,
    path: PathBuf,
}

impl Staged {
    fn discard(&self) {
        let _ = fs::remove_file(&self.tmp);
        live_temporaries().retain(|t| *t != self.tmp);
    }
}

/// The temporary files of this process's atomic writes that are neither renamed into place nor
/// removed yet, and its [`Scratch`] directories: what [`end_by_signal`] removes.
fn live_temporaries() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    static LIVE: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());
    LIVE.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// What [`end_by_signal`] says before it ends the process: what the interrupted command kept.
fn last_word() -> std::sync::MutexGuard<'static, Option<String>> {
    static WORD: std::sync::Mutex<Option<String>> = std::sync::Mutex::new(None);
    WORD.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// Has [`end_by_signal`] say `text` on stderr if a signal ends the process (found by the
/// twenty-seventh probe: `experiment --paper`, interrupted, ended without a word).
pub fn say_if_interrupted(text: String) {
    *last_word() = Some(text);
}

/// Ends this process as `signal` would have ended it without a handler, after removing the
/// temporary files of the atomic writes under way: they would otherwise stay beside their
/// files for good (a `report` interrupted midway left a dozen). A write that starts meanwhile
/// waits for the end.
pub fn end_by_signal(signal: i32) -> ! {
    if let Some(text) = last_word().as_deref() {
        hal::host::say_on_stderr(format_args!("\n{text}\n"));
    }
    let live = live_temporaries();
    for tmp in live.iter() {
        if fs::symlink_metadata(tmp).is_ok_and(|m| m.is_dir()) {
            let _ = fs::remove_dir_all(tmp);
        } else {
            let _ = fs::remove_file(tmp);
        }
    }
    // For the signals it is given (SIGINT, SIGTERM, SIGHUP) this does not return: it raises the
    // signal with its default action, or aborts. An exit with the shell's code is the fallback.
    let _ = signal_hook::low_level::emulate_default_handler(signal);
    std::process::exit(128 + signal)
}

/// Removes what processes of this host killed mid-write (SIGKILL, a power cut) left in the
/// directory of `path`: atomic writes' temporaries (`.NAME.tmp-HOST-PID-N`, as [`write_atomic`]
/// names them) and lock takers' claims (`.NAME.claim-HOST-PID-…`), once they are a minute old
/// and their process no longer runs (found by the fourteenth probe: they stayed for good). A
/// write lasts seconds and a claim microseconds; another host's are left alone (its processes
/// cannot be looked for from here). Each directory is looked through once per process.
pub fn remove_stale_beside(path: &Path) {
    static LOOKED: std::sync::Mutex<Option<std::collections::HashSet<PathBuf>>> = std::sync::Mutex::new(None);
    let dir = hal::host::directory_of(path).to_path_buf();
    {
        let mut looked = LOOKED.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        if !looked.get_or_insert_with(Default::default).insert(dir.clone()) {
            return;
        }
    }
    let host = host_in_names();
    let Ok(entries) = fs::read_dir(&dir) else { return };
    for entry in entries.flatten() {
        let file = entry.file_name();
        let Some(pid) = file.to_str().and_then(|f| hidden_owner(f, &host)) else { continue };
        let age = entry.metadata().ok().and_then(|m| m.modified().ok()).and_then(|t| t.elapsed().ok());
        if age.is_some_and(|age| age > std::time::Duration::from_secs(60)) && !crate::process::process_alive(pid, None)
        {
            match fs::remove_file(entry.path()) {
                Ok(()) => tracing::info!("removed {}, left by a process that ended mid-write", entry.path().display()),
                Err(e) => tracing::debug!("cannot remove {}: {e}", entry.path().display()),
            }
        }
    }
}

/// Writes `bytes` beside `named` (through its links) for [`write_all_atomic`]; `None` where it
/// is not a regular file (to be written straight to).
fn stage(named: &Path, bytes: &[u8], mode: Mode) -> Result<Option<Staged>> {
    hal::host::not_a_dash("the output", named).map_err(|e| anyhow!(e))?;
    let existing = fs::metadata(named).ok();
    if let Some(meta) = &existing {
        if meta.is_dir() {
            bail!("{} is a directory, not a file to write", named.display());
        }
        if !meta.is_file() {
            return Ok(None);
        }
    }
    let path = hal::host::through_links(named).with_context(|| format!("cannot write {}", named.display()))?;
    let path = path.as_path();
    remove_stale_beside(path);
    let tmp = temporary_beside(path)?;
    let written = (|| {
        // Made and known under one lock: a signal's removal sees it, or waits for it.
        let created = {
            let mut live = live_temporaries();
            live.push(tmp.clone());
            fs::File::create(&tmp)
        };
        let mut f = created.with_context(|| {
            // The file to write (a link's target), not its temporary neighbour.
            format!("cannot write {} (creating {} beside it failed)", path.display(), tmp.display())
        })?;
        if let Some(bits) = mode_of_replacement(existing.as_ref(), mode) {
            use std::os::unix::fs::PermissionsExt as _;
            f.set_permissions(fs::Permissions::from_mode(bits)).with_context(|| {
                format!("cannot set the mode of {} (its temporary {})", path.display(), tmp.display())
            })?;
        }
        // The file the user named first: the temporary is ours.
        f.write_all(bytes)
            .with_context(|| format!("cannot write {} (its temporary {})", path.display(), tmp.display()))?;
        f.sync_all().with_context(|| format!("cannot flush {} (its temporary {})", path.display(), tmp.display()))
    })();
    let file = Staged { tmp, path: path.to_path_buf() };
    match written {
        Ok(()) => Ok(Some(file)),
        Err(e) => {
            file.discard();
            Err(e)
        }
    }
}

/// Flushes the directories of `paths` to disk, so that the names just renamed into them outlive
/// a power cut before whatever the caller does next (a design removes its checkpoint once its
/// controller is in place: found by the twenty-fourth probe). A file system whose directories
/// cannot be flushed this way is left to its own order.
fn sync_directories<'a>(paths: impl Iterator<Item = &'a Path>) {
    let mut done: Vec<&Path> = Vec::new();
    for path in paths {
        let dir = hal::host::directory_of(path);
        if done.contains(&dir) {
            continue;
        }
        done.push(dir);
        if let Err(e) = fs::File::open(dir).and_then(|d| d.sync_all()) {
            tracing::debug!("cannot flush the directory {}: {e}", dir.display());
        }
    }
}

/// The permission bits new contents are given: those of the file they replace (`existing`, its
/// metadata; a file kept private, 0600, stays private: found by the twenty-fourth probe), a
/// script's with its owner's execute bit; `None` for a new data file (the umask's mode).
fn mode_of_replacement(existing: Option<&fs::Metadata>, mode: Mode) -> Option<u32> {
    use std::os::unix::fs::PermissionsExt as _;
    let existing = existing.filter(|m| m.is_file()).map(|m| m.permissions().mode() & 0o7777);
    match (mode, existing) {
        (Mode::Data, existing) => existing,
        (Mode::Executable, Some(bits)) if bits & 0o100 != 0 => Some(bits),
        (Mode::Executable, _) => Some(0o755),
    }
}

/// Writes `bytes` to `path` whole, only if no file is there yet: a temporary, flushed, then
/// linked into place (a link fails where the name is taken), so that of two processes making
/// one new file at once (two experiments of two plans in one new directory: found by the
/// fourteenth probe) one makes it and the other is told it is there. Returns whether this call
/// made it. On a file system without hard links, the temporary is renamed into place if the
/// name is free when looked at.
pub fn create_atomic(path: &Path, bytes: &[u8]) -> Result<bool> {
    if fs::symlink_metadata(path).is_ok() {
        return Ok(false);
    }
    let Some(file) = stage(path, bytes, Mode::Data)? else { return Ok(false) };
    link_into_place(file)
}

/// Whether a hard link failed because the file system makes none (vfat, some network and FUSE
/// file systems answer EPERM or EOPNOTSUPP): a file made once, by a link, is then made another
/// way ([`create_atomic`], the lock claims).
pub(crate) fn lacks_hard_links(e: &std::io::Error) -> bool {
    matches!(e.kind(), std::io::ErrorKind::Unsupported | std::io::ErrorKind::PermissionDenied)
}

/// Links the staged `file` into its place if no file is there, and removes the temporary:
/// whether it made the file.
fn link_into_place(file: Staged) -> Result<bool> {
    let linked = match fs::hard_link(&file.tmp, &file.path) {
        Ok(()) => Ok(true),
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => Ok(false),
        Err(e) if lacks_hard_links(&e) && !file.path.exists() => {
            fs::rename(&file.tmp, &file.path).with_context(|| format!("cannot write {}", file.path.display()))?;
            Ok(true)
        }
        Err(e) => Err(e).with_context(|| format!("cannot write {}", file.path.display())),
    };
    file.discard();
    linked
}

/// A name beside `path` for its new contents: hidden, naming the file (cut short, so that the
/// name stays within the file system's 255 bytes beside a long one), this process and a count.
fn temporary_beside(path: &Path) -> Result<PathBuf> {
    static WRITTEN: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
    if path.file_name().is_none() {
        bail!("{}: not a file name", path.display());
    }
    let n = WRITTEN.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    Ok(hidden_beside(path, TEMPORARY, &n.to_string()))
}

/// The kinds of hidden file a process makes beside a file it writes: an atomic write's
/// temporary, and a lock taker's claim.
const TEMPORARY: &str = "tmp";
pub(crate) const CLAIM: &str = "claim";

/// A hidden file of `kind` beside `path`, named for this host and process and `unique` among
/// this process's own: `.NAME.KIND-HOST-PID-UNIQUE` (two hosts on a shared disk may run
/// processes of one number).
pub(crate) fn hidden_beside(path: &Path, kind: &str, unique: &str) -> PathBuf {
    let (name, host) = (name_start(path), host_in_names());
    hal::host::directory_of(path).join(format!(".{name}.{kind}-{host}-{}-{unique}", std::process::id()))
}

/// The process of host `host` that made the hidden file named `file` ([`hidden_beside`]), if it
/// is one.
fn hidden_owner(file: &str, host: &str) -> Option<u32> {
    if !file.starts_with('.') {
        return None;
    }
    [TEMPORARY, CLAIM].iter().find_map(|kind| {
        let mark = format!(".{kind}-{host}-");
        let rest = &file[file.rfind(&mark)? + mark.len()..];
        rest.split('-').next()?.parse().ok()
    })
}

/// The system's directory for temporary files, where scratch directories are made: `TMPDIR`
/// (set but empty is unset: `/tmp`), which must exist; one that does not (a typo) is not
/// created.
pub fn temp_root() -> Result<PathBuf> {
    let root = match std::env::var_os("TMPDIR") {
        Some(dir) if !dir.is_empty() => PathBuf::from(dir),
        _ => PathBuf::from("/tmp"),
    };
    if !root.is_dir() {
        bail!(
            "the directory for temporary files {} (TMPDIR) is not a directory: create it or set TMPDIR",
            hal::host::shown(&root)
        );
    }
    Ok(root)
}

/// A scratch directory of this process, `NAME-PID-N` under [`temp_root`], made afresh (a
/// directory already there, left by another process of that id or put there by another user,
/// is never used) and readable by this user alone; removed with everything in it when dropped,
/// or by [`end_by_signal`] when a signal ends the process first.
#[derive(Debug)]
pub struct Scratch {
    path: PathBuf,
}

impl Scratch {
    /// Makes a scratch directory `name`-PID-N.
    pub fn new(name: &str) -> Result<Scratch> {
        use std::os::unix::fs::DirBuilderExt as _;
        static MADE: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
        let root = temp_root()?;
        loop {
            let n = MADE.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            let path = root.join(format!("{name}-{}-{n}", std::process::id()));
            let mut live = live_temporaries();
            match fs::DirBuilder::new().mode(0o700).create(&path) {
                Ok(()) => {
                    live.push(path.clone());
                    return Ok(Scratch { path });
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && n < 1000 => continue,
                Err(e) => return Err(e).with_context(|| format!("cannot create {}", path.display())),
            }
        }
    }

    /// Where it is.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let mut live = live_temporaries();
        let _ = fs::remove_dir_all(&self.path);
        live.retain(|t| *t != self.path);
    }
}

/// The start of `path`'s file name, at most 160 bytes of it: room for a temporary file's
/// suffix within the 255 bytes a file system allows a name.
pub fn name_start(path: &Path) -> String {
    let name = path.file_name().map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    let mut end = name.len().min(160);
    while !name.is_char_boundary(end) {
        end -= 1;
    }
    name[..end].to_string()
}

/// Refuses an output whose extension says it holds something else than it will (`--svg
/// out.png`): `kind` says what it holds ("an HTML page"), `extensions` the names it may end in,
/// the first being the one to suggest. A name without an extension is left alone.
pub fn check_extension(path: &Path, kind: &str, extensions: &[&str]) -> Result<()> {
    if path.extension().is_some_and(|e| !extensions.iter().any(|x| e.eq_ignore_ascii_case(x))) {
        bail!("{}: this output is {kind}; name it .{}", path.display(), extensions[0]);
    }
    Ok(())
}

/// Refuses, before any work starts, outputs that cannot be written or would destroy a file the
/// command reads or writes: an output that is a directory or lies in a directory that does not
/// exist, and an output that is one of the `inputs` or another output (`-o mission.toml`, or
/// the same file for `--checkpoint` and `-o`). Each path comes with its role, which the error
/// names. An input that is no file (a built-in mission's name, `stop`) is left out.
pub fn check_outputs(inputs: &[(&str, &Path)], outputs: &[(&str, &Path)]) -> Result<()> {
    for &(what, path) in outputs {
        hal::host::not_a_dash(what, path).map_err(|e| anyhow!(e))?;
        if path.is_dir() {
            bail!("{what} {} is a directory, not a file to write", path.display());
        }
        let dir = hal::host::directory_of(path);
        if !dir.is_dir() {
            // Found by the twenty-fourth probe: `afile/x.toml` said `afile` did not exist.
            let why = if dir.exists() { "is not a directory" } else { "does not exist" };
            bail!("{what} {}: {} {why}", path.display(), dir.display());
        }
    }
    hal::host::distinct_files(outputs).map_err(|e| anyhow!(e))?;
    for &input in inputs.iter().filter(|(_, p)| p.is_file()) {
        for &output in outputs {
            hal::host::distinct_files(&[input, output]).map_err(|e| anyhow!(e))?;
        }
    }
    Ok(())
}

/// `name` made absolute if it names a file (a mission or model file), else as it is (a built-in
/// name): for a process that runs elsewhere or later (irace's target runner, a resumed design).
pub fn absolute_if_file(name: &str) -> Result<String> {
    if !Path::new(name).is_file() {
        return Ok(name.to_string());
    }
    let path = std::path::absolute(name).with_context(|| format!("locating {name}"))?;
    path.to_str().map(str::to_string).with_context(|| format!("{}: not UTF-8", path.display()))
}

/// Upper bounds on the files users hand us, so that a path to `/dev/zero` or a wrong file gives
/// an error instead of filling the memory.
pub mod limit {
    /// Controllers, missions, models, plans, robots files: a few kilobytes each.
    pub const CONFIG: u64 = 1 << 20;
    /// Lists and manifests naming many files, and the scores of results (a design's, the paper's
    /// designs'): at most a few megabytes each.
    pub const LIST: u64 = 64 << 20;
    /// Traces, tracking files and checkpoints: the largest a long run of 255 robots writes.
    pub const DATA: u64 = 4 << 30;
    /// A runtime binary to copy to the robots.
    pub const BINARY: u64 = 256 << 20;
}

/// Reads `path`, refusing files longer than `limit` bytes (see [`limit`]); `what` names the file
/// in errors ("mission file", "plan").
pub fn read_bounded(path: &Path, limit: u64, what: &str) -> Result<Vec<u8>> {
    hal::host::read_bounded(path, limit).with_context(|| format!("cannot read {what} {}", path.display()))
}

/// [`read_bounded`] for text files. A file whose first 4 KiB hold a NUL byte is refused before
/// the rest is read: no text file has one, and `/dev/zero` or a binary file of gigabytes would
/// otherwise be read up to the limit first.
pub fn read_text(path: &Path, limit: u64, what: &str) -> Result<String> {
    read_text_with(path, limit, what, |_| Ok(()))
}

/// [`read_text`], refusing the file from its first 4 KiB unless its first byte that is not white
/// space is `first` (a JSON Lines trace begins with `{`).
pub fn read_text_starting_with(path: &Path, first: u8, limit: u64, what: &str) -> Result<String> {
    read_text_with(path, limit, what, |head| match head.iter().find(|b| !b.is_ascii_whitespace()) {
        Some(&b) if b == first => Ok(()),
        None if head.is_empty() => bail!("{what} {} is empty", path.display()),
        _ => bail!("{} is not a {what}: it does not begin with `{}`", path.display(), first as char),
    })
}

/// [`read_text`] with `check` looking at the first 4 KiB first.
fn read_text_with(path: &Path, limit: u64, what: &str, check: impl FnOnce(&[u8]) -> Result<()>) -> Result<String> {
    let bytes = read_checked(path, limit, what, |head| {
        check(head)?;
        if head.contains(&0) {
            bail!("{what} {} is not a text file (it holds NUL bytes)", path.display());
        }
        Ok(())
    })?;
    String::from_utf8(bytes).map_err(|e| anyhow!("{what} {} is not UTF-8 text: {e}", path.display()))
}

/// Reads `path` as [`read_bounded`] does, in one pass (so that a pipe works too), letting
/// `check` refuse the file from its first 4 KiB before the rest is read.
pub fn read_checked(path: &Path, limit: u64, what: &str, check: impl FnOnce(&[u8]) -> Result<()>) -> Result<Vec<u8>> {
    use std::io::Read as _;
    let cannot = || format!("cannot read {what} {}", path.display());
    let mut reader = hal::host::open_input(path).with_context(cannot)?.take(limit.saturating_add(1));
    let mut bytes = Vec::new();
    (&mut reader).take(4096).read_to_end(&mut bytes).with_context(cannot)?;
    check(&bytes)?;
    reader.read_to_end(&mut bytes).with_context(cannot)?;
    if bytes.len() as u64 > limit {
        bail!("{}: longer than {limit} bytes, more than such a file can be", cannot());
    }
    Ok(bytes)
}

/// The form of `path`, from its extension, or an error listing the known ones.
pub fn form_of(path: &Path) -> Result<Form> {
    Form::from_path(&path.to_string_lossy()).ok_or_else(|| {
        anyhow!("{}: unknown controller file extension (expected .gfsm, .toml or .automode)", path.display())
    })
}

/// Reads a controller file of any form. Warnings of the AutoMoDe reader go to stderr.
pub fn read_controller(path: &Path, method: Option<Method>, strict: bool) -> Result<Controller> {
    // A missing file is missing, whatever its name ends with.
    let form =
        form_of(path).map_err(|e| if path.exists() { e } else { anyhow!("{}: no such file", path.display()) })?;
    let bytes = read_bounded(path, limit::CONFIG, "controller")?;
    let decoded = fsm_format::decode(form, &bytes, method, automode::Options { strict })
        .with_context(|| format!("{} is not a valid controller", path.display()))?;
    for w in &decoded.warnings {
        tracing::warn!("{}: {w}", path.display());
    }
    Ok(decoded.controller)
}

/// Warns on stderr about the states of `controller` that never run (no transition leads to them
/// from the initial state); `what` names the controller.
pub fn warn_unreachable(controller: &Controller, what: &str) {
    if let Some(message) = unreachable_warning(controller, what) {
        tracing::warn!("{message}");
    }
}

fn unreachable_warning(controller: &Controller, what: &str) -> Option<String> {
    let unreachable = controller.pfsm()?.unreachable_states();
    let list: Vec<String> = unreachable.iter().map(|s| format!("state {s}")).collect();
    match list.len() {
        0 => None,
        1 => Some(format!("{what}: {} is unreachable from state 0: it never runs", list[0])),
        _ => Some(format!("{what}: {} are unreachable from state 0: they never run", list.join(", "))),
    }
}

/// Reads an AutoMoDe string as a `method` controller (`what` names it in errors); its warnings
/// go to stderr.
pub fn controller_from_automode(method: Method, string: &str, strict: bool, what: &str) -> Result<Controller> {
    let parsed = automode::parse(method, string, automode::Options { strict }).with_context(|| what.to_string())?;
    for w in &parsed.warnings {
        tracing::warn!("{w}");
    }
    Ok(parsed.controller)
}

/// The form of the controller file to write at `path`, from its extension: `-` and standard
/// output (`/dev/stdout`) have none, and are refused with the command that prints a controller
/// (found by the twenty-second probe: `-` was sent to /dev/stdout, which then had "an unknown
/// extension").
pub fn output_form(path: &Path) -> Result<Form> {
    // A file of a known extension is written as it names, even where it is standard output too
    // (`convert a.gfsm b.toml > b.toml`).
    let form = form_of(path);
    if form.is_err() && (path.as_os_str() == "-" || is_standard_output(path)) {
        bail!(
            "{}: a controller file's form comes from its extension (.gfsm, .toml or .automode), and standard output \
             has none: to print a controller, use `gianduja controller export FILE --format automode` (or text)",
            hal::host::shown(path)
        );
    }
    form
}

/// [`read_controller`] for a command that takes no `--method`: an AutoMoDe file says its method
/// itself (found by the twenty-seventh probe: `evaluate` and `flash` said to give `--method`,
/// which they do not take).
pub fn read_controller_of_its_method(path: &Path) -> Result<Controller> {
    read_controller(path, None, false).map_err(|e| {
        let no_method = e.chain().any(|c| matches!(c.downcast_ref(), Some(fsm_format::DecodeError::NoMethod)));
        if no_method {
            anyhow!(
                "{}: an AutoMoDe string that does not say its method: start the file with a line `# method: NAME` \
                 (`# method: gianduja`, for one)",
                path.display()
            )
        } else {
            e
        }
    })
}

/// A regular file as it stands, to tell later whether it was replaced or written since: its
/// device, inode, size and modification time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Held {
    device: u64,
    inode: u64,
    len: u64,
    modified: (i64, i64),
}

/// What `path` holds: `None` where there is no file there, or an empty one.
pub fn held(path: &Path) -> Option<Held> {
    use std::os::unix::fs::MetadataExt as _;
    let m = fs::metadata(path).ok().filter(|m| m.is_file() && m.len() > 0)?;
    Some(Held { device: m.dev(), inode: m.ino(), len: m.len(), modified: (m.mtime(), m.mtime_nsec()) })
}

/// Writes `controller` to `path` in the form its extension names, atomically.
pub fn write_controller(path: &Path, controller: &Controller) -> Result<()> {
    write_atomic(path, &controller_bytes(path, controller)?)
}

/// [`write_controller`] only if no file is at `path` ([`create_atomic`]): whether it wrote it.
pub fn create_controller(path: &Path, controller: &Controller) -> Result<bool> {
    create_atomic(path, &controller_bytes(path, controller)?)
}

/// `controller` in the form `path`'s extension names.
fn controller_bytes(path: &Path, controller: &Controller) -> Result<Vec<u8>> {
    let form = output_form(path)?;
    let bytes = fsm_format::encode(form, controller).map_err(|e| anyhow!("{}: {e}", path.display()))?;
    if form == Form::AutoMoDe && controller.pfsm().is_none() {
        bail!("{}: networks have no AutoMoDe form; use .gfsm or .toml", path.display());
    }
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unreachable_states_are_named() {
        // State 2 has a transition to state 1, but nothing leads to state 2.
        let s =
            "--nstates 3 --s0 1 --n0 1 --n0x0 0 --c0x0 5 --p0x0 0.5 --s1 1 --s2 1 --n2 1 --n2x0 1 --c2x0 5 --p2x0 0.5";
        let c = controller_from_automode(Method::Chocolate, s, false, "test").unwrap();
        assert_eq!(
            unreachable_warning(&c, "x.gfsm").as_deref(),
            Some("x.gfsm: state 2 is unreachable from state 0: it never runs")
        );
        let all = controller_from_automode(Method::Chocolate, "--nstates 1 --s0 1", false, "test").unwrap();
        assert_eq!(unreachable_warning(&all, "y"), None);
        assert!(fsm_format::describe::describe(&c).contains("state 2 (unreachable: no transition leads here"));
    }

    #[test]
    fn a_new_file_is_made_once_of_two_tries() {
        let dir = std::env::temp_dir().join(format!("gianduja-create-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let plan = dir.join("plan.toml");
        assert!(create_atomic(&plan, b"seed = 7\n").unwrap());
        assert!(!create_atomic(&plan, b"seed = 8\n").unwrap(), "the second try is told the file is there");
        assert_eq!(std::fs::read(&plan).unwrap(), b"seed = 7\n");
        // Two at once: the other made the file between this one's look and its link.
        let other = dir.join("other.toml");
        let staged = stage(&other, b"seed = 9\n", Mode::Data).unwrap().unwrap();
        std::fs::write(&other, b"seed = 10\n").unwrap();
        assert!(!link_into_place(staged).unwrap(), "the link finds the name taken");
        assert_eq!(std::fs::read(&other).unwrap(), b"seed = 10\n");
        std::fs::remove_file(&other).unwrap();
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1, "no temporary left");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_hidden_file_names_the_process_that_made_it() {
        let host = host_in_names();
        for kind in [TEMPORARY, CLAIM] {
            let made = hidden_beside(Path::new("/x/stop-1.gfsm"), kind, "7-123");
            let name = made.file_name().unwrap().to_str().unwrap();
            assert!(name.starts_with(".stop-1.gfsm."), "{name}");
            assert_eq!(hidden_owner(name, &host), Some(std::process::id()), "{name}");
            assert_eq!(hidden_owner(name, "otherhost"), None, "another host's is not looked for");
        }
        assert_eq!(hidden_owner("stop.gfsm.tmp-h-12-0", "h"), None, "not hidden");
        assert_eq!(hidden_owner(".stop.gfsm.tmp-h-x-0", "h"), None, "no process id");
    }

    #[test]
    fn a_failed_write_into_a_new_directory_leaves_no_directory() {
        let dir = std::env::temp_dir().join(format!("gianduja-into-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let new = dir.join("slurm").join("scripts");
        // The second file cannot be written (its place is a directory): neither is, and the two
        // directories made for them are gone again.
        let script = Mode::Executable;
        let refused =
            write_all_atomic_making(&new, &[(&new.join("a.sh"), b"echo a\n", script), (&dir, b"x", Mode::Data)]);
        assert!(refused.is_err());
        assert!(!dir.join("slurm").exists(), "the directories made for the files are removed");
        write_all_atomic_making(&new, &[(&new.join("a.sh"), b"echo a\n", script)]).unwrap();
        use std::os::unix::fs::PermissionsExt as _;
        assert_eq!(std::fs::metadata(new.join("a.sh")).unwrap().permissions().mode() & 0o777, 0o755);
        // A directory that was there stays, though the write fails.
        assert!(write_all_atomic_making(&new, &[(&dir, b"x", Mode::Data)]).is_err());
        assert!(new.join("a.sh").exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn outputs_may_not_overwrite_inputs_or_each_other() {
        let dir = std::env::temp_dir().join(format!("gianduja-outputs-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mission = dir.join("m.toml");
        std::fs::write(&mission, "x").unwrap();
        let out = dir.join("c.gfsm");
        let e = check_outputs(&[("the mission", &mission)], &[("-o", &mission)]).unwrap_err().to_string();
        assert!(e.contains("the mission and -o are the same file"), "{e}");
        let e = check_outputs(&[], &[("-o", &out), ("--checkpoint", &out)]).unwrap_err().to_string();
        assert!(e.contains("-o and --checkpoint are the same file"), "{e}");
        let e = check_outputs(&[], &[("--trace", Path::new("-"))]).unwrap_err().to_string();
        assert!(e.contains("--trace -") && e.contains("/dev/stdout"), "{e}");
        let e = check_outputs(&[], &[("-o", &dir)]).unwrap_err().to_string();
        assert!(e.contains("is a directory"), "{e}");
        let e = check_outputs(&[], &[("--log", &dir.join("no/such/run.log"))]).unwrap_err().to_string();
        assert!(e.ends_with("no/such does not exist"), "{e}");
        let e = check_outputs(&[], &[("-o", &mission.join("c.gfsm"))]).unwrap_err().to_string();
        assert!(e.ends_with(&format!("{} is not a directory", mission.display())), "{e}");
        // Two inputs may be one file; distinct outputs beside the inputs are fine.
        assert!(check_outputs(&[("a", &mission), ("b", &mission)], &[("-o", &out), ("--log", &dir.join("l"))]).is_ok());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_temporaries_a_signal_would_remove_are_exactly_those_still_beside_their_files() {
        let dir = std::env::temp_dir().join(format!("gianduja-files-live-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let known = |dir: &Path| live_temporaries().iter().filter(|t| t.starts_with(dir)).count();
        let staged = stage(&dir.join("a.csv"), b"a", Mode::Data).unwrap().expect("a regular file");
        assert!(staged.tmp.exists());
        assert_eq!(live_temporaries().iter().filter(|t| **t == staged.tmp).count(), 1);
        staged.discard();
        assert_eq!(known(&dir), 0, "a discarded temporary is forgotten");
        write_all_atomic(&[(&dir.join("b.csv"), b"b"), (&dir.join("c.csv"), b"c")]).unwrap();
        assert_eq!(known(&dir), 0, "a renamed one too");
        assert!(write_all_atomic(&[(&dir.join("d.csv"), b"d"), (&dir.join("missing/e.csv"), b"e")]).is_err());
        assert_eq!(known(&dir), 0, "and those of a write that failed");
        assert_eq!(fs::read_dir(&dir).unwrap().count(), 2);
        // A scratch directory is known until it is dropped, and goes with it.
        let scratch = Scratch::new("gianduja-files-live-scratch").unwrap();
        fs::create_dir_all(scratch.path().join("run")).unwrap();
        let path = scratch.path().to_path_buf();
        assert!(live_temporaries().contains(&path));
        drop(scratch);
        assert!(!path.exists() && !live_temporaries().contains(&path));
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn files_made_one_at_a_time_are_written_all_or_none() {
        let dir = std::env::temp_dir().join(format!("gianduja-files-made-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let paths = [dir.join("frame-1.png"), dir.join("frame-2.png")];
        write_all_atomic_made(&paths, |k| Ok(format!("old {k}").into_bytes())).unwrap();
        let failed = write_all_atomic_made(&paths, |k| if k == 0 { Ok(b"new".to_vec()) } else { bail!("cannot draw") });
        assert!(failed.is_err());
        assert_eq!(fs::read(&paths[0]).unwrap(), b"old 0", "the first replaced before the second was made");
        assert_eq!(fs::read_dir(&dir).unwrap().count(), 2, "a temporary left");
        write_all_atomic_made(&paths, |k| Ok(format!("new {k}").into_bytes())).unwrap();
        assert_eq!(fs::read(&paths[1]).unwrap(), b"new 1");
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_replaced_file_keeps_its_mode() {
        use std::os::unix::fs::PermissionsExt as _;
        let dir = std::env::temp_dir().join(format!("gianduja-files-mode-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let mode = |p: &Path| fs::metadata(p).unwrap().permissions().mode() & 0o7777;
        let private = dir.join("private.toml");
        write_atomic(&private, b"one").unwrap();
        fs::set_permissions(&private, fs::Permissions::from_mode(0o600)).unwrap();
        write_atomic(&private, b"two").unwrap();
        assert_eq!((fs::read(&private).unwrap(), mode(&private)), (b"two".to_vec(), 0o600));
        // A script stays runnable, in its owner's mode; a new one is 0755.
        let script = dir.join("run.sh");
        write_all_atomic_as(&[(&script, b"#!/bin/sh\n", Mode::Executable)]).unwrap();
        assert_eq!(mode(&script), 0o755);
        fs::set_permissions(&script, fs::Permissions::from_mode(0o700)).unwrap();
        write_all_atomic_as(&[(&script, b"#!/bin/sh\ntrue\n", Mode::Executable)]).unwrap();
        assert_eq!(mode(&script), 0o700);
        fs::set_permissions(&script, fs::Permissions::from_mode(0o644)).unwrap();
        write_all_atomic_as(&[(&script, b"#!/bin/sh\n", Mode::Executable)]).unwrap();
        assert_eq!(mode(&script), 0o755);
        fs::remove_dir_all(&dir).unwrap();
    }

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
        // Several files: where one cannot be written, none is replaced (found by the ninth probe:
        // a report on a full disk replaced its table and a figure, then stopped).
        let other = dir.join("d.csv");
        write_atomic(&other, b"old").unwrap();
        let failed = write_all_atomic(&[(&path, b"three"), (&other, b"new"), (&dir.join("missing/e"), b"x")]);
        assert!(failed.is_err());
        assert_eq!((fs::read(&path).unwrap(), fs::read(&other).unwrap()), (b"two".to_vec(), b"old".to_vec()));
        assert_eq!(fs::read_dir(&dir).unwrap().count(), 2, "no temporary file left");
        write_all_atomic(&[(&path, b"three"), (&other, b"new")]).unwrap();
        assert_eq!((fs::read(&path).unwrap(), fs::read(&other).unwrap()), (b"three".to_vec(), b"new".to_vec()));
        // Symbolic links stay links, their files replaced: a relative one, one to a link, and one
        // that leads nowhere yet (found by the tenth probe: the link itself was replaced).
        fs::create_dir_all(dir.join("sub")).unwrap();
        std::os::unix::fs::symlink("sub/target.csv", dir.join("relative.csv")).unwrap();
        std::os::unix::fs::symlink("relative.csv", dir.join("chain.csv")).unwrap();
        for (link, text) in [("relative.csv", &b"first"[..]), ("chain.csv", b"second")] {
            write_atomic(&dir.join(link), text).unwrap();
            assert!(fs::symlink_metadata(dir.join(link)).unwrap().file_type().is_symlink());
            assert_eq!(fs::read(dir.join("sub/target.csv")).unwrap(), text);
        }
        fs::remove_file(dir.join("sub/target.csv")).unwrap();
        write_atomic(&dir.join("chain.csv"), b"made").unwrap();
        assert_eq!(fs::read(dir.join("sub/target.csv")).unwrap(), b"made");
        assert_eq!(fs::read_dir(dir.join("sub")).unwrap().count(), 1, "no temporary file left");
        // A loop of links is an error, and stays a loop.
        std::os::unix::fs::symlink("loop-b", dir.join("loop-a")).unwrap();
        std::os::unix::fs::symlink("loop-a", dir.join("loop-b")).unwrap();
        let e = format!("{:#}", write_atomic(&dir.join("loop-a"), b"x").unwrap_err());
        assert!(e.contains("a loop of symbolic links"), "{e}");
        assert!(fs::symlink_metadata(dir.join("loop-a")).unwrap().file_type().is_symlink());
        for name in ["relative.csv", "chain.csv", "loop-a", "loop-b"] {
            let _ = fs::remove_file(dir.join(name));
        }
        fs::remove_dir_all(dir.join("sub")).unwrap();
        // A name of 250 bytes, legal, has room for its temporary neighbour.
        let long = dir.join("é".repeat(125));
        write_atomic(&long, b"long").unwrap();
        assert_eq!(fs::read(&long).unwrap(), b"long");
        fs::remove_dir_all(&dir).unwrap();
    }
}
