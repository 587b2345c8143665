//! Keyword arguments as a command's flags: `q_min=[-1, -2]` is
//! `--q-min=-1,-2`, `max_lag=0.5` is `--max-lag=0.5`, `urdf=Path(...)` is
//! `--urdf=...`. The command line is then parsed by the command's own clap
//! definitions, so that a value means in Python what it means on the
//! command line, and is refused alike. A keyword that is not a flag is a
//! `TypeError` naming it; a refused value an `ArgumentError` (a
//! `ValueError`) naming the keyword.

use std::ffi::OsString;

use clap::{Args, CommandFactory, FromArgMatches};
use puma_analyze::cli::{Cli, Command};
use puma_analyze::commands::RunArgs;
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyList, PyTuple};

use crate::errors;

/// The keywords that `RunArgs` takes (its long flags, `-` as `_`), and
/// whether each is a switch.
pub fn run_flags() -> Vec<(String, bool)> {
    RunArgs::augment_args(clap::Command::new("flags"))
        .get_arguments()
        .filter_map(|a| {
            let long = a.get_long()?;
            let switch = matches!(a.get_action(), clap::ArgAction::SetTrue);
            Some((long.replace('-', "_"), switch))
        })
        .collect()
}

/// One value as text (`os.fspath` for paths, `str` for the rest).
fn text(v: &Bound<'_, PyAny>) -> PyResult<String> {
    let py = v.py();
    if let Ok(s) = v.extract::<String>() {
        return Ok(s);
    }
    if v.hasattr("__fspath__")? {
        let p = py.import("os")?.getattr("fspath")?.call1((v,))?;
        return Ok(p.str()?.to_string());
    }
    Ok(v.str()?.to_string())
}

/// `kwargs` as flags of a command whose flags are `allowed` (of
/// [`run_flags`] form), for `function`'s messages.
pub fn argv(
    function: &str,
    kwargs: Option<&Bound<'_, PyDict>>,
    allowed: &[(String, bool)],
) -> PyResult<Vec<OsString>> {
    let mut out = Vec::new();
    let Some(kwargs) = kwargs else {
        return Ok(out);
    };
    for (k, v) in kwargs.iter() {
        let name: String = k.extract()?;
        let Some((_, switch)) = allowed.iter().find(|(n, _)| *n == name) else {
            let names: Vec<&str> = allowed.iter().map(|(n, _)| n.as_str()).collect();
            return Err(PyTypeError::new_err(format!(
                "{function}() got an unexpected keyword argument '{name}'; it takes: {}",
                names.join(", ")
            )));
        };
        if v.is_none() {
            continue;
        }
        let flag = format!("--{}", name.replace('_', "-"));
        if *switch {
            let Ok(b) = v.cast::<PyBool>() else {
                return Err(PyTypeError::new_err(format!(
                    "{function}(): {name} must be True or False"
                )));
            };
            if b.is_true() {
                out.push(flag.into());
            }
            continue;
        }
        if v.is_instance_of::<PyBool>() {
            return Err(PyTypeError::new_err(format!(
                "{function}(): {name} takes a value, not True or False"
            )));
        }
        let value = if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
            let items: Vec<String> = v.try_iter()?.map(|i| text(&i?)).collect::<PyResult<_>>()?;
            items.join(",")
        } else {
            text(&v)?
        };
        out.push(format!("{flag}={value}").into());
    }
    Ok(out)
}

/// Parses `puma-analyze ARGS` (the `args` of a subcommand); a refused
/// value is an `ArgumentError` naming the keyword of `kwargs` it came from.
pub fn parse(
    py: Python<'_>,
    args: Vec<OsString>,
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<Command> {
    let mut full: Vec<OsString> = vec!["puma-analyze".into(), "--quiet".into()];
    full.extend(args);
    let matches = Cli::command().try_get_matches_from(full);
    let parsed = matches.and_then(|m| Cli::from_arg_matches(&m));
    match parsed {
        Ok(cli) => Ok(cli.command),
        Err(e) => {
            let rendered = e.render().to_string();
            let line = rendered
                .lines()
                .next()
                .unwrap_or_default()
                .trim_start_matches("error: ")
                .to_string();
            let name = kwargs
                .into_iter()
                .flat_map(|k| k.keys())
                .filter_map(|k| k.extract::<String>().ok())
                .find(|k| line.contains(&format!("--{}", k.replace('_', "-"))))
                .unwrap_or_else(|| "arguments".into());
            Err(errors::argument(py, &name, line))
        }
    }
}
