//! Figures of a Monte Carlo run: histograms of an output, the impact points
//! of the spent stages with their 3-σ ellipse, and one output against
//! another, one cross per sample (the samples that succeeded).

use super::{Figure, Panel, PlotError, Series, Style, batch_keys};
use crate::report::record::{CaseRecord, contiguous_longitudes};

/// Bins of a histogram: √n, between 5 and 60.
fn bins(n: usize) -> usize {
    ((n as f64).sqrt().round() as usize).clamp(5, 60)
}

/// The finite values of `key` over the samples that succeeded (a
/// longitude's made contiguous across ±180°, as the statistics take them).
fn values(lines: &[CaseRecord], key: &str) -> Vec<f64> {
    let mut xs: Vec<f64> = lines
        .iter()
        .filter(|l| l.result.status.succeeded())
        .filter_map(|l| l.value(key))
        .filter(|x| x.is_finite())
        .collect();
    contiguous_longitudes(key, &mut xs);
    xs
}

/// A histogram of `key`: counts per bin drawn as a step outline.
pub fn histogram(name: &str, lines: &[CaseRecord], key: &str) -> Result<Figure, PlotError> {
    let xs = values(lines, key);
    if xs.is_empty() {
        return Err(PlotError::Key {
            key: key.into(),
            known: batch_keys(lines),
        });
    }
    let lo = xs.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = xs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let k = bins(xs.len());
    // A constant output gets one bin around it.
    let width = if hi > lo {
        (hi - lo) / k as f64
    } else {
        lo.abs().max(1.0) * 1e-6
    };
    let mut counts = vec![0usize; k];
    for x in &xs {
        let i = (((x - lo) / width) as usize).min(k - 1);
        counts[i] += 1;
    }
    let mut pts = vec![(lo, 0.0)];
    for (i, c) in counts.iter().enumerate() {
        let (a, b) = (lo + i as f64 * width, lo + (i + 1) as f64 * width);
        pts.extend([(a, *c as f64), (b, *c as f64)]);
    }
    pts.push((lo + k as f64 * width, 0.0));
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let sigma =
        (xs.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0).max(1.0)).sqrt();
    Ok(Figure {
        title: format!(
            "{name}: {key}, {} samples (mean {mean:.6}, sigma {sigma:.4})",
            xs.len()
        ),
        x_label: key.into(),
        panels: vec![Panel {
            y_label: "samples".into(),
            series: vec![Series::line("", pts)],
            ..Panel::default()
        }],
        marks: vec![],
        points: vec![],
    })
}

/// `y` against `x`, a cross per sample.
pub fn scatter(name: &str, lines: &[CaseRecord], x: &str, y: &str) -> Result<Figure, PlotError> {
    let (mut xs, mut ys): (Vec<f64>, Vec<f64>) = lines
        .iter()
        .filter(|l| l.result.status.succeeded())
        .filter_map(|l| Some((l.value(x)?, l.value(y)?)))
        .filter(|(a, b)| a.is_finite() && b.is_finite())
        .unzip();
    contiguous_longitudes(x, &mut xs);
    contiguous_longitudes(y, &mut ys);
    let pts: Vec<(f64, f64)> = xs.into_iter().zip(ys).collect();
    if pts.is_empty() {
        for key in [x, y] {
            if values(lines, key).is_empty() {
                return Err(PlotError::Key {
                    key: key.into(),
                    known: batch_keys(lines),
                });
            }
        }
    }
    Ok(Figure {
        title: format!("{name}: {y} against {x}, {} samples", pts.len()),
        x_label: x.into(),
        panels: vec![Panel {
            y_label: y.into(),
            series: vec![Series {
                label: "samples".into(),
                points: pts,
                style: Style::Crosses,
            }],
            ..Panel::default()
        }],
        marks: vec![],
        points: vec![],
    })
}

