//! `tessera batch`: many inputs, each into its own folder, in parallel; one failing input never
//! stops the others. `--shard K/N` takes every N-th input from K (so a job array spreads a batch
//! over machines); `--merge` joins the shards' summaries.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::args::{BatchArgs, Given};
use super::commands::{create_dir, refuse_overwriting_input, resolve_options, write_outputs};
use super::progress::JobBar;
use super::CliError;
use crate::io::export::atomic::write_atomic;
use crate::io::export::staged::prepare as prepare_output;
use crate::pipeline::input::extension;
use crate::pipeline::{load_design, panelize, InputInfo, PanelizeOptions, Progress};

/// Exit code: some inputs of a batch failed (the others were done).
pub const EXIT_SOME_FAILED: u8 = 3;

/// One row of the batch summary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SummaryRow {
    pub input: String,
    pub surface: usize,
    pub output: String,
    pub status: String,
    pub error: String,
    /// The run's numbers (none for a failed row: blank in summary.csv, null in summary.json).
    pub panels: Option<usize>,
    pub types_before: Option<usize>,
    pub types_after: Option<usize>,
    pub max_deviation_mm: Option<f64>,
    pub seconds: f64,
}

impl SummaryRow {
    /// A row for an input that failed.
    fn failed(input: &str, surface: usize, output: &str, error: String, seconds: f64) -> Self {
        Self {
            input: input.to_string(),
            surface,
            output: output.to_string(),
            status: "failed".into(),
            error,
            panels: None,
            types_before: None,
            types_after: None,
            max_deviation_mm: None,
            seconds,
        }
    }
}

/// The inputs of a batch: the files found, and the paths or patterns that found none (each a
/// failed row of the summary, not the end of the batch).
#[derive(Debug, Default)]
pub struct Inputs {
    pub files: Vec<PathBuf>,
    pub missing: Vec<(String, String)>,
}

const READABLE: [&str; 5] = ["json", "obj", "ply", "gltf", "glb"];

/// Files, folders (searched recursively for inputs tessera reads, links to folders not followed)
/// and glob patterns, in a stable order without repeats; a path that does not exist and a
/// pattern that matches no file are listed as missing.
///
/// # Errors
/// [`CliError::Usage`] for a folder that cannot be read or a malformed pattern.
pub fn expand_inputs(inputs: &[PathBuf]) -> Result<Inputs, CliError> {
    let mut out = Inputs::default();
    for input in inputs {
        let text = input.to_string_lossy();
        if input.is_file() {
            out.files.push(input.clone());
        } else if input.is_dir() {
            let mut stack = vec![input.clone()];
            while let Some(d) = stack.pop() {
                let entries = std::fs::read_dir(&d).map_err(|e| CliError::Usage(format!("{}: {e}", d.display())))?;
                for e in entries {
                    let e = e.map_err(|e| CliError::Usage(format!("{}: {e}", d.display())))?;
                    let p = e.path();
                    // a link to a folder is not followed: `ln -s . d/x` would make the walk
                    // endless (and one link repeats every file below it)
                    let link =
                        e.file_type().map_err(|e| CliError::Usage(format!("{}: {e}", p.display())))?.is_symlink();
                    if p.is_dir() {
                        if !link {
                            stack.push(p);
                        }
                    } else if READABLE.contains(&extension(&p).as_str()) {
                        out.files.push(p);
                    }
                }
            }
        } else if text.contains(['*', '?', '[']) {
            let paths = glob::glob(&text).map_err(|e| CliError::Usage(format!("pattern '{text}': {e}")))?;
            let mut any = false;
            for p in paths.flatten() {
                if p.is_file() {
                    out.files.push(p);
                    any = true;
                }
            }
            if !any {
                out.missing.push((text.into_owned(), "the pattern matches no file".into()));
            }
        } else {
            out.missing.push((text.into_owned(), "no such file or folder".into()));
        }
    }
    out.files.sort();
    out.files.dedup();
    Ok(out)
}

/// Parses `K/N` (0 ≤ K < N).
///
/// # Errors
/// A message for anything else.
pub fn parse_shard(s: &str) -> Result<(usize, usize), String> {
    let (k, n) = s.split_once('/').ok_or_else(|| format!("'{s}' is not a shard like 0/4"))?;
    let (k, n) = (
        k.trim().parse::<usize>().map_err(|_| format!("'{k}' is not a number"))?,
        n.trim().parse::<usize>().map_err(|_| format!("'{n}' is not a number"))?,
    );
    if n == 0 || k >= n {
        return Err(format!("shard {k}/{n}: K must be below N (shards 0/{n} .. {}/{n})", n.saturating_sub(1)));
    }
    Ok((k, n))
}

/// Output folder names: the file stem, made unique by a numeric suffix in input order.
fn folder_names(inputs: &[PathBuf]) -> Vec<String> {
    let mut used = std::collections::HashSet::new();
    inputs
        .iter()
        .map(|p| {
            let stem =
                p.file_name().map(|s| s.to_string_lossy().replace(['.', ' '], "_")).unwrap_or_else(|| "input".into());
            let mut name = stem.clone();
            let mut k = 2;
            while !used.insert(name.clone()) {
                name = format!("{stem}-{k}");
                k += 1;
            }
            name
        })
        .collect()
}

