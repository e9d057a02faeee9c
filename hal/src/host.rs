//! The machine a process runs on, and what it shows a user: its hostname, the robot id the
//! hostname gives (`epuckNN`), the wall clock in Unix milliseconds, by which a swarm agrees on a
//! start time; bounded reads of the files users hand us, and which names two of them share;
//! text made safe for a terminal (`printable`, `unprintable`, `shortened`).

use std::io::Read;
use std::path::Path;
use std::time::{SystemTime, UNIX_EPOCH};

/// Reads at most `limit` bytes of `path`; a longer file (or `/dev/zero`) is an `InvalidData`
/// error saying so, not an allocation without bound.
pub fn read_bounded(path: &Path, limit: u64) -> std::io::Result<Vec<u8>> {
    read_bounded_from(open_input(path)?, limit)
}

/// Opens the file `path` to read it whole. A named FIFO is refused (`InvalidInput`): opening
/// one waits for a writer, and none of the files a user hands us is one (a pipe from the shell,
/// `<(...)`, is no named FIFO and is read).
pub fn open_input(path: &Path) -> std::io::Result<std::fs::File> {
    if named_fifo(path) {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "it is a named FIFO, which would be waited on for a writer: give a file",
        ));
    }
    std::fs::File::open(path)
}

/// Standard error for diagnostics, whose write errors (a full disk, a closed descriptor) are
/// dropped: a process must neither fail nor panic because what it says about itself cannot be
/// written. Give it to a `tracing` subscriber as its writer.
pub fn diagnostics() -> Diagnostics {
    Diagnostics(std::io::stderr())
}

/// See [`diagnostics`].
#[derive(Debug)]
pub struct Diagnostics(std::io::Stderr);

impl std::io::Write for Diagnostics {
    fn write(&mut self, bytes: &[u8]) -> std::io::Result<usize> {
        let _ = self.0.write_all(bytes);
        Ok(bytes.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        let _ = self.0.flush();
        Ok(())
    }
}

/// Writes `text` to standard error as `eprint!` does, but drops a write error instead of
/// panicking (see [`diagnostics`]).
pub fn say_on_stderr(text: std::fmt::Arguments<'_>) {
    use std::io::Write as _;
    let _ = diagnostics().write_fmt(text);
}

/// [`read_bounded`] from any reader (standard input, a pipe).
pub fn read_bounded_from(reader: impl Read, limit: u64) -> std::io::Result<Vec<u8>> {
    let mut bytes = Vec::new();
    reader.take(limit.saturating_add(1)).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("longer than {limit} bytes, more than such a file can be"),
        ));
    }
    Ok(bytes)
}

/// Refuses two of `files` (each with the name of its role: "the controller", "--status") that
/// are the same file, so that writing one does not destroy the other (a status file written
/// over the controller it runs). Files that do not exist yet are compared by their directory
/// and name; symbolic links and `./` detours are followed, and two names of one file (a hard
/// link) are the same file.
pub fn distinct_files(files: &[(&str, &Path)]) -> Result<(), String> {
    let resolved: Vec<Option<std::path::PathBuf>> = files.iter().map(|(_, p)| resolve(p)).collect();
    let inodes: Vec<Option<(u64, u64)>> = files.iter().map(|(_, p)| file_id(p)).collect();
    for i in 0..files.len() {
        for j in i + 1..files.len() {
            let same_name = resolved[i].is_some() && resolved[i] == resolved[j];
            let same_inode = inodes[i].is_some() && inodes[i] == inodes[j];
            if same_name || same_inode {
                return Err(format!(
                    "{} and {} are the same file, {}: writing one would destroy the other",
                    files[i].0,
                    files[j].0,
                    shown(files[j].1)
                ));
            }
        }
    }
    Ok(())
}

/// One of this process's standard streams.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stream {
    /// Standard output.
    Out,
    /// Standard error.
    Err,
}

/// Which of this process's standard streams `path` leads to, if one (`/dev/stdout`, a link to
/// it, or the very file the shell sent the output to): the same file, by device and inode.
pub fn standard_stream(path: &Path) -> Option<Stream> {
    use std::os::fd::AsFd;
    let target = file_id(path)?;
    let of = |fd: std::os::fd::BorrowedFd<'_>| {
        fd.try_clone_to_owned().ok().and_then(|fd| open_file_id(&std::fs::File::from(fd)))
    };
    if of(std::io::stdout().as_fd()) == Some(target) {
        Some(Stream::Out)
    } else if of(std::io::stderr().as_fd()) == Some(target) {
        Some(Stream::Err)
    } else {
        None
    }
}

