//! `gianduja replay`: a trace as an animated page, or as PNG frames.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use crate::files::write_atomic;
use crate::view::replay;

#[derive(Debug, Args)]
#[command(group(clap::ArgGroup::new("written").args(["output", "frames"]).required(true).multiple(true)))]
pub(super) struct Replay {
    /// The trace (`gianduja evaluate ... --trace FILE`).
    trace: PathBuf,
    /// Write the self-contained animated page here.
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Write PNG frames (frame-TICK.png) into this directory.
    #[arg(long, value_name = "DIR")]
    frames: Option<PathBuf>,
    /// With --frames: one frame every N ticks.
    #[arg(long, default_value_t = 10, requires = "frames", value_parser = super::values::count)]
    every: usize,
    /// With --frames: draw each robot's last 15 s as a trail.
    #[arg(long, requires = "frames")]
    trails: bool,
}

pub(super) fn run(a: Replay) -> Result<()> {
    let origin = a.trace.display().to_string();
    if let Some(page) = &a.output {
        crate::files::check_outputs(&[("the trace", &a.trace)], &[("-o", page)])?;
        replay::refuse_anothers("-o", page)?;
    }
    // The text is dropped once read: a long trace's steps take memory enough on their own.
    let text = crate::files::read_text_starting_with(&a.trace, b'{', crate::files::limit::DATA, "trace")?;
    let trace = replay::read(&text, &origin)?;
    drop(text);
    if let Some(path) = &a.output {
        write_page(&trace, path)?;
    }
    if let Some(dir) = &a.frames {
        let written = replay::frames(&trace, dir, a.every, a.trails)?;
        println!(
            "wrote {} frames ({}x{} PNG) to {}; a video: ffmpeg -framerate 10 -pattern_type glob -i {} run.mp4",
            written.len(),
            replay::SIZE,
            replay::SIZE,
            hal::host::shown(dir),
            crate::text::printable_line(&crate::text::quote(&frames_pattern(dir)))
        );
    }
    Ok(())
}

/// Refuses a page name whose extension says it is not HTML (before any work goes into it).
pub(super) fn check_page_name(path: &std::path::Path) -> Result<()> {
    crate::files::check_extension(path, "an HTML page", &["html", "htm"])
}

/// Writes the page of `trace` to `path`.
pub(super) fn write_page(trace: &replay::Trace, path: &std::path::Path) -> Result<()> {
    check_page_name(path)?;
    let page = replay::html(trace)?;
    write_atomic(path, page.as_bytes())?;
    // On stderr: `evaluate --format json --replay` keeps stdout for its JSON.
    tracing::info!(
        "wrote {} ({}, {} KiB); open it in a browser",
        hal::host::shown(path),
        crate::text::counted(trace.steps.len(), "tick"),
        page.len() / 1024
    );
    Ok(())
}

/// The glob of the frames in `dir` for ffmpeg's `-pattern_type glob`: the directory's own `*`,
/// `?`, `[`, `]`, `{`, `}` (ffmpeg's glob expands braces) and `\` escaped, so that it matches these frames and no other directory's (found
/// by the twenty-seventh probe: frames in `f*[x]` were offered as `f*[x]/frame-*.png`, which
/// takes those of `fx`).
fn frames_pattern(dir: &std::path::Path) -> String {
    let mut pattern = String::new();
    for c in dir.to_string_lossy().chars() {
        if "*?[]{}\\".contains(c) {
            pattern.push('\\');
        }
        pattern.push(c);
    }
    pattern + "/frame-*.png"
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_frames_glob_matches_only_its_directory() {
        let pattern = super::frames_pattern(std::path::Path::new("out/f*[x]?{a,b}\\"));
        assert_eq!(pattern, "out/f\\*\\[x\\]\\?\\{a,b\\}\\\\/frame-*.png");
        assert_eq!(super::frames_pattern(std::path::Path::new("plain dir")), "plain dir/frame-*.png");
    }
}
