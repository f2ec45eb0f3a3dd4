//! A figure as data (panels of x–y series, vertical marks, annotated points)
//! and its rendering to SVG or PNG with plotters. Knows nothing of rockets.

use std::path::Path;
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontTransform;

use super::PlotError;

/// The font every figure uses, compiled in so PNGs render the same on a
/// machine without fonts (DejaVu Sans, Bitstream Vera licence in assets/fonts).
static FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
const FAMILY: &str = "sans-serif";

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Style {
    /// A line through the points.
    Line,
    /// Line through the points, each point a dot.
    LinePoints,
    /// Crosses only.
    Crosses,
}

/// One named curve. Points with a non-finite coordinate break the line.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// Legend text (empty: no legend entry).
    pub label: String,
    /// (x, y) points in plotting order.
    pub points: Vec<(f64, f64)>,
    /// How to draw it.
    pub style: Style,
}

impl Series {
    /// A plain line series.
    pub fn line(label: impl Into<String>, points: Vec<(f64, f64)>) -> Series {
        Series {
            label: label.into(),
            points,
            style: Style::Line,
        }
    }
}

/// One chart of a figure; the panels of a figure share its x axis.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Panel {
    /// The y-axis label, with its unit.
    pub y_label: String,
    /// Curves of this panel.
    pub series: Vec<Series>,
    /// Logarithmic y axis (non-positive values are dropped).
    pub log_y: bool,
    /// Horizontal reference lines (y, label).
    pub references: Vec<(f64, String)>,
}

/// A vertical line at `x` labelled `label` (a phase start, say).
#[derive(Clone, Debug, PartialEq)]
pub struct Mark {
    /// Where, on the x axis.
    pub x: f64,
    /// Its label.
    pub label: String,
}

/// A figure: a title, an x axis, stacked panels.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Figure {
    /// Title above the panels.
    pub title: String,
    /// The x-axis label, with its unit.
    pub x_label: String,
    /// Panels from top to bottom.
    pub panels: Vec<Panel>,
    /// Vertical marks drawn in every panel, labelled in the first.
    pub marks: Vec<Mark>,
    /// Labelled dots in the first panel (phase ends on a ground track).
    pub points: Vec<(f64, f64, String)>,
}

/// Output format, from a file's extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// Scalable vector graphics.
    Svg,
    /// Bitmap (PNG), text drawn with the embedded font.
    Png,
}

impl Format {
    /// `svg` or `png`.
    pub fn parse(s: &str) -> Option<Format> {
        match s.to_ascii_lowercase().as_str() {
            "svg" => Some(Format::Svg),
            "png" => Some(Format::Png),
            _ => None,
        }
    }
    /// The file extension (`svg` or `png`).
    pub fn extension(self) -> &'static str {
        match self {
            Format::Svg => "svg",
            Format::Png => "png",
        }
    }
}

const PANEL_HEIGHT: u32 = 420;
const WIDTH: u32 = 1200;

/// Colours that stay apart on white (Okabe–Ito, then darker tones).
const COLOURS: [RGBColor; 10] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
    RGBColor(120, 60, 160),
    RGBColor(140, 90, 30),
    RGBColor(90, 90, 90),
];

/// Reference lines (a tolerance).
const REFERENCE: RGBColor = RGBColor(200, 0, 0);

fn colour(i: usize) -> RGBColor {
    COLOURS[i % COLOURS.len()]
}

