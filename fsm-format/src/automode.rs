//! The AutoMoDe controller string (`--nstates 2 --s0 1 --brd0 85 --n0 1 --n0x0 0 --c0x0 5 ...`),
//! read and written as the reference `AutoMoDeFsmBuilder` does.
//!
//! Grammar (tokens separated by whitespace; keys found by exact token search, so their order
//! inside a block does not matter, but state blocks come in increasing order):
//!
//! ```text
//! FSM        := --nstates N  STATE_0 .. STATE_{N-1}
//! STATE_i    := --s<i> BEHAVIOUR [--rwm<i> | --att<i> | --rep<i> | --brd<i> | --mes<i> VALUE]*
//!               [--n<i> K  TRANSITION_i_0 .. TRANSITION_i_{K-1}]
//! TRANSITION := --n<i>x<j> IDX  --c<i>x<j> CONDITION [--p | --w | --m | --t <i>x<j> VALUE]*
//! ```
//! IDX indexes the states other than i in increasing order (target = IDX if IDX < i, else
//! IDX + 1). Message parameters (`brd`, `mes`, `m`) carry payload bytes; they become message ids
//! here. Which keys a module takes, and which are mandatory, come from
//! [`Method::behaviour_params`] and [`Method::condition_params`].
//!
//! Where the reference is lenient we are strict or say so: malformed numbers are errors (the
//! reference's `atoi`/`strtod` read `7x` as 7), a fractional value of an integer parameter is
//! truncated as the reference's casts do, with a warning, and a key the method does not use is
//! ignored with a warning (an error with [`Options::strict`]).

use std::collections::HashMap;
use std::fmt;

use crate::controller::{Behaviour, Body, Controller, ParamError, Pfsm, State, Transition};
use crate::method::{MAX_STATES, MAX_TRANSITIONS, MessageCounting, Method};
use crate::modules::{BehaviourKind, ConditionKind, Domain, Key, ParamSpec};

/// How to read a string.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Options {
    /// Turn every warning (ignored key, truncated value) into an error.
    pub strict: bool,
}

/// Where in the string something is: a token (1-based index and column) or the end.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Position {
    /// 1-based token index, or `None` for the end of the string.
    pub token: Option<usize>,
    /// 1-based character column of the token (one past the end for the end), in its line where
    /// `line` is given, else in the string.
    pub column: usize,
    /// 1-based line of the file the string was read from, for a file of several lines
    /// ([`crate::decode`] sets it; the string's own reader does not know of lines).
    pub line: Option<usize>,
    /// The token text (empty for the end).
    pub text: String,
}

impl fmt::Display for Position {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let place = match self.line {
            Some(line) => format!("line {line}, column {}", self.column),
            None => format!("column {}", self.column),
        };
        match self.token {
            Some(i) => write!(f, "token {i} `{}` ({place})", self.text),
            None => write!(f, "end of string ({place})"),
        }
    }
}

/// A string the reader refuses.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("AutoMoDe string, {at}: {message}")]
pub struct ParseError {
    /// Where.
    pub at: Position,
    /// What is wrong and what was expected.
    pub message: String,
}

/// Something the reader ignored or changed, as the reference does silently.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Warning {
    /// Where.
    pub at: Position,
    /// What happened.
    pub message: String,
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.at, self.message)
    }
}

/// A controller read from a string, and what the reader ignored.
#[derive(Debug, Clone, PartialEq)]
pub struct Parsed {
    /// The controller (valid for its method).
    pub controller: Controller,
    /// Ignored keys, truncated values.
    pub warnings: Vec<Warning>,
}

struct Token<'a> {
    text: &'a str,
    column: usize,
}

struct Reader<'a> {
    method: Method,
    tokens: Vec<Token<'a>>,
    used: Vec<bool>,
    end_column: usize,
    warnings: Vec<Warning>,
    /// Warnings past [`MAX_WARNINGS`], counted, not kept.
    more_warnings: usize,
    strict: bool,
}

/// The most warnings a string gets one by one; the rest are counted in one more (a string of
/// 90,000 unknown keys would otherwise print 90,000 lines onto the robot's console).
pub const MAX_WARNINGS: usize = 20;

