//! `Problem.solve` and `post_opt.Result`: the library's solve, its point
//! flown again and its result record (`SolveRecord`, what `solve --json`
//! prints), with the solved problem's TOML text.

use std::time::Instant;

use numpy::PyArray1;
use post_opt::nlp::SimNlp;
use post_opt::optim::{self, FdKind, Method, Settings};
use post_opt::report::record::{FinalState, SolveRecord};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::PyDict;

use crate::convert;
use crate::input_error;
use crate::run::Run;

/// The file's settings with the method and the keyword settings of a call
/// put in, checked as the file's are.
pub fn settings(
    nlp: &SimNlp,
    method: Option<&str>,
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<Settings> {
    let mut s = nlp.settings.clone();
    if let Some(name) = method {
        s.method = Method::from_name(name).ok_or_else(|| {
            let names: Vec<&str> = Method::ALL.iter().map(|m| m.name()).collect();
            input_error(format!(
                "unknown method '{name}' (one of {})",
                names.join(", ")
            ))
        })?;
    }
    for (k, v) in kwargs.into_iter().flat_map(|d| d.iter()) {
        let key: String = k.extract()?;
        let bad = |what: &str| input_error(format!("setting {key}: expected {what}"));
        match key.as_str() {
            "max_iterations" => s.max_iterations = v.extract().map_err(|_| bad("a count"))?,
            "fd_hessian_max_variables" => {
                s.fd_hessian_max_variables = v.extract().map_err(|_| bad("a count"))?
            }
            "optimality_tolerance" => {
                s.optimality_tolerance = v.extract().map_err(|_| bad("a number"))?
            }
            "max_step" => s.max_step = v.extract().map_err(|_| bad("a number"))?,
            "fd_step" => s.fd_step = v.extract().map_err(|_| bad("a number or None"))?,
            "fd" => {
                let name: String = v.extract().map_err(|_| bad("\"forward\" or \"central\""))?;
                s.fd = match name.as_str() {
                    "forward" => FdKind::Forward,
                    "central" => FdKind::Central,
                    _ => return Err(bad("\"forward\" or \"central\"")),
                };
            }
            _ => {
                return Err(input_error(format!(
                    "unknown setting '{key}' (max_iterations, optimality_tolerance, fd, fd_step, max_step, fd_hessian_max_variables)"
                )));
            }
        }
    }
    s.validate().map_err(input_error)?;
    Ok(s)
}

/// Solves as `post-opt solve` does (the history kept), flies the reported
/// point again (recorded when asked) and makes its record.
pub fn solve(nlp: SimNlp, settings: Settings, record: bool, source: String) -> SolveResult {
    let start = Instant::now();
    let sol = optim::solve(&nlp, &settings, &mut |_| {});
    let wall = start.elapsed().as_secs_f64();
    let flown = nlp.fly(&sol.x, record);
    let mut rec = SolveRecord::new(
        &nlp,
        &sol,
        settings.method,
        &flown,
        FinalState::All,
        true,
        wall,
    );
    // As `post-opt solve` notes them.
    if let Ok(run) = &flown.run {
        rec.notes.extend(nlp.ending_changes(run));
    }
    let solved_toml = nlp
        .solved_toml(&sol.x, sol.status.name())
        .map_err(|e| e.to_string());
    SolveResult {
        run: flown.run.ok().map(|r| (source, r)),
        run_view: PyOnceLock::new(),
        x: sol.x,
        solved_toml,
        record: rec,
    }
}

/// The result of :meth:`Problem.solve`: how it ended, the best point found,
/// the counts and history, and that point's run.
#[pyclass(module = "post_opt", name = "Result", frozen)]
pub struct SolveResult {
    record: SolveRecord,
    x: Vec<f64>,
    solved_toml: Result<String, String>,
    run: Option<(String, post_opt::Run)>,
    /// `run` as a `post_opt.Run`, made when first asked for.
    run_view: PyOnceLock<Option<Py<Run>>>,
}

#[pymethods]
impl SolveResult {
    /// ``"converged"``, ``"max_iterations"``, ``"infeasible"``,
    /// ``"line_search_failed"`` or ``"simulation_failed"``.
    #[getter]
    fn status(&self) -> &'static str {
        self.record.status.name()
    }

    /// Whether the solve converged.
    #[getter]
    fn converged(&self) -> bool {
        self.record.status == post_opt::report::record::ResultStatus::Converged
    }

    /// Why it ended, in words.
    #[getter]
    fn message(&self) -> &str {
        &self.record.message
    }

    /// The method that solved it.
    #[getter]
    fn method(&self) -> &str {
        &self.record.method
    }

    /// The objective at the reported point in its own sense and unit
    /// (targeting: the scaled change ½‖Δu‖²); ``None`` when not known.
    #[getter]
    fn objective(&self) -> Option<f64> {
        self.record.objective
    }

    /// The reported point (the best flown), one value per variable.
    #[getter]
    fn x<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.x)
    }

    /// Iterations taken.
    #[getter]
    fn iterations(&self) -> usize {
        self.record.iterations
    }

    /// Simulations used (the finite differences' included).
    #[getter]
    fn simulations(&self) -> usize {
        self.record.simulations
    }

    /// Largest constraint violation at the reported point, in tolerances.
    #[getter]
    fn max_constraint_violation(&self) -> f64 {
        self.record.max_constraint_violation
    }

    /// One dict per iteration: ``iteration``, ``objective``,
    /// ``max_violation``, ``optimality``, ``step``, ``simulations``.
    #[getter]
    fn history(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        convert::record(py, &self.record.history.clone().unwrap_or_default())
    }

    /// One dict per variable: ``name`` (its path), ``initial``, ``final``.
    #[getter]
    fn variables(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        convert::record(py, &self.record.variables)
    }

    /// One dict per constraint: ``name``, ``kind``, ``target``, ``value``,
    /// ``tolerance``.
    #[getter]
    fn constraints(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        convert::record(py, &self.record.constraints)
    }

    /// The end state at the reported point (as :attr:`Run.final`), or
    /// ``None`` when it could not be flown again.
    #[getter]
    #[pyo3(name = "final")]
    fn final_state(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        match self.run.as_ref().and_then(|(_, r)| r.final_state()) {
            Some(s) => convert::state(py, s),
            None => Ok(py.None()),
        }
    }

    /// The run at the reported point (its trajectory recorded unless
    /// ``solve(record=False)``), or ``None`` when it could not be flown again.
    #[getter]
    fn run(&self, py: Python<'_>) -> PyResult<Option<Py<Run>>> {
        let view = self.run_view.get_or_try_init(py, || {
            self.run
                .as_ref()
                .map(|(source, r)| Py::new(py, Run::new(source.clone(), r.clone())))
                .transpose()
        })?;
        Ok(view.as_ref().map(|r| r.clone_ref(py)))
    }

    /// The problem file with the solution put in, as TOML text (what
    /// ``solve --write-solved`` writes; comments are not kept).
    #[getter]
    fn solved_toml(&self) -> PyResult<String> {
        self.solved_toml.clone().map_err(input_error)
    }

    /// Wall-clock time of the solve, s.
    #[getter]
    fn wall_time_s(&self) -> f64 {
        self.record.wall_time_s
    }

    /// The whole record as ``solve --json`` prints it (``None`` for
    /// ``null``).
    fn to_dict(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        convert::record(py, &self.record)
    }

    fn __repr__(&self) -> String {
        format!(
            "<post_opt.Result {} ({}): objective {}, {} iterations, {} simulations>",
            self.record.status.name(),
            self.record.method,
            self.record
                .objective
                .map_or("None".to_string(), |f| format!("{f}")),
            self.record.iterations,
            self.record.simulations
        )
    }
}