fn register_font() -> Result<(), PlotError> {
    static DONE: OnceLock<bool> = OnceLock::new();
    let ok = *DONE.get_or_init(|| {
        plotters::style::register_font(FAMILY, FontStyle::Normal, FONT).is_ok()
            && plotters::style::register_font(FAMILY, FontStyle::Bold, FONT).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(PlotError::Render {
            path: "assets/fonts/DejaVuSans.ttf".into(),
            message: "the embedded font could not be read".into(),
        })
    }
}

/// Renders `fig` to `path` in `format`.
pub fn render(fig: &Figure, path: &Path, format: Format) -> Result<(), PlotError> {
    register_font()?;
    let size = (WIDTH, PANEL_HEIGHT * fig.panels.len().max(1) as u32 + 50);
    let err = |message: String| PlotError::Render {
        path: path.display().to_string(),
        message,
    };
    match format {
        Format::Svg => draw(SVGBackend::new(path, size).into_drawing_area(), fig).map_err(err),
        Format::Png => draw(BitMapBackend::new(path, size).into_drawing_area(), fig).map_err(err),
    }
}

/// Finite data range of `values`, padded; a degenerate range is widened.
fn range(values: impl Iterator<Item = f64>, pad: f64) -> Option<(f64, f64)> {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if lo > hi {
        return None;
    }
    let w = hi - lo;
    if w <= 1e-12 * lo.abs().max(hi.abs()).max(1e-300) {
        let d = if lo == 0.0 { 1.0 } else { 0.05 * lo.abs() };
        return Some((lo - d, hi + d));
    }
    Some((lo - pad * w, hi + pad * w))
}

/// The y values a panel plots (log10 on a log axis; non-positive dropped).
fn plotted(panel: &Panel, y: f64) -> f64 {
    if !panel.log_y {
        y
    } else if y > 0.0 {
        y.log10()
    } else {
        f64::NAN
    }
}

/// Runs of consecutive finite points.
fn segments(points: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = vec![];
    let mut cur = vec![];
    for &(x, y) in points {
        if x.is_finite() && y.is_finite() {
            cur.push((x, y));
        } else if !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

fn draw<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, fig: &Figure) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(e)?;
    let root = root
        .titled(&fig.title, (FAMILY, 26).into_font().style(FontStyle::Bold))
        .map_err(e)?;
    let all_x = fig
        .panels
        .iter()
        .flat_map(|p| p.series.iter().flat_map(|s| s.points.iter().map(|q| q.0)))
        .chain(fig.points.iter().map(|p| p.0));
    let (x0, mut x1) = range(all_x, 0.02).unwrap_or((0.0, 1.0));
    if !fig.points.is_empty() {
        x1 += 0.12 * (x1 - x0); // room for the last point's label
    }
    let areas = root.split_evenly((fig.panels.len().max(1), 1));
    for (k, (whole, panel)) in areas.iter().zip(&fig.panels).enumerate() {
        // Legends go in a column right of the chart, never over the data.
        let entries = legend_entries(panel);
        let legend_w = legend_width(&entries);
        let (area, legend) = if entries.is_empty() {
            (whole.clone(), None)
        } else {
            let (a, l) = whole.split_horizontally(WIDTH - legend_w);
            (a, Some(l))
        };
        let area = &area;
        let ys = panel
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|q| plotted(panel, q.1)))
            .chain(panel.references.iter().map(|r| plotted(panel, r.0)))
            .chain(
                (k == 0)
                    .then_some(fig.points.iter().map(|p| plotted(panel, p.1)))
                    .into_iter()
                    .flatten(),
            );
        let (mut y0, mut y1) = range(ys, 0.06).unwrap_or((0.0, 1.0));
        if panel.log_y {
            y0 = y0.floor();
            y1 = y1.ceil().max(y0 + 1.0);
        }
        // Room above the data for the rotated phase labels.
        if k == 0 && !fig.marks.is_empty() {
            y1 += 0.22 * (y1 - y0);
        }
        let mut chart = ChartBuilder::on(area)
            .margin(12)
            .margin_right(28)
            .x_label_area_size(48)
            .y_label_area_size(90)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(e)?;
        let log = panel.log_y;
        let y_fmt = move |v: &f64| {
            if log {
                format!("{:.0e}", 10f64.powf(*v))
            } else {
                tick(*v)
            }
        };
        let x_fmt = |v: &f64| tick(*v);
        let mut mesh = chart.configure_mesh();
        mesh.x_desc(fig.x_label.as_str())
            .y_desc(panel.y_label.as_str())
            .label_style((FAMILY, 16))
            .axis_desc_style((FAMILY, 18))
            .x_label_formatter(&x_fmt)
            .y_label_formatter(&y_fmt)
            .bold_line_style(RGBColor(222, 222, 222))
            .light_line_style(RGBColor(246, 246, 246));
        if log {
            mesh.y_labels(((y1 - y0) as usize + 1).min(12));
        }
        mesh.draw().map_err(e)?;

        let mark_style = RGBColor(150, 150, 150).stroke_width(1);
        // Labels closer than a line height to the previous one are left out
        // (the line is still drawn): short phases would overprint.
        let px_per_x = f64::from(WIDTH - legend_w - 130) / (x1 - x0);
        let mut last_label_px = f64::NEG_INFINITY;
        for (i, m) in fig.marks.iter().enumerate() {
            if i > 0 || m.x > x0 + 1e-9 * (x1 - x0) {
                chart
                    .draw_series(DashedLineSeries::new(
                        [(m.x, y0), (m.x, y1)],
                        5,
                        4,
                        mark_style,
                    ))
                    .map_err(e)?;
            }
            let px = (m.x - x0) * px_per_x;
            if k == 0 && px - last_label_px >= 18.0 {
                last_label_px = px;
                let font = (FAMILY, 14)
                    .into_font()
                    .transform(FontTransform::Rotate90)
                    .color(&RGBColor(70, 70, 70));
                // Rotated text lies left of its anchor: shift by a line height.
                let dx = 18.0 / px_per_x;
                chart
                    .draw_series(std::iter::once(Text::new(
                        m.label.clone(),
                        (m.x + dx, y1 - 0.01 * (y1 - y0)),
                        font,
                    )))
                    .map_err(e)?;
            }
        }
        for (y, _) in &panel.references {
            let y = plotted(panel, *y);
            if y.is_finite() {
                let style = REFERENCE.stroke_width(1);
                chart
                    .draw_series(DashedLineSeries::new([(x0, y), (x1, y)], 8, 5, style))
                    .map_err(e)?;
            }
        }
        for (i, s) in panel.series.iter().enumerate() {
            let c = colour(i);
            let style = c.stroke_width(2);
            let pts: Vec<(f64, f64)> = s
                .points
                .iter()
                .map(|q| (q.0, plotted(panel, q.1)))
                .collect();
            for seg in segments(&pts) {
                match s.style {
                    Style::Line | Style::LinePoints => {
                        if s.style == Style::LinePoints {
                            chart
                                .draw_series(seg.iter().map(|&p| Circle::new(p, 3, c.filled())))
                                .map_err(e)?;
                        }
                        chart
                            .draw_series(LineSeries::new(seg.iter().copied(), style))
                            .map_err(e)?;
                    }
                    Style::Crosses => {
                        chart
                            .draw_series(seg.iter().map(|&p| Cross::new(p, 5, style)))
                            .map_err(e)?;
                    }
                }
            }
        }
        if k == 0 {
            // Dots first, then labels above-right of them, each only where
            // it does not overprint an earlier label.
            let shown: Vec<(f64, f64, &String)> = fig
                .points
                .iter()
                .map(|(x, y, l)| (*x, plotted(panel, *y), l))
                .filter(|(x, y, _)| x.is_finite() && y.is_finite())
                .collect();
            chart
                .draw_series(
                    shown
                        .iter()
                        .map(|&(x, y, _)| Circle::new((x, y), 4, BLACK.filled())),
                )
                .map_err(e)?;
            let (sx, sy) = (
                f64::from(WIDTH) / (x1 - x0),
                f64::from(PANEL_HEIGHT - 60) / (y1 - y0),
            );
            let mut labelled_at: Vec<(f64, f64, f64)> = vec![];
            for &(x, y, label) in &shown {
                let (u, v) = ((x - x0) * sx, (y - y0) * sy);
                let width = 9.0 * label.chars().count() as f64;
                if labelled_at
                    .iter()
                    .any(|&(a, b, w)| u < a + w && a < u + width && (v - b).abs() < 18.0)
                {
                    continue;
                }
                labelled_at.push((u, v, width));
                chart
                    .draw_series(std::iter::once(Text::new(
                        label.clone(),
                        (x + 4.0 / sx, y + 20.0 / sy),
                        (FAMILY, 14).into_font().color(&RGBColor(40, 40, 40)),
                    )))
                    .map_err(e)?;
            }
        }
        if let Some(legend) = legend {
            for (i, (label, kind, c)) in entries.iter().enumerate() {
                let y = 30 + 26 * i as i32;
                match kind {
                    LegendKind::Line => legend
                        .draw(&PathElement::new(vec![(6, y), (36, y)], c.stroke_width(2)))
                        .map_err(e)?,
                    LegendKind::Dashed => {
                        for x in [6, 18, 30] {
                            legend
                                .draw(&PathElement::new(
                                    vec![(x, y), (x + 7, y)],
                                    c.stroke_width(1),
                                ))
                                .map_err(e)?
                        }
                    }
                    LegendKind::Cross => legend
                        .draw(&Cross::new((21, y), 5, c.stroke_width(2)))
                        .map_err(e)?,
                }
                legend
                    .draw(&Text::new(
                        label.clone(),
                        (44, y - 8),
                        (FAMILY, 15).into_font().color(&BLACK),
                    ))
                    .map_err(e)?;
            }
        }
    }
    root.present().map_err(e)?;
    Ok(())
}