/// Runs one input (every surface of a multi-surface file, or the one asked for).
fn run_one(
    path: &Path,
    dir: &Path,
    options: &PanelizeOptions,
    args: &BatchArgs,
    progress: &mut dyn Progress,
) -> Vec<SummaryRow> {
    let t = Instant::now();
    let failed = |surface: usize, output: &Path, e: String, t: Instant| {
        SummaryRow::failed(
            &path.display().to_string(),
            surface,
            &output.display().to_string(),
            e,
            t.elapsed().as_secs_f64(),
        )
    };
    if let Err(e) = refuse_overwriting_input(path, dir) {
        return vec![failed(options.surface_index, dir, e.to_string(), t)];
    }
    let first = match load_design(path, options.units, options.surface_index, options.cut) {
        Ok(d) => d,
        Err(e) => return vec![failed(options.surface_index, dir, e.to_string(), t)],
    };
    let count = first.surface_count();
    let indices: Vec<usize> =
        if args.stages.surface.is_some() || count == 1 { vec![options.surface_index] } else { (0..count).collect() };
    let mut rows = Vec::new();
    let mut first = Some(first);
    for k in indices {
        let t = Instant::now();
        let out = if count > 1 && args.stages.surface.is_none() {
            dir.join(format!("surface-{k}"))
        } else {
            dir.to_path_buf()
        };
        let design = match first.take().filter(|_| k == options.surface_index) {
            Some(d) => d,
            None => match load_design(path, options.units, k, options.cut) {
                Ok(d) => d,
                Err(e) => {
                    rows.push(failed(k, &out, e.to_string(), t));
                    continue;
                }
            },
        };
        let info = InputInfo {
            path: path.display().to_string(),
            format: design.format().to_string(),
            surface: design.name().to_string(),
            units: "mm".into(),
        };
        let result = prepare_output(&out)
            .and_then(|()| panelize(&design, &info, options, progress).map_err(|e| e.to_string()))
            .and_then(|r| write_outputs(r, &out, &args.outputs).map_err(|e| e.to_string()));
        rows.push(match result {
            Ok(report) => SummaryRow {
                input: path.display().to_string(),
                surface: k,
                output: out.display().to_string(),
                status: "ok".into(),
                error: String::new(),
                panels: Some(report.panels),
                types_before: Some(report.panel_types_before),
                types_after: Some(report.panel_types_after),
                max_deviation_mm: Some(report.deviation_mm.max),
                seconds: t.elapsed().as_secs_f64(),
            },
            Err(e) => failed(k, &out, e, t),
        });
    }
    rows
}

/// `tessera batch`.
pub fn batch_command(args: &BatchArgs, given: &Given) -> Result<u8, CliError> {
    if !args.merge.is_empty() {
        return merge(args);
    }
    let options = resolve_options(&args.stages, given, args.tolerance, args.variations)?;
    if args.inputs.is_empty() {
        return Err(CliError::Usage("give at least one input file, folder or pattern".into()));
    }
    let Inputs { files: mut inputs, mut missing } = expand_inputs(&args.inputs)?;
    let names_all = folder_names(&inputs);
    let mut names = names_all.clone();
    if let Some((k, n)) = args.shard {
        let keep: Vec<usize> = (0..inputs.len()).filter(|i| i % n == k).collect();
        inputs = keep.iter().map(|&i| inputs[i].clone()).collect();
        names = keep.iter().map(|&i| names_all[i].clone()).collect();
        // the missing inputs are reported once, by the first shard
        if k != 0 {
            missing.clear();
        }
    }
    create_dir(&args.output)?;
    let jobs = args.jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())).max(1);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| CliError::Internal(format!("thread pool: {e}")))?;
    // an overall bar and, under it, one bar per running input showing its stage
    let multi = if std::io::stderr().is_terminal() {
        MultiProgress::new()
    } else {
        MultiProgress::with_draw_target(ProgressDrawTarget::hidden())
    };
    let bar = multi.add(ProgressBar::new(inputs.len() as u64));
    bar.set_style(
        ProgressStyle::with_template("{prefix:>10} [{bar:30}] {pos}/{len} {elapsed} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar.set_prefix("batch");
    let started = Instant::now();
    let rows: Vec<SummaryRow> = pool.install(|| {
        inputs
            .par_iter()
            .zip(&names)
            .flat_map_iter(|(path, name)| {
                let dir = args.output.join(name);
                let mut job = JobBar::new(&multi, name);
                let rows = run_one(path, &dir, &options, args, &mut job);
                job.done(&multi);
                bar.inc(1);
                bar.set_message(name.clone());
                rows
            })
            .collect()
    });
    bar.finish_and_clear();
    let mut rows: Vec<SummaryRow> = rows;
    rows.extend(missing.into_iter().map(|(input, error)| SummaryRow::failed(&input, 0, "", error, 0.0)));
    finish(args, &rows, started.elapsed().as_secs_f64())
}

/// Writes the summary files, prints the table (and the summary as JSON with `--json`), and gives
/// the exit code.
fn finish(args: &BatchArgs, rows: &[SummaryRow], seconds: f64) -> Result<u8, CliError> {
    write_summary(&args.output, rows)?;
    print_table(rows, seconds);
    if args.json {
        let json = serde_json::to_string_pretty(rows).map_err(|e| CliError::Internal(e.to_string()))?;
        println!("{json}");
    }
    Ok(if rows.iter().all(|r| r.status == "ok") { 0 } else { EXIT_SOME_FAILED })
}

fn write_summary(dir: &Path, rows: &[SummaryRow]) -> Result<(), CliError> {
    let out = |e: crate::io::export::WriteError| CliError::Output(e.to_string());
    write_atomic(&dir.join("summary.csv"), |w| {
        writeln!(w, "input,surface,output,status,panels,types_before,types_after,max_deviation_mm,seconds,error")?;
        for r in rows {
            writeln!(
                w,
                "{},{},{},{},{},{},{},{},{:.3},{}",
                csv_field(&r.input),
                r.surface,
                csv_field(&r.output),
                r.status,
                blank(r.panels),
                blank(r.types_before),
                blank(r.types_after),
                r.max_deviation_mm.map_or(String::new(), |d| format!("{d:.4}")),
                r.seconds,
                csv_field(&r.error)
            )?;
        }
        Ok(())
    })
    .map_err(out)?;
    let json = serde_json::to_vec_pretty(rows).map_err(|e| CliError::Internal(e.to_string()))?;
    write_atomic(&dir.join("summary.json"), |w| w.write_all(&json)).map_err(out)
}

/// A count, or nothing (a failed row).
fn blank(n: Option<usize>) -> String {
    n.map_or(String::new(), |n| n.to_string())
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\"").replace('\n', " "))
    } else {
        s.to_string()
    }
}