/// The device and inode of an existing file: the same for every name of it.
pub fn file_id(path: &Path) -> Option<(u64, u64)> {
    std::fs::metadata(path).ok().map(|m| id_of(&m))
}

/// The device and inode of the open file `file`.
pub fn open_file_id(file: &std::fs::File) -> Option<(u64, u64)> {
    file.metadata().ok().map(|m| id_of(&m))
}

fn id_of(m: &std::fs::Metadata) -> (u64, u64) {
    use std::os::unix::fs::MetadataExt;
    (m.dev(), m.ino())
}

/// `path` made absolute with its links followed, or, if it does not exist yet, where it would be
/// made (a dangling link's last target, in its directory's absolute path).
fn resolve(path: &Path) -> Option<std::path::PathBuf> {
    if let Ok(p) = path.canonicalize() {
        return Some(p);
    }
    let path = through_links(path).ok()?;
    Some(directory_of(&path).canonicalize().ok()?.join(path.file_name()?))
}

/// Refuses an output file named `-`, which these programs would make as a file of that name:
/// `-` stands for standard output only where a command says so. `what` names the output's role
/// (`-o`, `--status`).
pub fn not_a_dash(what: &str, path: &Path) -> Result<(), String> {
    if path.as_os_str() == "-" {
        return Err(format!("{what} -: `-` is no file name here; give a file (standard output is /dev/stdout)"));
    }
    Ok(())
}

/// The directory a file `path` is in: its parent, or `.` for a bare file name.
pub fn directory_of(path: &Path) -> &Path {
    path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."))
}

/// The robot id in a hostname of the form `epuckNN` (AutoMoDe takes the characters after the
/// fifth): `epuck07` → 7. `None` for other hostnames or numbers above 255.
pub fn id_from_hostname(hostname: &str) -> Option<u8> {
    epuck_number(hostname)?.parse().ok()
}

/// The number of an `epuckNN` name as written, whatever its size (`epuck300` gives `300`).
pub fn epuck_number(hostname: &str) -> Option<&str> {
    hostname.trim().strip_prefix("epuck").filter(|d| !d.is_empty() && d.bytes().all(|b| b.is_ascii_digit()))
}

/// This machine's hostname.
pub fn hostname() -> Option<String> {
    ["/proc/sys/kernel/hostname", "/etc/hostname"]
        .iter()
        .find_map(|p| std::fs::read_to_string(p).ok())
        .map(|h| h.trim().to_string())
        .filter(|h| !h.is_empty())
}

/// Milliseconds since the Unix epoch, now.
pub fn unix_ms() -> u64 {
    SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |d| d.as_millis() as u64)
}

/// The file a write of `path` should replace: `path` itself, or the file a symbolic link there
/// leads to, through any chain of links (where it would be made, if the last leads nowhere
/// yet), so that a link stays a link. A loop of links is an error.
pub fn through_links(path: &Path) -> std::io::Result<std::path::PathBuf> {
    let is_link = |p: &Path| std::fs::symlink_metadata(p).is_ok_and(|m| m.file_type().is_symlink());
    if !is_link(path) {
        return Ok(path.to_path_buf());
    }
    if let Ok(target) = std::fs::canonicalize(path) {
        return Ok(target);
    }
    // Dangling: the last link's target, from its own directory.
    let mut at = path.to_path_buf();
    for _ in 0..40 {
        if !is_link(&at) {
            return Ok(at);
        }
        at = directory_of(&at).join(std::fs::read_link(&at)?);
    }
    Err(std::io::Error::other(format!("{}: a loop of symbolic links", path.display())))
}

/// Whether `c` would act on a terminal instead of being read: a control character, or an
/// override of the direction of bidirectional text (which shows text in another order than it
/// is).
pub fn acts_on_terminal(c: char) -> bool {
    c.is_control()
        || matches!(c, '\u{061c}' | '\u{200e}' | '\u{200f}' | '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}')
}

/// The first character of `text` that [acts on a terminal](acts_on_terminal), line breaks and
/// tabs left out where `lines`: names and descriptions (of missions, models, plans) reach
/// terminals, logs and reports, and are refused with one.
pub fn unprintable(text: &str, lines: bool) -> Option<char> {
    text.chars().find(|&c| acts_on_terminal(c) && !(lines && (c == '\n' || c == '\t')))
}