/// The ellipse of Mahalanobis distance 3 about the mean of `pts` (their
/// sample covariance), as a closed line; None for fewer than 3 points or
/// a degenerate spread.
pub fn ellipse_3_sigma(pts: &[(f64, f64)]) -> Option<Vec<(f64, f64)>> {
    if pts.len() < 3 {
        return None;
    }
    let n = pts.len() as f64;
    let (mx, my) = pts
        .iter()
        .fold((0.0, 0.0), |a, p| (a.0 + p.0 / n, a.1 + p.1 / n));
    let (mut sxx, mut syy, mut sxy) = (0.0, 0.0, 0.0);
    for (x, y) in pts {
        sxx += (x - mx) * (x - mx) / (n - 1.0);
        syy += (y - my) * (y - my) / (n - 1.0);
        sxy += (x - mx) * (y - my) / (n - 1.0);
    }
    // Cholesky of the covariance: the unit circle's image is its 1-σ ellipse.
    if sxx.is_nan() || sxx <= 0.0 {
        return None;
    }
    let l11 = sxx.sqrt();
    let l21 = sxy / l11;
    let l22 = (syy - l21 * l21).max(0.0).sqrt();
    Some(
        (0..=96)
            .map(|i| {
                let t = std::f64::consts::TAU * i as f64 / 96.0;
                let (u, v) = (3.0 * t.cos(), 3.0 * t.sin());
                (mx + l11 * u, my + l21 * u + l22 * v)
            })
            .collect(),
    )
}

/// The impact points of the end of phase `phase` (longitude, latitude)
/// with their 3-σ ellipse.
pub fn impact_points(name: &str, lines: &[CaseRecord], phase: &str) -> Result<Figure, PlotError> {
    let (x, y) = (
        format!("phase.{phase}.impact_longitude_deg"),
        format!("phase.{phase}.impact_latitude_deg"),
    );
    let mut fig = scatter(name, lines, &x, &y)?;
    let pts = fig.panels[0].series[0].points.clone();
    fig.title = format!(
        "{name}: impact points at the end of {phase}, {} samples",
        pts.len()
    );
    if let Some(e) = ellipse_3_sigma(&pts) {
        fig.panels[0]
            .series
            .push(Series::line("3-sigma ellipse", e));
    }
    Ok(fig)
}

/// The phases whose end is where a spent stage falls (the last phase of a
/// vehicle before another's), with an impact point in some sample.
pub fn spent_stage_phases(lines: &[CaseRecord]) -> Vec<String> {
    let Some(first) = lines.iter().find(|l| l.result.status.succeeded()) else {
        return Vec::new();
    };
    let ends = &first.result.phase_ends;
    ends.iter()
        .zip(ends.iter().skip(1))
        .filter(|(p, q)| p.vehicle != q.vehicle)
        .map(|(p, _)| p.name.clone())
        .filter(|p| values(lines, &format!("phase.{p}.impact_latitude_deg")).len() >= 3)
        .collect()
}

/// The figures of a Monte Carlo output: a histogram of `y`, `y` against
/// `x` when given, and each spent stage's impact points.
pub fn monte_carlo_figures(
    name: &str,
    lines: &[CaseRecord],
    x: Option<&str>,
    y: &str,
) -> Result<Vec<(String, Figure)>, PlotError> {
    let slug = |k: &str| k.replace(['.', '/', ' ', '[', ']', '='], "_");
    // Targeting files have no objective: the burnout speed then.
    let y = if y == "objective" && values(lines, y).is_empty() {
        "final.velocity_inertial_norm_mps"
    } else {
        y
    };
    let mut figs = vec![(
        format!("mc_histogram_{}", slug(y)),
        histogram(name, lines, y)?,
    )];
    if let Some(x) = x {
        figs.push((
            format!("mc_scatter_{}_{}", slug(x), slug(y)),
            scatter(name, lines, x, y)?,
        ));
    }
    for p in spent_stage_phases(lines) {
        figs.push((
            format!("mc_impact_{}", slug(&p)),
            impact_points(name, lines, &p)?,
        ));
    }
    Ok(figs)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_3_sigma_ellipse_of_a_diagonal_spread_has_3_sigma_semi_axes() {
        let pts = [(1.0, 0.0), (-1.0, 0.0), (0.0, 2.0), (0.0, -2.0)];
        let e = ellipse_3_sigma(&pts).unwrap();
        let (sx, sy) = ((2.0f64 / 3.0).sqrt(), (8.0f64 / 3.0).sqrt());
        let xmax = e.iter().map(|p| p.0).fold(f64::MIN, f64::max);
        let ymax = e.iter().map(|p| p.1).fold(f64::MIN, f64::max);
        assert!((xmax - 3.0 * sx).abs() < 1e-9 && (ymax - 3.0 * sy).abs() < 1e-2);
    }
}
