//! The commands. Each one turns checked [`Args`](crate::args::Args) into a report (a plain
//! struct that serialises to the `--json` form) and prints it; files are read and written
//! through `miro_rl_store`.

pub mod ball;
pub mod energy;
pub mod engagement;
pub mod face;
pub mod inspect;
pub mod sound;
pub mod sweep;

use std::io::Write;
use std::path::{Path, PathBuf};

use miro_rl_core::table_file::TableFile;
use serde::ser::{Serialize, SerializeMap, Serializer};

use crate::args::{PlotFormat, PlotTarget, Run};
use crate::error::{CliError, Result};
use crate::plot::Figure;

/// Where a command writes: stdout for its report, stderr for warnings and progress.
pub struct Io<'a> {
    pub out: &'a mut dyn Write,
    pub err: &'a mut dyn Write,
    /// Draw a progress bar on `err` (true only when stderr is a terminal).
    pub progress: bool,
}

impl Io<'_> {
    pub fn print(&mut self, text: &str) -> Result<()> {
        self.out.write_all(text.as_bytes()).map_err(CliError::output)?;
        self.out.flush().map_err(CliError::output)
    }

    /// Prints `value` as one JSON object and a newline.
    pub fn print_json<T: Serialize>(&mut self, value: &T) -> Result<()> {
        let mut text =
            serde_json::to_string_pretty(value).map_err(|e| CliError::failure(format!("cannot write JSON: {e}")))?;
        text.push('\n');
        self.print(&text)
    }

    /// Prints a command's report: one JSON object with `--json`, else its readable `text`.
    pub fn report<T: Serialize>(&mut self, json: bool, value: &T, text: impl FnOnce(&T) -> String) -> Result<()> {
        if json {
            self.print_json(value)
        } else {
            self.print(&text(value))
        }
    }

    pub fn warn(&mut self, message: &str) {
        // A warning that cannot be written has nowhere else to go.
        let _ = writeln!(self.err, "miro-rl: warning: {message}");
    }
}

/// Where the config came from, for the report.
pub fn config_source(path: Option<&Path>) -> String {
    match path {
        Some(p) => p.display().to_string(),
        None => "built-in default".to_string(),
    }
}

impl Run {
    /// `--out`: saves the table `table()` makes there; where, for the report.
    pub fn save(&self, table: impl FnOnce() -> TableFile) -> Result<Option<PathBuf>> {
        let Some(out) = &self.out else { return Ok(None) };
        miro_rl_store::save_table(out, &table())?;
        Ok(Some(out.clone()))
    }

    /// `--plot`: draws the figure `figure()` makes there; where, for the report.
    pub fn draw(&self, figure: impl FnOnce() -> Figure, io: &mut Io<'_>) -> Result<Option<PathBuf>> {
        let Some(plot) = &self.plot else { return Ok(None) };
        write_plot(plot, &figure(), io)?;
        Ok(Some(plot.path.clone()))
    }
}

/// Writes a figure as SVG or PNG (atomically, like every file the CLI writes).
pub fn write_plot(target: &PlotTarget, figure: &Figure, io: &mut Io<'_>) -> Result<()> {
    let svg = figure.to_svg();
    let bytes = match target.format {
        PlotFormat::Svg => svg.into_bytes(),
        PlotFormat::Png => {
            let png = crate::render::svg_to_png(&svg, 2.0).map_err(|e| {
                CliError::failure(format!("{}: {}", target.path.display(), miro_rl_core::error::Chain(&e)))
            })?;
            for w in &png.warnings {
                io.warn(w);
            }
            png.bytes
        }
    };
    miro_rl_store::write_atomic(&target.path, &bytes)?;
    Ok(())
}

/// A map that serialises its entries in the order given (serde_json's own map would sort them).
#[derive(Debug, Clone, PartialEq)]
pub struct Ordered<V>(pub Vec<(String, V)>);

impl<V: Serialize> Serialize for Ordered<V> {
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            m.serialize_entry(k, v)?;
        }
        m.end()
    }
}

impl<V> FromIterator<(String, V)> for Ordered<V> {
    fn from_iter<I: IntoIterator<Item = (String, V)>>(iter: I) -> Self {
        Ordered(iter.into_iter().collect())
    }
}

/// `value` right-aligned in `width`, with `decimals`, or `-` when absent.
pub fn fmt_opt(value: Option<f64>, width: usize, decimals: usize) -> String {
    match value {
        Some(v) => format!("{v:>width$.decimals$}"),
        None => format!("{:>width$}", "-"),
    }
}