/// Reads `string` as a controller of `method`.
pub fn parse(method: Method, string: &str, options: Options) -> Result<Parsed, ParseError> {
    if method.architecture() != crate::Architecture::Pfsm {
        return Err(ParseError {
            at: Position { token: None, column: 1, line: None, text: String::new() },
            message: format!("{method} designs networks; AutoMoDe strings describe PFSMs"),
        });
    }
    let mut tokens = Vec::new();
    let mut column = 1;
    let mut start: Option<(usize, usize)> = None;
    for (offset, c) in string.char_indices() {
        if c.is_whitespace() {
            if let Some((s, col)) = start.take() {
                tokens.push(Token { text: &string[s..offset], column: col });
            }
        } else if start.is_none() {
            start = Some((offset, column));
        }
        column += 1;
    }
    if let Some((s, col)) = start {
        tokens.push(Token { text: &string[s..], column: col });
    }
    refuse_repeated_keys(&tokens)?;
    let used = vec![false; tokens.len()];
    let mut reader = Reader {
        method,
        tokens,
        used,
        end_column: column,
        warnings: Vec::new(),
        more_warnings: 0,
        strict: options.strict,
    };
    let pfsm = reader.fsm()?;
    reader.warn_unused()?;
    let controller = Controller { method, body: Body::Pfsm(pfsm) };
    controller.validate().map_err(|e| ParseError { at: reader.end(), message: e.to_string() })?;
    if reader.more_warnings > 0 {
        let message = format!("and {} more warnings like those above, not shown", reader.more_warnings);
        reader.warnings.push(Warning { at: reader.end(), message });
    }
    Ok(Parsed { controller, warnings: reader.warnings })
}

