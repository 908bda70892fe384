//! The config file: every stage's options in TOML, with a version field. Unknown keys are
//! refused with their name and place, so a typo never silently falls back to a default.

use std::path::Path;

use serde::{Deserialize, Serialize};
use thiserror::Error;

use super::options::PanelizeOptions;

/// The config file version this build reads and writes.
pub const CONFIG_VERSION: u32 = 1;

/// The file's layout: `version = 1` and a `[panelize]` table holding [`PanelizeOptions`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConfigFile {
    pub version: u32,
    #[serde(default)]
    pub panelize: PanelizeOptions,
}

/// Why a config file was refused.
#[derive(Debug, Error)]
pub enum ConfigError {
    #[error("{}: {source}", file.display())]
    Io { file: std::path::PathBuf, source: std::io::Error },
    #[error("{}: {message}", file.display())]
    Invalid { file: std::path::PathBuf, message: String },
}

/// Reads a config file.
///
/// # Errors
/// [`ConfigError`] naming the file: unreadable, not TOML, an unknown key (named, with its line),
/// a value of the wrong type, or a version this build does not read.
pub fn load_config(path: &Path) -> Result<PanelizeOptions, ConfigError> {
    let invalid = |message: String| ConfigError::Invalid { file: path.to_path_buf(), message };
    // (a regular file only: a FIFO named as the config would block)
    let bytes = crate::io::import::limits::read_file(path, None).map_err(|e| match e {
        crate::io::import::limits::FileError::Io(source) => ConfigError::Io { file: path.to_path_buf(), source },
        other => invalid(other.to_string()),
    })?;
    let text = String::from_utf8(bytes).map_err(|_| invalid("the file is not UTF-8 text".into()))?;
    parse_config(&text, path)
}

/// Reads a config file's `text`; `path` names it in errors.
///
/// # Errors
/// See [`load_config`].
pub fn parse_config(text: &str, path: &Path) -> Result<PanelizeOptions, ConfigError> {
    let invalid = |message: String| ConfigError::Invalid { file: path.to_path_buf(), message };
    let file: ConfigFile = toml::from_str(text).map_err(|e| {
        let place = e.span().map(|span| {
            let before = &text[..span.start.min(text.len())];
            let line = before.matches('\n').count() + 1;
            let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
            format!("line {line}, column {column}: ")
        });
        invalid(format!("{}{}", place.unwrap_or_default(), e.message()))
    })?;
    if file.version != CONFIG_VERSION {
        return Err(invalid(format!(
            "version {} is not supported (this tessera reads version {CONFIG_VERSION})",
            file.version
        )));
    }
    let mut options = file.panelize;
    // every value in its range, at once, with the line that sets it
    options.validate().map_err(|message| {
        let key = message.split(' ').next().unwrap_or_default();
        let name = key.rsplit('.').next().unwrap_or(key);
        let line = text.lines().position(|l| {
            let l = l.trim_start();
            l.strip_prefix(name).is_some_and(|rest| rest.trim_start().starts_with('='))
        });
        invalid(match line {
            Some(k) => format!("line {}: {message}", k + 1),
            None => message,
        })
    })?;
    // relaxation settings the file changes from the defaults are asked for, on every layout (as
    // on the command line), unless the file says otherwise (the printed defaults change nothing)
    let defaults = crate::optimise::RelaxOptions::default();
    let relax = &options.relax;
    let asked =
        relax.max_iterations != defaults.max_iterations || relax.rest_length_factor != defaults.rest_length_factor;
    if asked && options.relax_repeating_layouts.is_none() {
        options.relax_repeating_layouts = Some(true);
    }
    Ok(options)
}

