//! The paper's figures: boxplots per mission and Friedman average-rank plots, as SVG and PNG,
//! with a bundled font (DejaVu Sans) so a fresh machine renders the same text.

use std::sync::OnceLock;

use anyhow::{Result, anyhow, bail};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::experiment::stats::quantile;

/// DejaVu Sans, bundled (its licence is `assets/DejaVuSans-LICENSE.txt`).
pub const FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

/// Registers the bundled font under "sans-serif" (once).
pub fn register_font() -> Result<()> {
    static DONE: OnceLock<bool> = OnceLock::new();
    let ok = *DONE.get_or_init(|| plotters::style::register_font("sans-serif", FontStyle::Normal, FONT).is_ok());
    if ok { Ok(()) } else { Err(anyhow!("cannot load the bundled font")) }
}

/// How a box is drawn: the paper's conventions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BoxKind {
    /// Design model: thin white box.
    Design,
    /// Pseudo-reality: thick grey box.
    PseudoReality,
    /// Real robots: thick white box.
    Real,
}

impl BoxKind {
    /// The kind for a model name.
    pub fn of(model: &str) -> BoxKind {
        match model {
            super::DESIGN_MODEL => BoxKind::Design,
            super::REAL_MODEL => BoxKind::Real,
            _ => BoxKind::PseudoReality,
        }
    }

    fn label(self) -> &'static str {
        match self {
            BoxKind::Design => "design model",
            BoxKind::PseudoReality => "pseudo-reality",
            BoxKind::Real => "real robots",
        }
    }
}

/// A group of boxes (one method): its label and one sample per kind.
pub type Group = (String, Vec<(BoxKind, Vec<f64>)>);

fn draw_boxplot<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, title: &str, groups: &[Group]) -> Result<()>
where
    DB::ErrorType: 'static,
{
    area.fill(&WHITE).map_err(|e| anyhow!("{e}"))?;
    let values: Vec<f64> = groups.iter().flat_map(|(_, b)| b.iter().flat_map(|(_, v)| v.iter().copied())).collect();
    let (lo, hi) = values.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
    let (lo, hi) = if lo.is_finite() { (lo, hi) } else { (0.0, 1.0) };
    if !(hi - lo).is_finite() || hi.abs() > crate::experiment::MAX_SCORE || lo.abs() > crate::experiment::MAX_SCORE {
        bail!("{title}: scores from {lo} to {hi} cannot be plotted");
    }
    let pad = ((hi - lo) * 0.08).max(1.0);
    // Headroom above the highest box for the legend.
    let top = hi + pad + (hi - lo + 2.0 * pad) * 0.14;
    let n = groups.len().max(1);
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 26))
        .margin(14)
        .x_label_area_size(46)
        .y_label_area_size(96)
        .build_cartesian_2d(0.0..n as f64, (lo - pad)..top)
        .map_err(|e| anyhow!("{e}"))?;
    let labels: Vec<String> = groups.iter().map(|(l, _)| l.clone()).collect();
    let span = hi - lo;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(0)
        .light_line_style(TRANSPARENT)
        .y_label_formatter(&|y| score_label(*y, span))
        .y_desc("score (higher is better)")
        .label_style(("sans-serif", 16))
        .axis_desc_style(("sans-serif", 17))
        .draw()
        .map_err(|e| anyhow!("{e}"))?;
    for (g, label) in labels.iter().enumerate() {
        let (x, y) = chart.backend_coord(&(g as f64 + 0.5, lo - pad));
        label_at(area, label, (x, y + 10), Pos::new(HPos::Center, VPos::Top))?;
    }
    for (g, (_, boxes)) in groups.iter().enumerate() {
        let slots = boxes.len().max(1) as f64;
        for (b, (kind, sample)) in boxes.iter().enumerate() {
            let Some(tukey) = Tukey::of(sample) else { continue };
            let centre = g as f64 + (b as f64 + 0.5) / slots * 0.8 + 0.1;
            let half = match kind {
                BoxKind::Design => 0.06,
                _ => 0.14,
            } * (3.0 / slots.max(2.0)).min(1.5);
            draw_box(&mut chart, centre, half, *kind, &tukey)?;
        }
    }
    draw_legend(&mut chart, groups)?;
    area.present().map_err(|e| anyhow!("{e}"))?;
    Ok(())
}

/// The grey of the pseudo-reality's boxes.
const GREY: RGBColor = RGBColor(190, 190, 190);

type Chart<'a, DB> =
    ChartContext<'a, DB, Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>>;

/// A Tukey box: quartiles, whiskers at the last values within 1.5 IQR, the values beyond.
#[derive(Debug, Clone, PartialEq)]
struct Tukey {
    low: f64,
    q1: f64,
    median: f64,
    q3: f64,
    high: f64,
    outliers: Vec<f64>,
}

