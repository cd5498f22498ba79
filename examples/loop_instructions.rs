//! The control loop's cost in instructions, for `bench/loop_instructions.sh`,
//! which runs this under valgrind's callgrind: a count that, unlike time,
//! is the same on every run and whatever else the machine is doing.
//!
//!     cargo run --release --example loop_instructions -- loop|bare [MODEL]
//!
//! MODEL: `arm7` (default), `arm7_tabletop`, `mobile_base` or
//! `mobile_manipulator`, each with its shipped config. Both modes record
//! 100 policy steps of the loop first; then `loop` runs them again through
//! the loop and `bare` replays the recorded ctrl with bare `mj_step1` +
//! `mj_step2` (the baseline of `benches/loop_overhead.rs`), inside
//! `timed_loop` / `timed_bare`, the functions the script counts. Prints
//! the number of substeps.

use std::hint::black_box;

use anyhow::{bail, Result};
use mjcontrol::config::ControllerConfig;
use mjcontrol::sim::MjSim;
use mjcontrol::ControlLoop;
use mjcontrol::ASSETS;

const POLICY_STEPS: usize = 100;

#[inline(never)]
fn timed_loop(sim: &mut MjSim, control: &mut ControlLoop, action: &[f64]) -> Result<()> {
    for _ in 0..POLICY_STEPS {
        control.policy_step(sim, black_box(action))?;
    }
    Ok(())
}

#[inline(never)]
fn timed_bare(sim: &mut MjSim, recorded: &[f64]) -> Result<()> {
    Ok(sim.step_open_loop(black_box(recorded))?)
}

fn restart(sim: &mut MjSim) -> Result<()> {
    if sim.model().nkey() > 0 {
        sim.reset_to_keyframe(0)?;
    } else {
        sim.reset()?;
    }
    Ok(sim.forward()?)
}

fn main() -> Result<()> {
    let mut args = std::env::args().skip(1);
    let mode = args.next().unwrap_or_default();
    let model = args.next().unwrap_or_else(|| "arm7".to_owned());
    let arm = vec![0.3, -0.2, 0.1, 0.4, -0.5, 0.2, 0.1];
    let (config, action) = match model.as_str() {
        "arm7" | "arm7_tabletop" => ("arm.json", arm),
        "mobile_base" => ("base.json", vec![0.5, -0.2, 0.3]),
        "mobile_manipulator" => (
            "mobile_manipulator.json",
            [arm, vec![0.5, -0.2, 0.3]].concat(),
        ),
        other => bail!(
            "unknown model {other:?}; choose arm7, arm7_tabletop, mobile_base or mobile_manipulator"
        ),
    };
    let config = ControllerConfig::from_path(format!("{ASSETS}/configs/{config}"))?;
    let mut sim = MjSim::from_xml_path(format!("{ASSETS}/{model}.xml"))?;
    restart(&mut sim)?;
    let mut control = config.build_loop(&sim, None)?;
    let mut recorded = Vec::new();
    for _ in 0..POLICY_STEPS {
        control.policy_step_observed(&mut sim, &action, |_, sim, _| {
            recorded.extend_from_slice(sim.ctrl())
        })?;
    }
    restart(&mut sim)?;
    control.reset(&sim)?;
    match mode.as_str() {
        "loop" => timed_loop(&mut sim, &mut control, &action)?,
        "bare" => timed_bare(&mut sim, &recorded)?,
        other => bail!("unknown mode {other:?}; choose loop or bare"),
    }
    println!("{}", POLICY_STEPS * control.substeps());
    Ok(())
}
