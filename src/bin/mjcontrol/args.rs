//! Argument groups that several subcommands share, each declared here
//! once and `#[command(flatten)]`ed where it is used. A subcommand that
//! words a shared flag's help its own way says so with [`reword`],
//! keeping one declaration of the flag.

use std::path::PathBuf;

use anyhow::Result;
use clap::{Arg, Args};
use mjcontrol::config::ControllerConfig;
use mjcontrol::episodes::{EpisodeSetup, EpisodeStart, StartState};
use mjcontrol::files::Existing;
use mjcontrol::sim::MjModel;

use crate::output::check_input;

/// The model and the controller config of `replay` and `rollout`.
#[derive(Args)]
pub struct SetupArgs {
    /// MJCF model.
    #[arg(long)]
    pub model: PathBuf,
    /// Controller config (robosuite part or composite JSON).
    #[arg(long)]
    pub config: PathBuf,
}

/// How the episodes of `replay` and `rollout` start and run.
#[derive(Args)]
pub struct StartArgs {
    /// Policy steps per second [default: the parts' policy_freq].
    #[arg(long)]
    pub control_freq: Option<f64>,
    /// Start (every episode) from this keyframe instead of the model's
    /// defaults.
    #[arg(long)]
    pub keyframe: Option<String>,
    /// Go on when MuJoCo drops contacts or constraints because the model's
    /// <size nconmax njmax> buffers are full (they are counted, not
    /// errors); without it such a step stops the run.
    #[arg(long)]
    pub allow_dropped_contacts: bool,
}

impl SetupArgs {
    /// Fails unless the model and the config are readable regular files.
    pub fn check_inputs(&self) -> Result<()> {
        check_input(&self.model, "model file")?;
        check_input(&self.config, "config")
    }

    /// What every episode starts from, loaded and checked once: an error
    /// that every episode would meet (a bad model, config, keyframe, start
    /// state or rate) is found here, before any trace is created.
    pub fn load(&self, start: &StartArgs) -> Result<EpisodeSetup> {
        let model = MjModel::from_xml_path(&self.model)?;
        let config = ControllerConfig::from_path(&self.config)?;
        let start = EpisodeStart {
            state: start
                .keyframe
                .clone()
                .map_or(StartState::ModelDefaults, StartState::Keyframe),
            control_freq: start.control_freq,
            allow_dropped_contacts: start.allow_dropped_contacts,
        };
        Ok(EpisodeSetup::new(model, config, start)?)
    }
}

/// `--force`: what an output may replace.
#[derive(Args)]
pub struct ForceArgs {
    /// Replace an existing output file (never a directory, link or
    /// special file).
    #[arg(long)]
    pub force: bool,
}

impl ForceArgs {
    /// An existing regular file is replaced only with `--force`.
    pub fn existing(&self) -> Existing {
        if self.force {
            Existing::ReplaceFile
        } else {
            Existing::Refuse
        }
    }
}

/// For `#[command(mut_args(...))]`: the argument `id` with `help` instead
/// of its group's. (`mut_args`, unlike `mut_arg`, keeps the arguments'
/// order, which the usage line shows.)
pub fn reword(id: &'static str, help: &'static str) -> impl FnMut(Arg) -> Arg {
    move |arg| {
        if arg.get_id() == id {
            arg.help(help)
        } else {
            arg
        }
    }
}
