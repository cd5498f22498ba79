//! Argument groups that several subcommands share, each declared here
//! once and `#[command(flatten)]`ed where it is used. A subcommand that
//! words a shared flag's help its own way says so with [`reword`],
//! keeping one declaration of the flag.

use std::path::PathBuf;

use crate::config::{ControllerConfig, Registry};
use crate::episodes::{EpisodeSetup, EpisodeStart, StartState};
use crate::files::Existing;
use crate::sim::{Arena, MjModel, ModelCache};
use anyhow::Result;
use clap::{Arg, Args};

use crate::cli::output::check_input;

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

/// `--arena`: how much room each sim gets for contacts and constraints.
#[derive(Args)]
pub struct ArenaArgs {
    /// Room each sim gets for constraint rows, contacts and scratch
    /// (MuJoCo 2.2's <size njmax nconmax nstack>, fixed when the sim is
    /// made): `model`, the model file's own; `fit`, 4 times what the
    /// first episode used when run once beforehand on the model's own,
    /// at least njmax=200,nconmax=50,nstack=1048576 and at most the
    /// model's; or sizes, e.g. njmax=500,nconmax=200 (those not named
    /// stay the model's). Too small an arena is an error at the step
    /// that needed more, never a silent change.
    #[arg(long, default_value = "model", value_name = "ARENA")]
    pub arena: Arena,
}

impl ArenaArgs {
    /// Sizes `model`'s arena for a command with no episode to fit it
    /// to: `fit` is refused.
    pub fn apply_sized(&self, model: &mut MjModel) -> Result<()> {
        match self.arena.size(model.arena()) {
            Some(size) => Ok(model.set_arena(size)?),
            None => anyhow::bail!(
                "--arena fit needs an episode to fit the arena to (replay, rollout); \
                 give sizes here, e.g. --arena njmax=500,nconmax=200"
            ),
        }
    }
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
    #[command(flatten)]
    pub arena: ArenaArgs,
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
    ///
    /// `warm_up`: the actions file `--arena fit` sizes the arena on (the
    /// first episode's). `registry`: the controller types the config may
    /// name.
    pub fn load(
        &self,
        start: &StartArgs,
        warm_up: &std::path::Path,
        registry: &Registry,
    ) -> Result<EpisodeSetup> {
        let mut model = load_model(&self.model)?;
        // A size is set before any data is made (`fit` needs one of the
        // model's own, for its warm-up).
        if let Some(size) = start.arena.arena.size(model.arena()) {
            model.set_arena(size)?;
        }
        let config = ControllerConfig::from_path_with(&self.config, registry)?;
        let arena = start.arena.arena;
        let start = EpisodeStart {
            state: start
                .keyframe
                .clone()
                .map_or(StartState::ModelDefaults, StartState::Keyframe),
            control_freq: start.control_freq,
            allow_dropped_contacts: start.allow_dropped_contacts,
        };
        let setup = EpisodeSetup::new(model, config, start)?;
        let warm_up = match arena {
            Arena::Fit => crate::files::read_actions(warm_up, setup.action_dim())?,
            _ => Vec::new(),
        };
        Ok(setup.with_arena(arena, &warm_up)?)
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

/// The model at `path`, through the compiled-model cache the environment
/// names (`MJCONTROL_MODEL_CACHE`: a directory, or `off`; by default
/// under `$XDG_CACHE_HOME`), compiled when there is none.
pub fn load_model(path: &std::path::Path) -> Result<MjModel> {
    Ok(match ModelCache::from_env() {
        Some(cache) => MjModel::from_xml_path_cached(path, &cache)?,
        None => MjModel::from_xml_path(path)?,
    })
}