impl Tukey {
    fn of(sample: &[f64]) -> Option<Tukey> {
        if sample.is_empty() {
            return None;
        }
        let mut s = sample.to_vec();
        s.sort_by(f64::total_cmp);
        let (q1, median, q3) = (quantile(&s, 0.25), quantile(&s, 0.5), quantile(&s, 0.75));
        let iqr = q3 - q1;
        let low = s.iter().copied().find(|&v| v >= q1 - 1.5 * iqr).unwrap_or(q1);
        let high = s.iter().rev().copied().find(|&v| v <= q3 + 1.5 * iqr).unwrap_or(q3);
        let outliers = s.iter().copied().filter(|&v| v < low || v > high).collect();
        Some(Tukey { low, q1, median, q3, high, outliers })
    }
}

/// One box centred at `centre`, `half` wide on each side: white for the design model and real
/// robots, grey for a pseudo-reality.
fn draw_box<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    centre: f64,
    half: f64,
    kind: BoxKind,
    t: &Tukey,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let fill = if kind == BoxKind::PseudoReality { GREY } else { WHITE };
    let line = ShapeStyle::from(&BLACK).stroke_width(2);
    let cap = |y: f64| vec![(centre - half / 2.0, y), (centre + half / 2.0, y)];
    let whiskers =
        [vec![(centre, t.low), (centre, t.q1)], vec![(centre, t.q3), (centre, t.high)], cap(t.low), cap(t.high)];
    let corners = [(centre - half, t.q1), (centre + half, t.q3)];
    let fail = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("{e}");
    chart.draw_series(whiskers.into_iter().map(|w| PathElement::new(w, line))).map_err(fail)?;
    chart.draw_series([Rectangle::new(corners, fill.filled()), Rectangle::new(corners, line)]).map_err(fail)?;
    let median = vec![(centre - half, t.median), (centre + half, t.median)];
    chart.draw_series(std::iter::once(PathElement::new(median, BLACK.stroke_width(3)))).map_err(fail)?;
    chart.draw_series(t.outliers.iter().map(|&v| Circle::new((centre, v), 3, BLACK.stroke_width(1)))).map_err(fail)?;
    Ok(())
}

/// The legend: which box is which model, in the order they first appear.
fn draw_legend<'a, DB: DrawingBackend + 'a>(chart: &mut Chart<'a, DB>, groups: &[Group]) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let mut kinds: Vec<BoxKind> = Vec::new();
    for &(kind, _) in groups.iter().flat_map(|(_, b)| b) {
        if !kinds.contains(&kind) {
            kinds.push(kind);
        }
    }
    for kind in kinds {
        let (fill, width) = match kind {
            BoxKind::Design => (WHITE, 5),
            BoxKind::PseudoReality => (GREY, 12),
            BoxKind::Real => (WHITE, 12),
        };
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
            .map_err(|e| anyhow!("{e}"))?
            .label(kind.label())
            .legend(move |(x, y)| {
                EmptyElement::at((x, y))
                    + Rectangle::new([(0, -8), (width, 8)], fill.filled())
                    + Rectangle::new([(0, -8), (width, 8)], BLACK.stroke_width(1))
            });
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font(("sans-serif", 15))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(|e| anyhow!("{e}"))?;
    Ok(())
}

/// A method's average rank and the half-width of its 95 % interval.
pub type RankRow = (String, f64, f64);

fn draw_ranks<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    rows: &[RankRow],
    methods: usize,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    area.fill(&WHITE).map_err(|e| anyhow!("{e}"))?;
    let n = rows.len().max(1);
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 24))
        .margin(14)
        .x_label_area_size(46)
        .y_label_area_size(130)
        .build_cartesian_2d(0.5..(methods as f64 + 0.5), 0.0..n as f64)
        .map_err(|e| anyhow!("{e}"))?;
    let labels: Vec<String> = rows.iter().map(|r| r.0.clone()).collect();
    chart
        .configure_mesh()
        .disable_y_mesh()
        .y_labels(0)
        .light_line_style(TRANSPARENT)
        .x_desc("average rank (lower is better), 95 % interval")
        .label_style(("sans-serif", 16))
        .axis_desc_style(("sans-serif", 17))
        .draw()
        .map_err(|e| anyhow!("{e}"))?;
    for (i, label) in labels.iter().enumerate() {
        let (x, y) = chart.backend_coord(&(0.5, i as f64 + 0.5));
        label_at(area, label, (x - 10, y), Pos::new(HPos::Right, VPos::Center))?;
    }
    for (i, (_, mean, half)) in rows.iter().enumerate() {
        let y = i as f64 + 0.5;
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(mean - half, y), (mean + half, y)],
                BLACK.stroke_width(3),
            )))
            .map_err(|e| anyhow!("{e}"))?;
        for x in [mean - half, mean + half] {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(x, y - 0.15), (x, y + 0.15)],
                    BLACK.stroke_width(3),
                )))
                .map_err(|e| anyhow!("{e}"))?;
        }
        chart.draw_series(std::iter::once(Circle::new((*mean, y), 6, BLACK.filled()))).map_err(|e| anyhow!("{e}"))?;
    }
    area.present().map_err(|e| anyhow!("{e}"))?;
    Ok(())
}

