//! Diagnostics through `tracing`: one line per event on stderr, or one JSON object per line
//! (`--log-format json`) for a cluster's collector. Levels: info by default, `-q` warnings and
//! errors only, `-v` debug, `-vv` trace, or `RUST_LOG` as a plain level when no flag is given.
//! Progress lines are not diagnostics: they are drawn on stderr by [`super::progress`].

use std::fmt;
use std::io::IsTerminal;

use clap::ValueEnum;
use tracing::{Event, Level, Subscriber};
use tracing_subscriber::filter::LevelFilter;
use tracing_subscriber::fmt::format::Writer;
use tracing_subscriber::fmt::{FmtContext, FormatEvent, FormatFields};
use tracing_subscriber::registry::LookupSpan;

/// How diagnostics are written.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, ValueEnum)]
pub(super) enum LogFormat {
    /// Lines for people: the message, with `warning:` or `error:` in front where it is one.
    #[default]
    Text,
    /// One JSON object per line (time, level, message, fields).
    Json,
}

/// The level the flags (`-v` count, `-q`) and `RUST_LOG` ask for.
fn level(verbose: u8, quiet: bool) -> LevelFilter {
    if quiet {
        return LevelFilter::WARN;
    }
    match verbose {
        0 => std::env::var("RUST_LOG")
            .ok()
            .and_then(|v| v.trim().parse::<LevelFilter>().ok())
            .unwrap_or(LevelFilter::INFO),
        1 => LevelFilter::DEBUG,
        _ => LevelFilter::TRACE,
    }
}

/// Whether diagnostics are JSON lines ([`init`] with [`LogFormat::Json`]).
static JSON: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Whether stderr carries JSON lines, in which progress lines must be JSON too.
pub(super) fn json() -> bool {
    JSON.load(std::sync::atomic::Ordering::Relaxed)
}

/// Installs the subscriber (later calls install nothing, but set the format [`json`] says).
pub(super) fn init(verbose: u8, quiet: bool, format: LogFormat) {
    JSON.store(format == LogFormat::Json, std::sync::atomic::Ordering::Relaxed);
    let builder = tracing_subscriber::fmt()
        .with_max_level(level(verbose, quiet))
        .with_writer(hal::host::diagnostics)
        .with_ansi(std::io::stderr().is_terminal());
    let _ = match format {
        LogFormat::Text => builder.event_format(Plain).try_init(),
        LogFormat::Json => builder.json().try_init(),
    };
}

/// `message field=value ...`, prefixed `warning: `, `error: `, `debug: ` or `trace: ` by level
/// (info, the usual level, has no prefix).
struct Plain;

impl<S, N> FormatEvent<S, N> for Plain
where
    S: Subscriber + for<'a> LookupSpan<'a>,
    N: for<'a> FormatFields<'a> + 'static,
{
    fn format_event(&self, ctx: &FmtContext<'_, S, N>, mut w: Writer<'_>, event: &Event<'_>) -> fmt::Result {
        let prefix = match *event.metadata().level() {
            Level::ERROR => "error: ",
            Level::WARN => "warning: ",
            Level::INFO => "",
            Level::DEBUG => "debug: ",
            Level::TRACE => "trace: ",
        };
        write!(w, "{prefix}")?;
        ctx.field_format().format_fields(w.by_ref(), event)?;
        writeln!(w)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flags_choose_the_level() {
        assert_eq!(level(0, true), LevelFilter::WARN);
        assert_eq!(level(1, false), LevelFilter::DEBUG);
        assert_eq!(level(3, false), LevelFilter::TRACE);
    }
}
