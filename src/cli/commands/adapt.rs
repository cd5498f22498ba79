//! `mjcontrol adapt`: an MJCF model of newer MuJoCo rewritten for 2.2.2.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::sim::MjModel;
use anyhow::{Context, Result};

use super::mujoco_version_text;
use crate::cli::args::ForceArgs;
use crate::cli::output::check_cli_output;
use crate::cli::output::{one_line, shown};

/// Rewrite an MJCF model of newer MuJoCo (3.x: robosuite 1.5's robots)
/// for MuJoCo 2.2.2, where 2.2.2 has an equivalent, and check that 2.2.2
/// loads it. Prints a line per change: what it did, exact or
/// approximate, and why. Included files are inlined into OUT.
#[derive(clap::Args)]
pub struct Args {
    /// The MJCF model to adapt.
    #[arg(value_name = "IN.xml")]
    input: PathBuf,
    /// The adapted model (written as OUT.partial and renamed). Write it
    /// beside IN: relative mesh and texture paths resolve against its
    /// directory.
    #[arg(value_name = "OUT.xml")]
    output: PathBuf,
    #[command(flatten)]
    force: ForceArgs,
}

/// The library's adapter, its changes, then MuJoCo's verdict on the
/// written file (an error when 2.2.2 still refuses it).
pub fn run(out: &mut impl Write, args: &Args) -> Result<()> {
    let (input, output) = (args.input.as_path(), args.output.as_path());
    let existing = args.force.existing();
    check_cli_output(output, existing, [input])?;
    crate::cli::signals::catch_file_size_limit()?;
    let adapted = crate::adapt::adapt_file(input)?;
    check_cli_output(
        output,
        existing,
        adapted.included.iter().map(PathBuf::as_path),
    )?;
    adapted.write(output, existing)?;
    for change in &adapted.changes {
        say!(out, "{}", one_line(&change.to_string()));
    }
    let approximate = adapted.changes.iter().filter(|c| !c.exact).count();
    say!(
        out,
        "wrote {} ({} changes, {})",
        shown(output),
        adapted.changes.len(),
        if approximate == 0 {
            "all exact".to_owned()
        } else {
            format!("{approximate} approximate")
        }
    );
    let dir = |p: &Path| {
        std::fs::canonicalize(
            p.parent()
                .filter(|d| !d.as_os_str().is_empty())
                .unwrap_or(Path::new(".")),
        )
    };
    if adapted.relative_paths && dir(input).ok() != dir(output).ok() {
        say!(
            out,
            "note: {} is not in {}'s directory: its relative mesh and texture paths now resolve against its own",
            shown(output),
            shown(input)
        );
    }
    let model = MjModel::from_xml_path(output)
        .map_err(anyhow::Error::from)
        .with_context(|| {
            format!(
                "MuJoCo {} refuses the adapted model {} (kept: not something adapt rewrites)",
                mujoco_version_text(),
                output.display()
            )
        })?;
    say!(
        out,
        "MuJoCo {} loads it: nq {}, nv {}, nu {}",
        mujoco_version_text(),
        model.nq(),
        model.nv(),
        model.nu()
    );
    Ok(())
}
