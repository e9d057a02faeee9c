//! gianduja controller files: what a controller is, which controllers each design method
//! allows, and the three forms they are stored in.
//!
//! A [`Controller`] is a [`Method`] and a body, either a probabilistic finite-state machine
//! ([`Pfsm`]) of behaviour and condition modules or an EvoCom [`Network`]. Every controller that
//! leaves this crate has been checked against its method ([`Controller::validate`]).
//!
//! The forms, all lossless:
//! - binary `.gfsm` ([`binary`]): magic, version, method, postcard body, CRC-32; what robots load;
//! - text `.toml` ([`text`]): for reading and hand editing;
//! - AutoMoDe string `.automode` ([`automode`]): what AutoMoDe's `automode_main --fsm-config`
//!   and irace exchange, so controllers move between the reference stack and ours unchanged.
//!
//! This crate does no I/O: bytes and strings in, bytes and strings out.
//!
//! # Layout
//! - [`method`]: the design methods, their module sets and message alphabets.
//! - [`modules`]: behaviour and condition modules and their parameter domains per method.
//! - [`controller`]: the controller types.
//! - [`validate`]: checks against the method, with errors that say where.
//! - [`binary`], [`text`], [`automode`]: the three forms.
//! - [`describe`]: plain-text account and Graphviz DOT.

pub mod automode;
pub mod binary;
pub mod controller;
pub mod describe;
pub mod method;
pub mod modules;
pub mod text;
pub mod validate;

pub use controller::{Behaviour, Body, Condition, Controller, FloorInputs, Gate, Network, Pfsm, State, Transition};
pub use method::{Architecture, MessageCounting, Method};
pub use modules::{BehaviourKind, ConditionKind, Domain, Key, ParamSpec};
pub use validate::{Invalid, Location};

/// The three file forms, chosen by file extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Form {
    /// `.gfsm`
    Binary,
    /// `.toml`
    Text,
    /// `.automode`
    AutoMoDe,
}

impl Form {
    /// The form of a file named `path`, from its extension.
    pub fn from_path(path: &str) -> Option<Form> {
        let ext = path.rsplit_once('.').map(|(_, e)| e.to_ascii_lowercase())?;
        match ext.as_str() {
            "gfsm" => Some(Form::Binary),
            "toml" => Some(Form::Text),
            "automode" => Some(Form::AutoMoDe),
            _ => None,
        }
    }

    /// The usual extension, without the dot.
    pub fn extension(self) -> &'static str {
        match self {
            Form::Binary => "gfsm",
            Form::Text => "toml",
            Form::AutoMoDe => "automode",
        }
    }
}