/// Every key of the grammar names one state or transition, so a key given twice is a typo or a
/// splice: AutoMoDe would read the first silently, and we refuse it (docs/semantics.md, S6).
fn refuse_repeated_keys(tokens: &[Token<'_>]) -> Result<(), ParseError> {
    let mut first: HashMap<&str, usize> = HashMap::new();
    for (i, token) in tokens.iter().enumerate().filter(|(_, t)| t.text.starts_with("--")) {
        if let Some(&earlier) = first.get(token.text) {
            return Err(ParseError {
                at: Position { token: Some(i + 1), column: token.column, line: None, text: token.text.to_string() },
                message: format!(
                    "`{}` is given twice (tokens {} and {}); AutoMoDe would read the first silently, so keep one",
                    token.text,
                    earlier + 1,
                    i + 1
                ),
            });
        }
        first.insert(token.text, i);
    }
    Ok(())
}

impl<'a> Reader<'a> {
    fn at(&self, i: usize) -> Position {
        match self.tokens.get(i) {
            Some(t) => Position { token: Some(i + 1), column: t.column, line: None, text: t.text.to_string() },
            None => self.end(),
        }
    }

    fn end(&self) -> Position {
        Position { token: None, column: self.end_column, line: None, text: String::new() }
    }

    fn error<T>(&self, i: usize, message: impl Into<String>) -> Result<T, ParseError> {
        Err(ParseError { at: self.at(i), message: message.into() })
    }

    /// Lets pass what the reference accepts, with `message` as a warning; in strict mode refuses
    /// it, saying `refusal` (which must not claim it was ignored or changed).
    fn warn(&mut self, i: usize, message: String, refusal: String) -> Result<(), ParseError> {
        if self.strict {
            return self.error(i, format!("{refusal}; refused in strict mode"));
        }
        if self.warnings.len() >= MAX_WARNINGS {
            self.more_warnings += 1;
        } else {
            self.warnings.push(Warning { at: self.at(i), message });
        }
        Ok(())
    }

    /// Index of the first token equal to `key` in `range`.
    fn find(&self, range: std::ops::Range<usize>, key: &str) -> Option<usize> {
        range.clone().find(|&i| self.tokens[i].text == key)
    }

    /// The value token after key token `i` (within `limit`), marking both used.
    fn value(&mut self, i: usize, limit: usize) -> Result<usize, ParseError> {
        let v = i + 1;
        if v >= limit || self.tokens[v].text.starts_with("--") {
            return self.error(i, format!("`{}` has no value", self.tokens[i].text));
        }
        self.used[i] = true;
        self.used[v] = true;
        Ok(v)
    }

    fn integer(&self, i: usize, what: &str) -> Result<i64, ParseError> {
        let text = self.tokens[i].text;
        let digits = text.strip_prefix(['+', '-']).unwrap_or(text);
        if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
            return self.error(i, format!("expected {what} (an integer), found `{text}`"));
        }
        text.parse().or_else(|_| self.error(i, format!("{what} `{text}` is out of range")))
    }

    fn real(&self, i: usize) -> Result<f64, ParseError> {
        let text = self.tokens[i].text;
        match text.parse::<f64>() {
            // `-0` is 0 (adding +0 clears the sign), so that it is written back as `0`.
            Ok(v) if v.is_finite() && !text.contains(['i', 'I', 'n', 'N']) => Ok(v + 0.0),
            // Written as a number, but beyond any (found by the twenty-third probe).
            Ok(_) if !text.contains(['i', 'I', 'n', 'N']) => {
                self.error(i, format!("`{text}` is beyond the largest number (about 1.8e308)"))
            }
            _ => self.error(i, format!("expected a number, found `{text}`")),
        }
    }

    fn fsm(&mut self) -> Result<Pfsm, ParseError> {
        let all = 0..self.tokens.len();
        let Some(k) = self.find(all.clone(), "--nstates") else {
            return self.error(self.tokens.len(), "missing `--nstates N`");
        };
        let v = self.value(k, self.tokens.len())?;
        let n = self.integer(v, "the number of states")?;
        if !(1..=MAX_STATES as i64).contains(&n) {
            return self.error(v, format!("{n} states, expected 1 to {MAX_STATES}"));
        }
        let n = n as usize;
        let mut starts = Vec::with_capacity(n);
        for i in 0..n {
            let key = format!("--s{i}");
            let Some(s) = self.find(all.clone(), &key) else {
                return self
                    .error(self.tokens.len(), format!("state {i}: missing `{key}` (--nstates says {n} states)"));
            };
            if let Some(&previous) = starts.last()
                && s < previous
            {
                return self
                    .error(s, format!("state blocks must come in order, but `{key}` comes before `--s{}`", i - 1));
            }
            starts.push(s);
        }
        let mut states = Vec::with_capacity(n);
        for i in 0..n {
            let end = starts.get(i + 1).copied().unwrap_or(self.tokens.len());
            states.push(self.state(i, n, starts[i]..end)?);
        }
        Ok(Pfsm { states })
    }

    fn state(&mut self, i: usize, n: usize, block: std::ops::Range<usize>) -> Result<State, ParseError> {
        let s = block.start;
        let v = self.value(s, block.end)?;
        let code = self.integer(v, "a behaviour code")?;
        let kind =
            u8::try_from(code).ok().and_then(BehaviourKind::from_code).filter(|k| self.method.behaviours().contains(k));
        let Some(kind) = kind else {
            let allowed: Vec<String> = self.method.behaviours().iter().map(|b| b.to_string()).collect();
            return self.error(
                v,
                format!("behaviour code {code} is not available in {} (allowed: {})", self.method, allowed.join(", ")),
            );
        };
        let specs = self.method.behaviour_params(kind);
        let values = self.params(&specs, &format!("{i}"), block.clone())?;
        let behaviour = Behaviour::from_params(self.method, kind, |key| values.get(&key).map(|&(v, _)| v))
            .or_else(|e| self.param_error(&e, &values, s, &format!("state {i}: behaviour {kind}"), &format!("{i}")))?;

        let mut transitions = Vec::new();
        if let Some(k) = self.find(block.clone(), &format!("--n{i}")) {
            let v = self.value(k, block.end)?;
            let count = self.integer(v, "the number of transitions")?;
            if !(0..=MAX_TRANSITIONS as i64).contains(&count) {
                return self.error(v, format!("state {i}: {count} transitions, expected 0 to {MAX_TRANSITIONS}"));
            }
            if count > 0 && n == 1 {
                return self.error(v, "a single-state PFSM has no other state to go to");
            }
            let mut starts = Vec::new();
            for j in 0..count as usize {
                let key = format!("--n{i}x{j}");
                let Some(t) = self.find(block.clone(), &key) else {
                    return self
                        .error(block.end, format!("state {i}: missing `{key}` (`--n{i}` says {count} transitions)"));
                };
                starts.push(t);
            }
            for j in 0..starts.len() {
                let end = starts.get(j + 1).copied().filter(|&e| e > starts[j]).unwrap_or(block.end);
                transitions.push(self.transition(i, j, n, starts[j]..end)?);
            }
        }
        Ok(State { behaviour, transitions })
    }

    fn transition(
        &mut self,
        i: usize,
        j: usize,
        n: usize,
        slice: std::ops::Range<usize>,
    ) -> Result<Transition, ParseError> {
        let t = slice.start;
        let v = self.value(t, slice.end)?;
        let idx = self.integer(v, "a transition target index")?;
        if !(0..n as i64 - 1).contains(&idx) {
            return self.error(
                v,
                format!(
                    "target index {idx} is out of range: it indexes the {} states other than {i}, so it must be in 0..={}",
                    n - 1,
                    n - 2
                ),
            );
        }
        let target = if (idx as usize) < i { idx as u8 } else { idx as u8 + 1 };
        let key = format!("--c{i}x{j}");
        let Some(c) = self.find(slice.clone(), &key) else {
            return self.error(t, format!("state {i}, transition {j}: missing `{key}`"));
        };
        let v = self.value(c, slice.end)?;
        let code = self.integer(v, "a condition code")?;
        let kind =
            u8::try_from(code).ok().and_then(ConditionKind::from_code).filter(|k| self.method.conditions().contains(k));
        let Some(kind) = kind else {
            let allowed: Vec<String> = self.method.conditions().iter().map(|c| c.to_string()).collect();
            return self.error(
                v,
                format!("condition code {code} is not available in {} (allowed: {})", self.method, allowed.join(", ")),
            );
        };
        let suffix = format!("{i}x{j}");
        let specs = self.method.condition_params(kind);
        let values = self.params(&specs, &suffix, slice.clone())?;
        if kind.counts_messages() && self.method.message_counting() == MessageCounting::Threshold {
            // AutoMoDe-Gianduja requires `p` here although method 2 never reads it; accept it silently.
            if let Some(k) = self.find(slice.clone(), &format!("--p{suffix}")) {
                self.value(k, slice.end)?;
            }
        }
        Transition::from_params(self.method, target, kind, |key| values.get(&key).map(|&(v, _)| v)).or_else(|e| {
            self.param_error(&e, &values, c, &format!("state {i}, transition {j}: condition {kind}"), &suffix)
        })
    }

    /// Reads the values of `specs` (keys suffixed with `suffix`) from `range`: numbers for
    /// numeric domains, payload bytes turned into message ids for message domains.
    fn params(
        &mut self,
        specs: &[ParamSpec],
        suffix: &str,
        range: std::ops::Range<usize>,
    ) -> Result<HashMap<Key, (f64, usize)>, ParseError> {
        let mut values = HashMap::new();
        for spec in specs.iter().filter(|s| !s.implicit) {
            let key = format!("--{}{suffix}", spec.key.automode());
            let Some(k) = self.find(range.clone(), &key) else { continue };
            let v = self.value(k, range.end)?;
            let value = match spec.domain {
                Domain::Real { .. } => self.real(v)?,
                Domain::Integer { .. } => {
                    let x = self.real(v)?;
                    // Adding 0 turns the -0 of a small negative value into 0, so that it is
                    // named 0 (and refused as such where 0 is out of range).
                    let truncated = x.trunc() + 0.0;
                    if x.fract() != 0.0 {
                        self.warn(
                            v,
                            format!("`{key}` {x} truncated to {truncated} (AutoMoDe stores it as an integer)"),
                            format!("`{key}` {x} is not an integer"),
                        )?;
                    }
                    truncated
                }
                Domain::Message { with_none, .. } => {
                    let byte = self.integer(v, "a message byte")?;
                    let h = u8::try_from(byte).ok().and_then(|b| self.method.message_id_on_import(b));
                    match h {
                        Some(h) if h > 0 || with_none => {
                            if h > 0 && self.method.message_byte(h) != u8::try_from(byte).ok() {
                                // The 2017 Gianduja byte: kept as the message it meant, but
                                // the user should know it leaves as another byte (even --strict).
                                let on_air = self.method.message_byte(h).unwrap_or(0);
                                self.warnings.push(Warning {
                                    at: self.at(v),
                                    message: format!(
                                        "`{key} {byte}` read as message {h}, which {} sends as byte {on_air}: \
                                         exported strings say `{key} {on_air}` (docs/semantics.md, M4)",
                                        self.method
                                    ),
                                });
                            }
                            f64::from(h)
                        }
                        _ => {
                            let mut allowed = self.method.message_bytes();
                            if with_none {
                                allowed.insert(0, 0);
                            }
                            return self.error(
                                v,
                                format!(
                                    "`{key}` {byte} is not a message byte of {} (allowed: {})",
                                    self.method,
                                    allowed.iter().map(u8::to_string).collect::<Vec<_>>().join(", ")
                                ),
                            );
                        }
                    }
                }
            };
            values.insert(spec.key, (value, v));
        }
        Ok(values)
    }

    fn param_error<T>(
        &self,
        e: &ParamError,
        values: &HashMap<Key, (f64, usize)>,
        module_token: usize,
        module: &str,
        suffix: &str,
    ) -> Result<T, ParseError> {
        match *e {
            ParamError::Missing(key) => {
                let key = format!("--{}{suffix}", key.automode());
                // A key written outside its block is found by no search; say where it is
                // (found by the twenty-third probe: "needs `--brd0`" when `--brd0` led the string).
                let elsewhere = match self.find(0..self.tokens.len(), &key) {
                    Some(k) => format!(" in its block; the `{key}` at token {} is outside it", k + 1),
                    None => String::new(),
                };
                self.error(module_token, format!("{module} needs `{key}`{elsewhere}"))
            }
            ParamError::OutOfDomain { key, .. } => {
                let Some(&(value, at)) = values.get(&key) else {
                    return self.error(module_token, format!("{module}: {e}"));
                };
                // A value truncated on reading is named as written too: "rwm is 0" alone, for
                // `--rwm0 0.5`, reads as a contradiction (found by the twenty-third probe).
                let written = self.real(at).unwrap_or(value);
                let truncated = if written == value {
                    String::new()
                } else {
                    format!(" (`{}` truncated: AutoMoDe stores it as an integer)", self.tokens[at].text)
                };
                self.error(at, format!("{module}: {e}{truncated}"))
            }
        }
    }

    fn warn_unused(&mut self) -> Result<(), ParseError> {
        let mut i = 0;
        while i < self.tokens.len() {
            if self.used[i] {
                i += 1;
                continue;
            }
            let text = self.tokens[i].text;
            let pair = text.starts_with("--")
                && self.tokens.get(i + 1).is_some_and(|t| !t.text.starts_with("--"))
                && !self.used[i + 1];
            if pair {
                let (value, method) = (self.tokens[i + 1].text, self.method);
                let message = format!("`{text} {value}` ignored: {method} does not use it here");
                self.warn(i, message, format!("`{text} {value}`: {method} does not use it here"))?;
                i += 2;
            } else {
                let message = format!("`{text}` ignored: not part of the grammar");
                self.warn(i, message, format!("`{text}` is not part of the grammar"))?;
                i += 1;
            }
        }
        Ok(())
    }
}

