//! The statistics of a Monte Carlo run: for each output, over the samples
//! that succeeded (converged, or flown to their end), the mean, σ, extremes
//! and the 0.135 / 50 / 99.865 % percentiles (±3σ of a normal), with the
//! count of each status. Computed from the lines in case order, so one
//! machine, any thread count and merged shards give the same bits.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::report::record::{contiguous_longitudes, nullable};
use serde::{Deserialize, Serialize};

use super::lines::CaseLine;
use crate::problem::error::InputError;
use crate::report::json_number;

/// The percentiles reported, as fractions: ±3σ of a normal and the median.
pub const PERCENTILES: [f64; 3] = [0.00135, 0.5, 0.99865];

/// One output's statistics.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OutputStats {
    /// The output's key (as `plot --y` takes it).
    pub key: String,
    /// Samples that gave it a finite value.
    pub count: usize,
    /// Mean.
    #[serde(with = "nullable")]
    pub mean: f64,
    /// Sample standard deviation (n − 1).
    #[serde(with = "nullable")]
    pub sigma: f64,
    /// Smallest value.
    #[serde(with = "nullable")]
    pub min: f64,
    /// Largest value.
    #[serde(with = "nullable")]
    pub max: f64,
    /// The 0.135 % percentile (−3σ of a normal).
    #[serde(with = "nullable")]
    pub p0_135: f64,
    /// The median.
    #[serde(with = "nullable")]
    pub p50: f64,
    /// The 99.865 % percentile (+3σ of a normal).
    #[serde(with = "nullable")]
    pub p99_865: f64,
}

/// The summary of a Monte Carlo run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MonteCarloSummary {
    /// The batch fingerprint.
    pub batch: String,
    /// `simulate` or `solve`.
    pub mode: String,
    /// The seed.
    pub seed: u64,
    /// Samples summarized.
    pub samples: usize,
    /// Samples that converged (solve) or flew to their end (simulate).
    pub succeeded: usize,
    /// The others.
    pub failed: usize,
    /// Samples by status.
    pub statuses: BTreeMap<String, usize>,
    /// Each output's statistics, over the samples that succeeded.
    pub outputs: Vec<OutputStats>,
    /// Outputs that no sample has, each with the closest one that some
    /// sample has (said under the table, not written to the file).
    #[serde(skip)]
    pub unread: Vec<(String, String)>,
}

/// The percentile `p` (a fraction) of sorted values: linear between the
/// order statistics at (n − 1)·p (numpy's default).
pub fn percentile(sorted: &[f64], p: f64) -> f64 {
    match sorted.len() {
        0 => f64::NAN,
        1 => sorted[0],
        n => {
            let h = (n - 1) as f64 * p;
            let lo = (h.floor() as usize).min(n - 1);
            let hi = (lo + 1).min(n - 1);
            sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
        }
    }
}

impl OutputStats {
    /// The statistics of `values` (in case order; the non-finite left out).
    pub fn of(key: &str, values: &[f64]) -> OutputStats {
        let mut xs: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
        let n = xs.len();
        // Summed in case order (before sorting): the order fixes the bits.
        let mean = if n == 0 {
            f64::NAN
        } else {
            xs.iter().sum::<f64>() / n as f64
        };
        let sigma = if n < 2 {
            f64::NAN
        } else {
            (xs.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1) as f64).sqrt()
        };
        xs.sort_by(f64::total_cmp);
        OutputStats {
            key: key.to_string(),
            count: n,
            mean,
            sigma,
            min: xs.first().copied().unwrap_or(f64::NAN),
            max: xs.last().copied().unwrap_or(f64::NAN),
            p0_135: percentile(&xs, PERCENTILES[0]),
            p50: percentile(&xs, PERCENTILES[1]),
            p99_865: percentile(&xs, PERCENTILES[2]),
        }
    }
}