/// Why a file could not be read as a controller.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DecodeError {
    /// Binary form.
    #[error(transparent)]
    Binary(#[from] binary::BinaryError),
    /// Text form.
    #[error(transparent)]
    Text(#[from] text::TextError),
    /// AutoMoDe string.
    #[error(transparent)]
    AutoMoDe(#[from] automode::ParseError),
    /// An `.automode` file that names no method, read without one.
    #[error(
        "an AutoMoDe string does not say its method: give one (e.g. --method gianduja) or start the file with `# method: NAME`"
    )]
    NoMethod,
    /// The file's `# method:` line names no method we know.
    #[error(transparent)]
    UnknownMethod(#[from] method::UnknownMethod),
    /// An `.automode` file with more than one `# method:` line.
    #[error("the file has two `# method:` lines (lines {first} and {second}); keep one")]
    TwoMethods {
        /// 1-based line of the first.
        first: usize,
        /// 1-based line of the second.
        second: usize,
    },
    /// Not UTF-8 where text was expected.
    #[error("not UTF-8 text: {0}")]
    NotText(String),
    /// A method given for a file that names another.
    #[error("the file holds a {file} controller, not a {given} one: leave the method out, or give {file}")]
    OtherMethod {
        /// The method given (`--method`).
        given: Method,
        /// The method the file names.
        file: Method,
    },
}

/// A decoded controller and the warnings of the AutoMoDe reader (empty for other forms).
#[derive(Debug, Clone, PartialEq)]
pub struct Decoded {
    /// The controller.
    pub controller: Controller,
    /// What the AutoMoDe reader ignored or truncated.
    pub warnings: Vec<automode::Warning>,
}

/// The parts of an `.automode` file's `text`: its AutoMoDe string (the lines that are not `#`
/// comments, joined by spaces) and the method its `# method: NAME` line names, if it has one.
/// A byte-order mark at the start (some editors write one) is not part of it.
pub fn automode_file(text: &str) -> Result<(String, Option<Method>), DecodeError> {
    let (string, method, _) = automode_lines(text)?;
    Ok((string, method))
}

/// Where the lines of an `.automode` file's string begin: (column in the joined string, line of
/// the file, both 1-based; its length in characters), in order; and how many lines the file has.
struct LineStarts {
    starts: Vec<(usize, usize, usize)>,
    lines: usize,
}

impl LineStarts {
    /// `at`, a position in the joined string, as a line and column of the file (left as it is
    /// for a file of one line, where the two agree).
    fn place(&self, at: &mut automode::Position) {
        if self.lines < 2 {
            return;
        }
        let column = at.column;
        if let Some(&(start, line, length)) = self.starts.iter().rev().find(|&&(start, ..)| start <= column) {
            at.line = Some(line);
            // The end of the string is one past its last line (not past the space joining it).
            at.column = (column - start + 1).min(length + 1);
        }
    }
}

/// [`automode_file`], with where each line begins in the joined string.
fn automode_lines(text: &str) -> Result<(String, Option<Method>, LineStarts), DecodeError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut named: Option<(usize, Method)> = None;
    let mut string = String::new();
    let mut starts = LineStarts { starts: Vec::new(), lines: 0 };
    let mut column = 1;
    for (i, line) in text.lines().enumerate() {
        starts.lines = i + 1;
        match line.trim_start().strip_prefix('#') {
            Some(comment) => {
                if let Some(name) = comment.trim().strip_prefix("method:") {
                    if let Some((first, _)) = named {
                        return Err(DecodeError::TwoMethods { first: first + 1, second: i + 1 });
                    }
                    named = Some((i, name.trim().parse::<Method>()?));
                }
            }
            None => {
                let length = line.chars().count();
                // A blank line holds no token and is no end of the string.
                if !line.trim().is_empty() {
                    starts.starts.push((column, i + 1, length));
                }
                column += length + 1;
                string.push_str(line);
                string.push(' ');
            }
        }
    }
    Ok((string, named.map(|(_, m)| m), starts))
}

/// Decodes the bytes of a file of form `form`. For `.automode` files the method comes from
/// `method`, else from a `# method: NAME` comment line in the file. A `method` other than the
/// one the file names (its `# method:` line, or the controller's own in the other forms) is an
/// error: the file would otherwise be read as a controller it is not.
pub fn decode(
    form: Form,
    bytes: &[u8],
    method: Option<Method>,
    options: automode::Options,
) -> Result<Decoded, DecodeError> {
    let text = || std::str::from_utf8(bytes).map_err(|e| DecodeError::NotText(e.to_string()));
    let controller = match form {
        Form::Binary => binary::decode(bytes)?,
        Form::Text => text::parse(text()?)?,
        Form::AutoMoDe => {
            let (string, named, starts) = automode_lines(text()?)?;
            let method = match (method, named) {
                (Some(given), Some(file)) if given != file => return Err(DecodeError::OtherMethod { given, file }),
                (given, file) => given.or(file).ok_or(DecodeError::NoMethod)?,
            };
            // Positions are told in the file's lines, not in the string they were joined into
            // (found by the twenty-third probe: "column 57" of a file of 20-column lines).
            let mut parsed = automode::parse(method, &string, options).map_err(|mut e| {
                starts.place(&mut e.at);
                e
            })?;
            for warning in &mut parsed.warnings {
                starts.place(&mut warning.at);
            }
            return Ok(Decoded { controller: parsed.controller, warnings: parsed.warnings });
        }
    };
    match method {
        Some(given) if given != controller.method => Err(DecodeError::OtherMethod { given, file: controller.method }),
        _ => Ok(Decoded { controller, warnings: Vec::new() }),
    }
}

/// Encodes `controller` in form `form`. `.automode` files start with a `# method:` line so they
/// read back without `--method`; networks have no AutoMoDe form.
pub fn encode(form: Form, controller: &Controller) -> Result<Vec<u8>, automode::NotAPfsm> {
    Ok(match form {
        Form::Binary => binary::encode(controller),
        Form::Text => text::write(controller).into_bytes(),
        Form::AutoMoDe => {
            let string = automode::write(controller)?;
            format!("# method: {}\n{string}\n", controller.method).into_bytes()
        }
    })
}
