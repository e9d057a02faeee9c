//! Text that reaches a terminal or a shell (made printable, or quoted as one shell word), or
//! Markdown (escaped); and the fields of a CSV line, read and written as spreadsheets do.

use std::borrow::Cow;

pub use hal::host::counted;

/// A CSV field that holds a count or an id (`what`, named in the error): a whole number from 0,
/// or why it is not one: negative, too large, or no whole number at all (found by the
/// eighteenth probe: `-1` and `99999999999999999999` were both "not an integer").
pub fn whole_number_field(field: &str, what: &str) -> Result<usize, String> {
    use std::num::IntErrorKind;
    let shown = field.escape_debug();
    field.parse::<usize>().map_err(|e| match e.kind() {
        IntErrorKind::PosOverflow => format!("{what} `{shown}` is too large to be one"),
        _ if field.strip_prefix('-').is_some_and(|d| !d.is_empty() && d.bytes().all(|b| b.is_ascii_digit())) => {
            format!("{what} `{shown}` is negative")
        }
        _ => format!("{what} `{shown}` is not a whole number"),
    })
}

/// Single-quotes `s` for a POSIX shell.
pub fn quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', r"'\''"))
}

/// `s` as one word of a command line a user copies: as it is when it holds only characters no
/// shell acts on, else [`quote`]d.
pub fn shell_word(s: &str) -> String {
    let plain = !s.is_empty() && s.chars().all(|c| c.is_ascii_alphanumeric() || "-_./=:@,+%".contains(c));
    if plain { s.to_string() } else { quote(s) }
}

/// A path as one word of a command to paste: [`shell_word`], and `./` before a relative path
/// that begins with a dash, which a program would take for an option (found by the
/// twenty-sixth probe: `continue with: gianduja design --resume -x.gfsm.checkpoint`).
pub fn path_word(path: &std::path::Path) -> String {
    let text = path.to_string_lossy();
    if text.starts_with('-') { shell_word(&format!("./{text}")) } else { shell_word(&text) }
}

/// `text` with every control character but newlines and tabs, and every bidirectional-text
/// override, shown escaped (`\u{1b}`, `\u{202e}`), so that a robot's (or a program's, or an
/// input file's) text cannot move the cursor, recolour the user's terminal, or show itself in
/// another order than it is: [`hal::host::printable_lines`].
pub fn printable(text: &str) -> String {
    hal::host::printable_lines(text)
}

/// [`printable`] for a value shown on one line of a table: newlines and tabs are escaped too
/// (`\n`, `\t`), so that a status file's message cannot add rows of its own.
pub fn printable_line(text: &str) -> String {
    // The line ends that ssh and shells leave at the end are not part of the message.
    hal::host::printable(text.trim_end_matches(['\r', '\n']))
}

/// The longest a message of another program (a robot's, ARGoS3's) is shown on one line.
pub const LINE_CHARS: usize = 400;

pub use hal::host::shortened;

/// The fields of one line of CSV: separated by commas, each unquoted one trimmed of spaces (a
/// quoted one keeps what its quotes hold), where a field in double quotes may hold commas and
/// doubled quotes (`"a,""b"""` is `a,"b"`), as spreadsheets
/// and data-frame libraries write a field that needs it (RFC 4180, one line per record). The
/// error says what is wrong, for the caller to place.
pub fn csv_fields(line: &str) -> Result<Vec<Cow<'_, str>>, String> {
    if !line.contains('"') {
        return Ok(line.split(',').map(|f| Cow::Borrowed(f.trim())).collect());
    }
    let mut fields = Vec::new();
    let mut rest = line;
    loop {
        let field = rest.trim_start();
        let (value, after) = match field.strip_prefix('"') {
            Some(quoted) => {
                let mut value = String::new();
                let mut chars = quoted.char_indices();
                let after = loop {
                    match chars.next() {
                        Some((i, '"')) if quoted[i + 1..].starts_with('"') => {
                            value.push('"');
                            chars.next();
                        }
                        Some((i, '"')) => break quoted[i + 1..].trim_start(),
                        Some((_, c)) => value.push(c),
                        None => {
                            return Err(format!(
                                "field {} opens a quote it does not close on its line (a field here holds no line break)",
                                fields.len() + 1
                            ));
                        }
                    }
                };
                if !after.is_empty() && !after.starts_with(',') {
                    return Err(format!("field {}: text after its closing quote", fields.len() + 1));
                }
                (Cow::Owned(value), after)
            }
            None => {
                let end = field.find(',').unwrap_or(field.len());
                if field[..end].contains('"') {
                    return Err(format!("field {}: a quote inside an unquoted field", fields.len() + 1));
                }
                (Cow::Borrowed(field[..end].trim_end()), &field[end..])
            }
        };
        fields.push(value);
        match after.strip_prefix(',') {
            Some(next) => rest = next,
            None => return Ok(fields),
        }
    }
}