/// Pixels for a legend column that fits its longest label (0 without one).
fn legend_width(entries: &[(String, LegendKind, RGBColor)]) -> u32 {
    match entries.iter().map(|e| e.0.chars().count()).max() {
        None => 0,
        Some(n) => (60 + 9 * n as u32).clamp(140, 420),
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum LegendKind {
    Line,
    Dashed,
    Cross,
}

/// A panel's legend: its references, then its labelled series.
fn legend_entries(panel: &Panel) -> Vec<(String, LegendKind, RGBColor)> {
    let refs = panel
        .references
        .iter()
        .map(|(_, l)| (l.clone(), LegendKind::Dashed, REFERENCE));
    let series = panel
        .series
        .iter()
        .enumerate()
        .filter(|(_, s)| !s.label.is_empty())
        .map(|(i, s)| {
            let kind = if s.style == Style::Crosses {
                LegendKind::Cross
            } else {
                LegendKind::Line
            };
            (s.label.clone(), kind, colour(i))
        });
    refs.chain(series).collect()
}

/// A tick label: plain for ordinary magnitudes, exponent form otherwise.
fn tick(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 || a < 1e-12 {
        "0".into()
    } else if !(1e-3..1e6).contains(&a) {
        format!("{v:.1e}")
    } else {
        let s = format!("{v:.4}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn non_finite_points_break_a_line() {
        let s = segments(&[(0.0, 1.0), (1.0, f64::NAN), (2.0, 2.0), (3.0, 3.0)]);
        assert_eq!(s, vec![vec![(0.0, 1.0)], vec![(2.0, 2.0), (3.0, 3.0)]]);
    }

    #[test]
    fn ranges_are_padded_and_never_empty() {
        assert_eq!(range([1.0, 3.0].into_iter(), 0.5), Some((0.0, 4.0)));
        assert_eq!(range([2.0, 2.0].into_iter(), 0.5), Some((1.9, 2.1)));
        assert_eq!(range([0.0].into_iter(), 0.5), Some((-1.0, 1.0)));
        assert_eq!(range([f64::NAN].into_iter(), 0.5), None);
    }

    #[test]
    fn ticks_read_as_numbers() {
        assert_eq!(tick(250.0), "250");
        assert_eq!(tick(0.25), "0.25");
        assert_eq!(tick(1.5e7), "1.5e7");
        assert_eq!(tick(-3e-16), "0");
    }
}