/// The outputs summarized by default: the dispersed inputs, the objective,
/// each constraint's value, the final altitude, speed, flight-path angle
/// and inclination, and the impact points of the spent stages (the end of
/// each vehicle's last phase before another's) and of the flight's end,
/// where a sample has one.
pub fn default_outputs(lines: &[&CaseLine]) -> Vec<String> {
    let ok: Vec<&CaseLine> = lines
        .iter()
        .copied()
        .filter(|l| l.record.result.status.succeeded())
        .collect();
    let mut keys: Vec<String> = Vec::new();
    if let Some(first) = lines.first() {
        keys.extend(first.record.inputs.0.iter().map(|(k, _)| k.clone()));
    }
    let Some(first) = ok.first() else {
        return keys;
    };
    let r = &first.record.result;
    if r.objective.is_some() {
        keys.push("objective".into());
    }
    keys.extend(r.constraints.iter().map(|c| c.name.clone()));
    keys.extend(
        [
            "final.altitude_m",
            "final.velocity_inertial_norm_mps",
            "final.flight_path_angle_inertial_deg",
            "final.inclination_deg",
        ]
        .map(String::from),
    );
    let n = r.phase_ends.len();
    for (i, p) in r.phase_ends.iter().enumerate() {
        let spent = r
            .phase_ends
            .get(i + 1)
            .is_some_and(|q| q.vehicle != p.vehicle);
        if !spent && i + 1 != n {
            continue;
        }
        for k in [
            "impact_latitude_deg",
            "impact_longitude_deg",
            "impact_downrange_m",
        ] {
            let key = format!("phase.{}.{k}", p.name);
            // A phase that ends in orbit has no impact point in any sample.
            if ok
                .iter()
                .any(|l| l.record.value(&key).is_some_and(f64::is_finite))
            {
                keys.push(key);
            }
        }
    }
    keys
}

/// The summary of Monte Carlo lines (sorted by case). None when they are
/// not of a Monte Carlo run.
pub fn summarize(lines: &[&CaseLine]) -> Option<MonteCarloSummary> {
    let first = lines.first()?;
    let mc = first.record.monte_carlo.as_ref()?;
    let outputs = if mc.outputs.is_empty() {
        default_outputs(lines)
    } else {
        mc.outputs.clone()
    };
    let ok: Vec<&CaseLine> = lines
        .iter()
        .copied()
        .filter(|l| l.record.result.status.succeeded())
        .collect();
    let mut statuses = BTreeMap::new();
    for l in lines {
        *statuses
            .entry(l.record.result.status.name().to_string())
            .or_insert(0) += 1;
    }
    let stats = outputs
        .iter()
        .map(|k| {
            let mut values: Vec<f64> = ok
                .iter()
                .map(|l| l.record.value(k).unwrap_or(f64::NAN))
                .collect();
            contiguous_longitudes(k, &mut values);
            OutputStats::of(k, &values)
        })
        .collect();
    let mut known = default_outputs(lines);
    if let Some(f) = ok
        .first()
        .and_then(|l| l.record.result.final_state.as_ref())
    {
        known.extend(f.keys().map(|k| format!("final.{k}")));
    }
    let unread = outputs
        .iter()
        .filter(|k| lines.iter().all(|l| l.record.value(k).is_none()))
        .map(|k| {
            let hint = crate::problem::error::did_you_mean(k, known.iter().map(String::as_str));
            (k.clone(), hint)
        })
        .collect();
    Some(MonteCarloSummary {
        unread,
        batch: first.record.batch.clone(),
        mode: mc.mode.clone(),
        seed: mc.seed,
        samples: lines.len(),
        succeeded: ok.len(),
        failed: lines.len() - ok.len(),
        statuses,
        outputs: stats,
    })
}

/// Where the summary of the output `out` goes: `OUT.jsonl` → `OUT.summary.json`.
pub fn summary_path(out: &Path) -> PathBuf {
    let stem = match out.extension() {
        Some(e) if e == "jsonl" => out.with_extension(""),
        _ => out.to_path_buf(),
    };
    let mut p = stem.into_os_string();
    p.push(".summary.json");
    PathBuf::from(p)
}

impl MonteCarloSummary {
    /// The summary as a JSON document (pretty, newline at the end).
    pub fn to_json(&self) -> String {
        let mut s = serde_json::to_string_pretty(self).unwrap_or_default();
        s.push('\n');
        s
    }