/// Whether this process's command line asks for JSON diagnostics, as read before it is parsed:
/// a usage error, found while the options are read, is then said as one
/// JSON object like any other error (found by the eighteenth probe: it was plain text).
pub fn asks_for_json_logs() -> bool {
    // As the OS gave them: an argument that is not UTF-8 is still an argument (and the usage
    // error it may cause is said, not a panic).
    let args: Vec<std::ffi::OsString> = std::env::args_os().skip(1).collect();
    args.iter().any(|a| a == "--log-format=json") || args.windows(2).any(|w| w[0] == "--log-format" && w[1] == "json")
}

/// `n` things: "1 robot", "3 robots" (`noun` is the singular; its plural adds an s).
pub fn counted(n: usize, noun: &str) -> String {
    if n == 1 { format!("1 {noun}") } else { format!("{n} {noun}s") }
}

/// `text` with what [acts on a terminal](acts_on_terminal) (line breaks, escapes, direction
/// overrides) shown as `\n`, `\u{1b}`, `\u{202e}`, for a terminal or a log line: a file name or
/// a peer's message cannot forge lines, colours or the order of what is read.
pub fn printable(text: &str) -> String {
    escaped_but(text, |_| false)
}

/// The path `path` as it may be shown: [`printable`] of its display form.
pub fn shown(path: &Path) -> String {
    printable(&path.display().to_string())
}

/// `text` cut to its first `chars` characters, marked as cut, if it is longer: what a robot or
/// another program says, shown on one line of a table or an error.
pub fn shortened(text: &str, chars: usize) -> String {
    match text.char_indices().nth(chars) {
        Some((cut, _)) => format!("{} … (cut)", &text[..cut]),
        None => text.to_string(),
    }
}

/// `text` with each of its lines [`shortened`] to `chars` characters: an error that quotes a
/// line of its input (a TOML parser's, under a 600,000-character line) stays readable.
pub fn lines_shortened(text: &str, chars: usize) -> String {
    text.split('\n').map(|line| shortened(line, chars)).collect::<Vec<_>>().join("\n")
}

/// The longest line of an error message this project prints: longer ones quote an input.
pub const ERROR_LINE_CHARS: usize = 1000;

/// An error message as the binaries print it: each line [`shortened`] to [`ERROR_LINE_CHARS`],
/// and the parsers' words for a number said plainly: an integer beyond 64 bits ("invalid type:
/// integer `N` as i128, expected any valid TOML value", "u64 value was too large", "integer
/// number overflowed"), a Rust type ("expected u8").
pub fn error_lines(text: &str) -> String {
    let plain = text.split('\n').map(plain_parser_words).collect::<Vec<_>>().join("\n");
    lines_shortened(&plain, ERROR_LINE_CHARS)
}

/// `line` with the TOML parser's words for an integer it cannot hold replaced (see
/// [`error_lines`]), and the Rust type a value was expected as said as the values it takes
/// ("expected u8": "expected a whole number from 0 to 255"; found by the twentieth probe).
fn plain_parser_words(line: &str) -> String {
    let line = plain_type_names(line);
    let line = line.as_str();
    let range = format!("TOML integers have 64 bits, from {} to {}", i64::MIN, i64::MAX);
    for said in ["u64 value was too large", "integer number overflowed"] {
        if let Some(before) = line.strip_suffix(said) {
            return format!("{before}an integer out of range: {range}");
        }
    }
    const SAID: &str = "invalid type: integer `";
    let Some(start) = line.find(SAID) else { return line.to_string() };
    let rest = &line[start + SAID.len()..];
    let Some(end) = rest.find("` as i128, expected ").or_else(|| rest.find("` as u128, expected ")) else {
        return line.to_string();
    };
    format!("{}integer `{}` is out of range: {range}", &line[..start], &rest[..end])
}

/// `line` with "expected T", for T a Rust number type at the end of a clause, said in words.
fn plain_type_names(line: &str) -> String {
    let words = |t: &str| -> Option<String> {
        Some(match t {
            "u8" => format!("a whole number from 0 to {}", u8::MAX),
            "u16" => format!("a whole number from 0 to {}", u16::MAX),
            "u32" => format!("a whole number from 0 to {}", u32::MAX),
            "u64" => format!("a whole number from 0 to {}", u64::MAX),
            // A count (robots, steps): its own check gives the range that makes sense.
            "usize" => "a whole number from 0".to_string(),
            "i8" | "i16" | "i32" | "i64" | "isize" => "a whole number".to_string(),
            "f32" | "f64" => "a number".to_string(),
            _ => return None,
        })
    };
    let mut out = String::with_capacity(line.len());
    let mut rest = line;
    while let Some(at) = rest.find("expected ") {
        let (before, after) = rest.split_at(at + "expected ".len());
        out.push_str(before);
        let end = after.find(|c: char| !c.is_ascii_alphanumeric()).unwrap_or(after.len());
        match words(&after[..end]) {
            Some(plain) => out.push_str(&plain),
            None => out.push_str(&after[..end]),
        }
        rest = &after[end..];
    }
    out.push_str(rest);
    out
}