/// Draws an axis label at pixel `at` of the whole figure (outside the plotting area).
fn label_at<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, text: &str, at: (i32, i32), pos: Pos) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let style = TextStyle::from(("sans-serif", 16).into_font()).color(&BLACK).pos(pos);
    area.draw(&Text::new(text.to_string(), at, style)).map_err(|e| anyhow!("{e}"))
}

/// A score axis label: whole numbers when the scores span more than a hundred, in exponent form
/// from a million (found by the twenty-third probe: `-1000000000` ran into the axis title, and
/// wider ones off the figure).
fn score_label(y: f64, span: f64) -> String {
    if y.abs() >= 1e6 {
        format!("{y:.2e}")
    } else if span > 100.0 {
        format!("{y:.0}")
    } else if span > 1.0 {
        format!("{y:.1}")
    } else {
        format!("{y:.3}")
    }
}

const BOX_SIZE: (u32, u32) = (1000, 600);
const RANK_SIZE: (u32, u32) = (900, 420);

/// Whether a file's first bytes are of a plot of this module: an SVG opened as `plotters` opens
/// one of a plot's sizes, or a PNG of one of them (what a report may replace or remove).
pub(crate) fn is_plot(head: &[u8]) -> bool {
    [BOX_SIZE, RANK_SIZE].iter().any(|&(w, h)| {
        let svg = format!("<svg width=\"{w}\" height=\"{h}\"");
        let png = head.len() >= 24
            && head[..8] == *b"\x89PNG\r\n\x1a\n"
            && head[12..16] == *b"IHDR"
            && head[16..20] == w.to_be_bytes()
            && head[20..24] == h.to_be_bytes();
        head.starts_with(svg.as_bytes()) || png
    })
}

/// A figure drawn in memory, as SVG text and as PNG bytes, for the caller to write (all of a
/// report's files are checked before any is written).
#[derive(Debug, Clone)]
pub struct Drawn {
    /// The SVG document.
    pub svg: String,
    /// The PNG file.
    pub png: Vec<u8>,
}

/// A boxplot of `groups`.
pub fn boxplot(title: &str, groups: &[Group]) -> Result<Drawn> {
    register_font()?;
    let mut svg = String::new();
    draw_boxplot(&SVGBackend::with_string(&mut svg, BOX_SIZE).into_drawing_area(), title, groups)?;
    let png = png(BOX_SIZE, |area| draw_boxplot(area, title, groups))?;
    Ok(Drawn { svg, png })
}

/// An average-rank plot of `rows`.
pub fn rank_plot(title: &str, rows: &[RankRow], methods: usize) -> Result<Drawn> {
    register_font()?;
    let mut svg = String::new();
    draw_ranks(&SVGBackend::with_string(&mut svg, RANK_SIZE).into_drawing_area(), title, rows, methods)?;
    let png = png(RANK_SIZE, |area| draw_ranks(area, title, rows, methods))?;
    Ok(Drawn { svg, png })
}

/// `draw` on a bitmap of `size`, encoded as PNG.
fn png(size: (u32, u32), draw: impl FnOnce(&DrawingArea<BitMapBackend<'_>, Shift>) -> Result<()>) -> Result<Vec<u8>> {
    let mut rgb = vec![0u8; size.0 as usize * size.1 as usize * 3];
    draw(&BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area())?;
    png_bytes(&rgb, size)
}

/// RGB pixels, `size.0` by `size.1`, row by row, as a PNG file.
pub(crate) fn png_bytes(rgb: &[u8], size: (u32, u32)) -> Result<Vec<u8>> {
    let mut out = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut out, size.0, size.1);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        encoder.write_header()?.write_image_data(rgb)?;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn large_scores_are_labelled_in_exponent_form() {
        // Found by the twenty-third probe: `-1000000000` ran into the axis title.
        assert_eq!(score_label(-1e9, 2e9), "-1.00e9");
        assert_eq!(score_label(23160.0, 5000.0), "23160");
        assert_eq!(score_label(0.25, 0.5), "0.250");
    }
}