    /// Writes the JSON document to `path`.
    pub fn write(&self, path: &Path) -> Result<(), InputError> {
        std::fs::write(path, self.to_json()).map_err(|e| InputError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })
    }

    /// The summary as a table, for the terminal.
    pub fn table(&self) -> String {
        let statuses: Vec<String> = self
            .statuses
            .iter()
            .map(|(k, v)| format!("{v} {k}"))
            .collect();
        let mut s = format!(
            "monte carlo ({}, seed {}): {} samples: {} succeeded, {} failed ({})\n",
            self.mode,
            self.seed,
            self.samples,
            self.succeeded,
            self.failed,
            statuses.join(", ")
        );
        let width = self
            .outputs
            .iter()
            .map(|o| o.key.len())
            .max()
            .unwrap_or(6)
            .max(6);
        s += &format!(
            "{:<width$} {:>6} {:>15} {:>13} {:>15} {:>15} {:>15} {:>15} {:>15}\n",
            "output", "n", "mean", "sigma", "min", "p0.135", "p50", "p99.865", "max"
        );
        let num = |x: f64| match json_number(x) {
            serde_json::Value::Null => "-".to_string(),
            _ => format!("{x:.6e}"),
        };
        for o in &self.outputs {
            s += &format!(
                "{:<width$} {:>6} {:>15} {:>13} {:>15} {:>15} {:>15} {:>15} {:>15}\n",
                o.key,
                o.count,
                num(o.mean),
                num(o.sigma),
                num(o.min),
                num(o.p0_135),
                num(o.p50),
                num(o.p99_865),
                num(o.max)
            );
        }
        for (k, hint) in &self.unread {
            s += &format!("warning: no sample has an output '{k}'{hint}\n");
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statistics_of_a_small_set_are_the_hand_computed_ones() {
        let s = OutputStats::of("x", &[4.0, 1.0, f64::NAN, 3.0, 2.0]);
        assert_eq!(s.count, 4);
        assert_eq!(s.mean, 2.5);
        assert!((s.sigma - (5.0f64 / 3.0).sqrt()).abs() < 1e-15);
        assert_eq!((s.min, s.max, s.p50), (1.0, 4.0, 2.5));
        assert!((s.p0_135 - (1.0 + 3.0 * 0.00135)).abs() < 1e-15);
        assert!((s.p99_865 - (3.0 + 3.0 * 0.99865 - 2.0)).abs() < 1e-12);
        assert_eq!(
            summary_path(Path::new("a/mc.jsonl")),
            Path::new("a/mc.summary.json")
        );
    }

    #[test]
    fn longitudes_across_the_antimeridian_are_one_spread() {
        // Impacts at 179.8, -179.9, 179.9 and -179.8: 0.2° apart at most.
        let mut xs = vec![179.8, -179.9, f64::NAN, 179.9, -179.8];
        contiguous_longitudes("phase.boost.impact_longitude_deg", &mut xs);
        let s = OutputStats::of("phase.boost.impact_longitude_deg", &xs);
        assert_eq!(s.count, 4);
        assert!((s.mean - 180.0).abs() < 1e-12, "{}", s.mean);
        assert!((s.min - 179.8).abs() < 1e-12 && (s.max - 180.2).abs() < 1e-12);
        assert!(s.sigma < 0.2, "{}", s.sigma);
        // A latitude (or any other key) is left as it is.
        let mut ys = vec![179.8, -179.9];
        contiguous_longitudes("final.latitude_deg", &mut ys);
        assert_eq!(ys, [179.8, -179.9]);
        // A launch longitude given as 279.4 stays there.
        let mut zs = vec![279.4, 279.5, 279.3, -80.61];
        contiguous_longitudes("launch.longitude_deg", &mut zs);
        assert_eq!(zs, [279.4, 279.5, 279.3, 279.39]);
        // Values within ±180° of the first keep their bits.
        let mut ws = vec![-80.61, -80.6, 99.0, -179.9];
        contiguous_longitudes("final.longitude_deg", &mut ws);
        assert_eq!(ws, [-80.61, -80.6, 99.0, -179.9]);
    }
}