/// [`printable`], but line breaks and tabs kept: a message of several lines (a parser's, with
/// its caret under the mistake) that may hold a name from the input.
pub fn printable_lines(text: &str) -> String {
    escaped_but(text, |c| c == '\n' || c == '\t')
}

fn escaped_but(text: &str, kept: impl Fn(char) -> bool) -> String {
    text.chars()
        .map(|c| if acts_on_terminal(c) && !kept(c) { c.escape_default().to_string() } else { c.to_string() })
        .collect()
}

/// The first `bytes` bytes of the file `path` (all of it if it is shorter).
pub fn head(path: &Path, bytes: u64) -> std::io::Result<Vec<u8>> {
    let mut head = Vec::new();
    std::fs::File::open(path)?.take(bytes).read_to_end(&mut head)?;
    Ok(head)
}

/// Refuses to replace the regular file at `path`, given as `what`, unless it is empty or its
/// first 4 KiB show it to be `kind` (`ours`): an output named after an input by mistake (a
/// controller, a plan, a mission) would otherwise be lost without a word. Anything else at
/// `path` (nothing, a device, a FIFO) is for the writer to decide.
pub fn refuse_anothers(what: &str, path: &Path, kind: &str, ours: impl Fn(&[u8]) -> bool) -> Result<(), String> {
    let Ok(meta) = std::fs::metadata(path) else { return Ok(()) };
    if !meta.is_file() || meta.len() == 0 {
        return Ok(());
    }
    let head = head(path, 4096).map_err(|e| format!("{what} {}: {e}", shown(path)))?;
    if ours(&head) {
        return Ok(());
    }
    let start = printable(&String::from_utf8_lossy(&head[..head.len().min(16)]));
    Err(format!(
        "{what} {} holds something that is not {kind} (it begins with \"{start}\"): it would be written over; \
         give another file, or remove it first",
        shown(path)
    ))
}

/// [`refuse_anothers`] of files of a kind whose first 4 KiB hold `mark`.
pub fn refuse_unmarked(what: &str, path: &Path, kind: &str, mark: &[u8]) -> Result<(), String> {
    refuse_anothers(what, path, kind, |head| head.windows(mark.len()).any(|w| w == mark))
}