/// A string error for a controller that has no AutoMoDe form.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0} controllers are networks; only PFSMs have an AutoMoDe string")]
pub struct NotAPfsm(pub Method);

/// Writes a PFSM as an AutoMoDe string that the reference builder for the method's `-m`
/// switch (or the Chocolate build) reads back to the same machine.
pub fn write(controller: &Controller) -> Result<String, NotAPfsm> {
    let method = controller.method;
    let pfsm = controller.pfsm().ok_or(NotAPfsm(method))?;
    let mut out = vec!["--nstates".to_string(), pfsm.states.len().to_string()];
    let value = |spec: &ParamSpec, v: f64| match spec.domain {
        Domain::Message { .. } => method.message_byte(v as u8).unwrap_or(0).to_string(),
        Domain::Integer { .. } => format!("{}", v as i64),
        Domain::Real { .. } => crate::controller::shown(v),
    };
    for (i, state) in pfsm.states.iter().enumerate() {
        out.push(format!("--s{i}"));
        out.push(state.behaviour.kind().code().to_string());
        for (spec, v) in state.behaviour.params(method) {
            out.push(format!("--{}{i}", spec.key.automode()));
            out.push(value(&spec, v));
        }
        if state.transitions.is_empty() {
            continue;
        }
        out.push(format!("--n{i}"));
        out.push(state.transitions.len().to_string());
        for (j, t) in state.transitions.iter().enumerate() {
            let idx = if usize::from(t.target) < i { t.target } else { t.target - 1 };
            out.extend([
                format!("--n{i}x{j}"),
                idx.to_string(),
                format!("--c{i}x{j}"),
                t.condition.kind().code().to_string(),
            ]);
            if t.condition.kind().counts_messages() && method.message_counting() == MessageCounting::Threshold {
                // Filler the reference method-2 builder insists on; never read.
                out.extend([format!("--p{i}x{j}"), "0".to_string()]);
            }
            for (spec, v) in t.params(method) {
                out.push(format!("--{}{i}x{j}", spec.key.automode()));
                out.push(value(&spec, v));
            }
        }
    }
    Ok(out.join(" "))
}