fn print_table(rows: &[SummaryRow], seconds: f64) {
    eprintln!(
        "  {:<40} {:>7} {:>8} {:>8} {:>10} {:>7}  status",
        "file", "panels", "before", "after", "dev_max_mm", "s"
    );
    for r in rows {
        let name = if r.surface > 0 { format!("{} [{}]", r.input, r.surface) } else { r.input.clone() };
        let or_dash = |n: Option<usize>| n.map_or("-".to_string(), |n| n.to_string());
        eprintln!(
            "  {:<40} {:>7} {:>8} {:>8} {:>10} {:>7.1}  {}{}",
            name,
            or_dash(r.panels),
            or_dash(r.types_before),
            or_dash(r.types_after),
            r.max_deviation_mm.map_or("-".to_string(), |d| format!("{d:.2}")),
            r.seconds,
            r.status,
            if r.error.is_empty() { String::new() } else { format!(": {}", r.error) }
        );
    }
    let failed = rows.iter().filter(|r| r.status != "ok").count();
    eprintln!("tessera: batch of {} done in {seconds:.1} s, {failed} failed", rows.len());
}

/// `tessera batch --merge SHARD_DIR...`: joins `summary.json` of every shard into OUTDIR.
fn merge(args: &BatchArgs) -> Result<u8, CliError> {
    let mut rows: Vec<SummaryRow> = Vec::new();
    for dir in &args.merge {
        let path = dir.join("summary.json");
        let text = std::fs::read_to_string(&path).map_err(|e| CliError::Usage(format!("{}: {e}", path.display())))?;
        let part: Vec<SummaryRow> = serde_json::from_str(&text)
            .map_err(|e| CliError::Usage(format!("{}: not a batch summary: {e}", path.display())))?;
        rows.extend(part);
    }
    rows.sort_by(|a, b| a.input.cmp(&b.input).then(a.surface.cmp(&b.surface)));
    create_dir(&args.output)?;
    let seconds = rows.iter().map(|r| r.seconds).sum();
    finish(args, &rows, seconds)
}

#[cfg(all(test, unix))]
mod tests {
    use super::*;

    /// Issue 17, item 8: links to folders inside a batch folder (`ln -s . d/x; ln -s . d/y`) are
    /// not followed: the walk ends and every file comes once.
    #[test]
    fn links_back_into_the_folder_are_not_followed() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path().join("d");
        std::fs::create_dir_all(d.join("sub")).unwrap();
        std::fs::write(d.join("a.obj"), "v 0 0 0\n").unwrap();
        std::fs::write(d.join("sub/b.json"), "{}").unwrap();
        std::os::unix::fs::symlink(".", d.join("x")).unwrap();
        std::os::unix::fs::symlink("..", d.join("sub/y")).unwrap();
        // a link to a file is an input like the file
        std::os::unix::fs::symlink("a.obj", d.join("c.obj")).unwrap();
        let found = expand_inputs(std::slice::from_ref(&d)).unwrap().files;
        assert_eq!(found, vec![d.join("a.obj"), d.join("c.obj"), d.join("sub/b.json")]);
    }
}