/// The characters of a name that Markdown could act on (a tag, a link, an image, a table cell,
/// code, emphasis, an entity).
const MARKDOWN_SPECIAL: &[char] = &['\\', '`', '<', '>', '[', ']', '|', '*', '_', '&', '!'];

/// `text` (a name from the plan or the results) as literal Markdown: its special characters
/// escaped with a backslash, line breaks and other control characters made spaces.
pub fn md_text(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        if c.is_control() {
            out.push(' ');
            continue;
        }
        if MARKDOWN_SPECIAL.contains(&c) {
            out.push('\\');
        }
        out.push(c);
    }
    out
}

/// `md` cut at each `separator` that no backslash escapes.
pub fn split_unescaped(md: &str, separator: char) -> Vec<&str> {
    let mut parts = Vec::new();
    let (mut start, mut escaped) = (0, false);
    for (i, c) in md.char_indices() {
        if c == separator && !escaped {
            parts.push(&md[start..i]);
            start = i + c.len_utf8();
        }
        escaped = c == '\\' && !escaped;
    }
    parts.push(&md[start..]);
    parts
}

/// The text [`md_text`] escaped.
pub fn md_unescape(md: &str) -> String {
    let mut out = String::with_capacity(md.len());
    let mut chars = md.chars().peekable();
    while let Some(c) = chars.next() {
        match chars.peek() {
            Some(&next) if c == '\\' && MARKDOWN_SPECIAL.contains(&next) => {
                out.push(next);
                chars.next();
            }
            _ => out.push(c),
        }
    }
    out
}

/// A CSV field (RFC 4180): quoted, its quotes doubled, when it holds a comma, a quote or a line
/// break (a mission's path may).
pub fn csv_field(text: &str) -> Cow<'_, str> {
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\"")).into()
    } else {
        text.into()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_from_robots_cannot_steer_the_terminal_or_add_rows() {
        assert_eq!(printable("a\u{1b}[31mb\nc\td"), "a\\u{1b}[31mb\nc\td");
        assert_eq!(printable("x\u{202e}yz"), "x\\u{202e}yz", "a right-to-left override");
        let forged = "stalled\nepuck02  running";
        assert_eq!(printable_line(forged), "stalled\\nepuck02  running");
        assert!(!printable_line("a\tb\rc").contains(['\t', '\r']));
        // ssh's own line end is not shown as an escape.
        assert_eq!(printable_line("Connection refused\r\n"), "Connection refused");
    }

    #[test]
    fn quoting_survives_quotes() {
        assert_eq!(quote("/home/root/it's here"), r"'/home/root/it'\''s here'");
        assert_eq!(shell_word("runs/stop-1.gfsm"), "runs/stop-1.gfsm");
        assert_eq!(shell_word("q'b $(id)"), r"'q'\''b $(id)'");
        assert_eq!(shell_word(""), "''");
    }

    #[test]
    fn long_text_is_cut_on_a_character() {
        assert_eq!(shortened("abc", 3), "abc");
        assert_eq!(shortened("ééééé", 2), "éé … (cut)");
    }

    #[test]
    fn csv_fields_take_quotes_as_spreadsheets_write_them() {
        assert_eq!(csv_fields(" 17, run-17.csv ,white,").unwrap(), ["17", "run-17.csv", "white", ""]);
        assert_eq!(
            csv_fields(r#""17","run 17, robot 3.csv", "a""b" ,"""#).unwrap(),
            ["17", "run 17, robot 3.csv", r#"a"b"#, ""]
        );
        assert_eq!(csv_fields(r#"1,"""#).unwrap(), ["1", ""]);
        assert!(csv_fields(r#"1,"open"#).unwrap_err().contains("field 2 opens a quote"));
        assert!(csv_fields(r#""a"b,c"#).unwrap_err().contains("field 1: text after its closing quote"));
        assert!(csv_fields(r#"1,a"b"#).unwrap_err().contains("field 2: a quote inside an unquoted field"));
    }

    #[test]
    fn csv_fields_with_commas_quotes_or_line_breaks_are_quoted() {
        assert_eq!(csv_field("stop"), "stop");
        assert_eq!(csv_field("my,\"odd\"\nmission"), "\"my,\"\"odd\"\"\nmission\"");
    }
}
