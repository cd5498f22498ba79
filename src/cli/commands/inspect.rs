//! `mjcontrol inspect`: a model's names, and a config resolved on it.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::cli::output::shown;
use crate::config::{ControllerConfig, Registry};
use crate::sim::{Integrator, MjSim};
use crate::{ControlLoop, ElementKind};
use anyhow::{Context, Result};

use super::SKIPPED_BECAUSE;
use crate::cli::args::ArenaArgs;

/// List a model's joints, actuators, sites and bodies: the names a
/// config needs.
#[derive(clap::Args)]
pub struct Args {
    /// MJCF model.
    #[arg(long)]
    model: PathBuf,
    /// Also resolve this controller config on the model: each part's
    /// actuators, the parts skipped, and what each action entry means.
    #[arg(long)]
    config: Option<PathBuf>,
    #[command(flatten)]
    arena: ArenaArgs,
}

pub fn run(out: &mut impl Write, args: &Args, registry: &Registry) -> Result<()> {
    let model = &args.model;
    let mut loaded = crate::cli::args::load_model(model)?;
    args.arena.apply_sized(&mut loaded)?;
    let mut sim = MjSim::new(std::sync::Arc::new(loaded))?;
    // A config that does not resolve fails before anything is printed.
    let resolved = match &args.config {
        Some(path) => {
            sim.forward()?;
            let config = ControllerConfig::from_path_with(path, registry)?;
            let control = config.build_loop(&sim, None)?;
            Some((path, config, control))
        }
        None => None,
    };
    let integrator = match sim.model().integrator() {
        Integrator::Euler => "Euler",
        Integrator::Rk4 => "RK4",
        Integrator::Implicit => "implicit",
    };
    say!(
        out,
        "{}: timestep {} s, integrator {integrator}, nq {}, nv {}, nu {}",
        shown(model),
        sim.model().timestep(),
        sim.model().nq(),
        sim.model().nv(),
        sim.model().nu()
    );
    let range =
        |r: Option<(f64, f64)>| r.map_or("-".to_owned(), |(lo, hi)| format!("[{lo}, {hi}]"));
    say!(out, "\njoints");
    say!(
        out,
        "  {:<4} {:<36} {:<6} {:>5} {:>5} {:<22} axis",
        "id",
        "name",
        "type",
        "qpos",
        "dof",
        "range"
    );
    for j in 0..sim.model().njnt() {
        let a = sim.model().joint_axis(j)?;
        say!(
            out,
            "  {j:<4} {:<36} {:<6} {:>5} {:>5} {:<22} ({}, {}, {})",
            sim.model().joint_name(j)?,
            sim.model().joint_type(j)?.as_str(),
            sim.model().joint_qpos_addr(j)?,
            sim.model().joint_dof_addr(j)?,
            range(sim.model().joint_range(j)?),
            a[0],
            a[1],
            a[2]
        );
    }
    say!(out, "\nactuators");
    say!(
        out,
        "  {:<4} {:<40} {:<9} {:<36} {:<16} gear",
        "id",
        "name",
        "type",
        "joint",
        "ctrlrange"
    );
    for a in 0..sim.model().nu() {
        let joint = match sim.model().actuator_joint(a)? {
            Some(j) => sim.model().joint_name(j)?,
            None => "-".to_owned(),
        };
        say!(
            out,
            "  {a:<4} {:<40} {:<9} {joint:<36} {:<16} {}",
            sim.model().actuator_name(a)?,
            sim.model().actuator_kind(a)?,
            range(sim.model().actuator_ctrlrange(a)?),
            sim.model().actuator_gear(a)?
        );
    }
    let kinds = [
        ("sites", ElementKind::Site),
        ("bodies", ElementKind::Body),
        ("sensors", ElementKind::Sensor),
        ("keyframes (--keyframe NAME)", ElementKind::Keyframe),
        ("cameras (--camera NAME)", ElementKind::Camera),
    ];
    for (title, kind) in kinds {
        let names = sim.model().names(kind);
        let list = if names.is_empty() {
            "(none)".to_owned()
        } else {
            names.join(", ")
        };
        say!(out, "\n{title}\n  {list}");
    }
    if let Some((path, config, control)) = resolved {
        inspect_config(out, &sim, path, &config, &control)?;
    }
    Ok(())
}

/// The config resolved on the model: the parts, their actuators, the
/// action entries.
fn inspect_config(
    out: &mut impl Write,
    sim: &MjSim,
    path: &Path,
    config: &ControllerConfig,
    control: &ControlLoop,
) -> Result<()> {
    let types: std::collections::HashMap<&str, &str> = config
        .parts
        .iter()
        .map(|p| (p.name.as_str(), p.type_name.as_str()))
        .collect();
    say!(
        out,
        "\ncontrollers ({}: {}, {} action entries, {} Hz, {} substeps a policy step)",
        shown(path),
        config.composite.type_name(),
        control.action_dim(),
        control.control_freq(),
        control.substeps()
    );
    for part in control.parts() {
        let names: Vec<String> = part
            .controller()
            .actuators()
            .iter()
            .map(|&a| sim.model().actuator_name(a).map(|n| n.to_string()))
            .collect::<crate::Result<_>>()?;
        say!(
            out,
            "  {:<14} {:<22} {}",
            part.name(),
            types.get(part.name()).copied().unwrap_or("?"),
            names.join(", ")
        );
    }
    for name in config.absent_parts(sim) {
        say!(out, "  {name:<14} skipped: {SKIPPED_BECAUSE}");
    }
    let driven: Vec<&str> = (control.parts().iter())
        .filter(|p| p.is_driven())
        .map(|p| p.name())
        .collect();
    if !driven.is_empty() {
        say!(
            out,
            "  goals of {} computed by {} from the targets each policy step",
            driven.join(", "),
            control.composite().type_name()
        );
    }
    say!(out, "\naction");
    let (low, high) = control.action_bounds();
    // "<part>: <label>", the composite's own entries first (WHOLE_BODY_IK's
    // targets), the mode entry last (HYBRID_MOBILE_BASE's).
    let names = control.action_names();
    let entries = names
        .iter()
        .map(|name| name.split_once(": ").unwrap_or(("", name.as_str())));
    for (entry, (part, label)) in entries.enumerate() {
        let range = match (low[entry], high[entry]) {
            (lo, hi) if lo.is_finite() || hi.is_finite() => format!("[{lo}, {hi}]"),
            _ => String::new(),
        };
        say!(out, "  {entry:<4} {part:<14} {label:<40} {range}");
    }
    Ok(())
}