/// Whether `path` is a named FIFO (one of the file system: opening it for writing waits for a
/// reader, deaf to signals), not a pipe this process was given (`/dev/stdout` into `tee`).
pub fn named_fifo(path: &Path) -> bool {
    use std::os::unix::fs::FileTypeExt as _;
    std::fs::metadata(path).is_ok_and(|m| m.file_type().is_fifo()) && std::fs::canonicalize(path).is_ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_lines_of_a_message_are_cut() {
        let long = format!("foo = {}", "[".repeat(5000));
        let shown = lines_shortened(&format!("TOML parse error at line 9\n{long}\n  |     ^"), 100);
        let lines: Vec<&str> = shown.lines().collect();
        assert_eq!(lines[0], "TOML parse error at line 9");
        assert!(lines[1].starts_with("foo = [[[") && lines[1].ends_with("… (cut)") && lines[1].chars().count() < 110);
        assert_eq!(lines[2], "  |     ^");
        assert_eq!(shortened("é".repeat(3).as_str(), 2), "éé … (cut)");
    }

    #[test]
    fn an_integer_beyond_64_bits_is_said_to_be_out_of_range() {
        let range = "TOML integers have 64 bits, from -9223372036854775808 to 9223372036854775807";
        let parser = "m.toml: TOML parse error at line 31, column 15\n   |\n31 | max_packets = 99999999999999999999\n   |               ^^^^\ninvalid type: integer `99999999999999999999` as i128, expected any valid TOML value";
        let said = error_lines(parser);
        assert!(said.starts_with("m.toml: TOML parse error at line 31, column 15\n"), "{said}");
        assert!(said.ends_with(&format!("\ninteger `99999999999999999999` is out of range: {range}")), "{said}");
        // A typed field, a negative number, beyond i128, from 2^63 to 2^64 - 1, beyond u128.
        for (parser, number) in [
            ("invalid type: integer `99999999999999999999` as i128, expected usize", "`99999999999999999999` "),
            ("invalid type: integer `-99999999999999999999` as i128, expected u32", "`-99999999999999999999` "),
            ("invalid type: integer `340282366920938463463374607431768211455` as u128, expected u32", "`3402"),
            ("u64 value was too large", "an integer "),
            ("integer number overflowed", "an integer "),
        ] {
            let said = error_lines(parser);
            assert!(said.contains(number) && said.ends_with(range) && !said.contains("128"), "{parser}: {said}");
        }
        let typed = "invalid value: integer `-3`, expected u32\nin `rab.max_packets`";
        assert_eq!(
            error_lines(typed),
            "invalid value: integer `-3`, expected a whole number from 0 to 4294967295\nin `rab.max_packets`"
        );
        let float = "invalid type: string \"120\", expected f64; and expected u8s, expected up to u8";
        assert_eq!(
            error_lines(float),
            "invalid type: string \"120\", expected a number; and expected u8s, expected up to u8"
        );
    }

    #[test]
    fn reads_are_bounded() {
        let dir = std::env::temp_dir().join(format!("hal-host-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("f");
        std::fs::write(&path, b"12345").unwrap();
        assert_eq!(read_bounded(&path, 5).unwrap(), b"12345");
        let e = read_bounded(&path, 4).unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::InvalidData);
        assert!(e.to_string().contains("longer than 4 bytes"), "{e}");
        if Path::new("/dev/zero").exists() {
            assert!(read_bounded(Path::new("/dev/zero"), 1 << 16).is_err());
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_same_file_under_two_names_is_refused() {
        let dir = std::env::temp_dir().join(format!("hal-host-same-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("sub")).unwrap();
        let controller = dir.join("c.gfsm");
        std::fs::write(&controller, b"x").unwrap();
        let detour = dir.join("sub").join("..").join("c.gfsm");
        let e = distinct_files(&[("the controller", &controller), ("--status", &detour)]).unwrap_err();
        assert!(e.starts_with("the controller and --status are the same file"), "{e}");
        // Not there yet: compared by directory and name.
        let log = dir.join("run.log");
        assert!(distinct_files(&[("--steps", &log), ("--status", &dir.join("sub/../run.log"))]).is_err());
        assert!(distinct_files(&[("the controller", &controller), ("--status", &log)]).is_ok());
        #[cfg(unix)]
        {
            let link = dir.join("link.gfsm");
            std::os::unix::fs::symlink(&controller, &link).unwrap();
            assert!(distinct_files(&[("a", &controller), ("b", &link)]).is_err(), "a link is the file it names");
            let hard = dir.join("hard.jsonl");
            std::fs::hard_link(&controller, &hard).unwrap();
            let e = distinct_files(&[("the controller", &controller), ("--steps", &hard)]).unwrap_err();
            assert!(e.contains("the controller and --steps are the same file"), "{e}");
        }
        // A directory that does not exist resolves to nothing, and nothing is compared.
        assert!(distinct_files(&[("a", Path::new("/no/such/x")), ("b", Path::new("/no/such/x"))]).is_ok());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn what_acts_on_a_terminal_is_shown_not_sent() {
        assert_eq!(printable("a\nb\u{1b}[31m"), "a\\nb\\u{1b}[31m");
        // A right-to-left override would show `gfsm.exe` for `exe.mfsg`.
        assert_eq!(printable("x\u{202e}exe.mfsg"), "x\\u{202e}exe.mfsg");
        assert_eq!(printable("élan, 名前"), "élan, 名前");
        assert_eq!(printable_lines("line 1\n\tx\u{1b}\u{061c}"), "line 1\n\tx\\u{1b}\\u{61c}");
    }

    #[test]
    fn ids_come_from_epuck_hostnames() {
        assert_eq!(id_from_hostname("epuck07"), Some(7));
        assert_eq!(id_from_hostname("epuck20\n"), Some(20));
        assert_eq!(id_from_hostname("epuck"), None);
        assert_eq!(id_from_hostname("epuck7b"), None);
        assert_eq!(id_from_hostname("epuck300"), None);
        assert_eq!(id_from_hostname("laptop"), None);
    }
}