/// The default config, commented, as `tessera config --print-default` prints it.
pub fn default_config_text() -> String {
    let file = ConfigFile { version: CONFIG_VERSION, panelize: PanelizeOptions::default() };
    let body = toml::to_string_pretty(&file).unwrap_or_default();
    let mut out = String::from(
        "# tessera config: every stage's options (mm, degrees). Use it with --config FILE on\n\
         # panelize, sweep and batch; options given on the command line override it.\n\
         # Unknown keys are refused. Options left out take these defaults.\n\
         #\n\
         # [panelize]            units, surface_index, method (release | congruence), layout\n\
         #                       (grid | lattice | delaunay | symmetric | quarter | wedge | kaleidoscope | chebyshev | sides | auto;\n\
         #                       unset: grid for the release, auto for congruence), symmetry_tolerance_mm, cut\n\
         #                       (none | auto), keep_topology, tolerance_mm,\n\
         #                       min_angle_deg and max_edge_factor (the panel shape limits every stage is held to),\n\
         #                       relax_repeating_layouts (relax the lattice, chebyshev, sides and symmetric layouts too; unset:\n\
         #                       only when [panelize.relax] changes max_iterations or rest_length_factor),\n\
         #                       heat_kink_max_deg and heat_deviation_max_mm (fixed tops of the heat maps' scales;\n\
         #                       unset: the run's largest kink, the deviation budget)\n\
         # [panelize.grid]       density (edge_length.mm or grid.u / grid.v), pattern, spacing\n\
         # [panelize.relax]      dynamic relaxation\n\
         # [panelize.release]    the paper's spring release\n\
         # [panelize.congruence] the congruence method (max_deviation_mm is the budget)\n\
         # [panelize.structure]  the structural check, when present (see --structure)\n\n",
    );
    out.push_str(&body);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_config_reads_back_as_the_defaults() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("c.toml");
        std::fs::write(&p, default_config_text()).unwrap();
        assert_eq!(load_config(&p).unwrap(), PanelizeOptions::default());
    }

    #[test]
    fn unknown_keys_and_versions_are_refused_by_name() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("c.toml");
        std::fs::write(&p, "version = 1\n[panelize.relax]\nmax_iteratons = 10\n").unwrap();
        let e = load_config(&p).unwrap_err().to_string();
        assert!(e.contains("c.toml") && e.contains("max_iteratons"), "{e}");
        std::fs::write(&p, "version = 2\n").unwrap();
        assert!(load_config(&p).unwrap_err().to_string().contains("version 2"));
        std::fs::write(&p, "version = 1\n[panelize]\ntolerance_mm = 0.5\nmethod = \"congruence\"\n").unwrap();
        let o = load_config(&p).unwrap();
        assert_eq!(o.tolerance_mm, 0.5);
        assert_eq!(o.method, crate::pipeline::Method::Congruence);
    }

    /// Issue 17, item 9: values out of range in the file are refused at once, by key and line, as
    /// their flags are (an 80 GB allocation for `variations = 10000000000`; NaN accepted).
    #[test]
    fn values_out_of_range_are_refused_by_key_and_line() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("c.toml");
        for (text, expected) in [
            (
                "version = 1\n[panelize.release]\nvariations = 10000000000\n",
                "line 3: release.variations must be between 1 and 1000",
            ),
            (
                "version = 1\n[panelize.relax]\ncorner_angle_deg = nan\n",
                "line 3: relax.corner_angle_deg must be between 0 and 180, got NaN",
            ),
            ("version = 1\n[panelize.relax]\nresidual_tolerance = nan\n", "relax.residual_tolerance must be >= 0"),
            ("version = 1\n[panelize.congruence]\nmax_types = 0\n", "congruence.max_types must be >= 1"),
            ("version = 1\n[panelize.congruence]\nradii = []\n", "congruence.radii must be at least one"),
        ] {
            std::fs::write(&p, text).unwrap();
            let e = load_config(&p).unwrap_err().to_string();
            assert!(e.contains("c.toml") && e.contains(expected), "{text}: {e}");
        }
    }

    /// Relaxation settings changed in the file ask for the repeating layouts to be relaxed too,
    /// as the flags do; the printed defaults and an explicit `false` do not.
    #[test]
    fn relaxation_changed_in_the_file_relaxes_every_layout() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("c.toml");
        let read = |text: &str| {
            std::fs::write(&p, text).unwrap();
            load_config(&p).unwrap().relax_repeating_layouts
        };
        assert_eq!(read(&default_config_text()), None);
        assert_eq!(read("version = 1\n[panelize.relax]\nmax_iterations = 40\n"), Some(true));
        assert_eq!(
            read("version = 1\n[panelize]\nrelax_repeating_layouts = false\n[panelize.relax]\nmax_iterations = 40\n"),
            Some(false)
        );
    }
}
