//! CSV in and out: the actions file a replay reads and the trace it writes.
//!
//! Trace format: a header
//! `policy_step,substep,time,qpos_0..,qvel_0..,ctrl_0..,cmd_..`
//! and one row per physics substep, recorded after the controllers wrote
//! `data.ctrl` and before `mj_step2` (the state they read, the controls they
//! sent; see [`SubstepRecord`]). The `cmd_` columns, in part order, hold
//! what the controllers aimed at ([`Controller::targets`]):
//! `cmd_qvel_<dof>` a joint velocity (joint velocity and base
//! controllers), `cmd_qpos_<dof>` a joint position (joint position),
//! `cmd_qfrc_<dof>` a joint torque before compensation (joint torque), and
//! `cmd_<part>_eef_x`, `_y`, `_z`, `_qw`, `_qx`, `_qy`, `_qz` an end
//! effector's goal position and orientation in the world (operational
//! space); grippers have none. Traces written before they existed end at
//! the `ctrl_` columns and still read. Floats are
//! written in Rust's shortest round-trip form, so the file holds the
//! numbers exactly.
//!
//! # Reading
//!
//! Both readers take UTF-8 text, one row a line (`\n` or `\r\n`), and skip
//! a UTF-8 byte-order mark and blank lines. Fields are separated by commas,
//! with no quoting (the actions reader says so of a quoted number). Anything
//! they cannot read is an [`Error::BadInput`] naming the line and the
//! column (the field's number, from 1). A line longer than 16 MiB is
//! refused rather than buffered, so a stream such as `/dev/zero` fails
//! fast. The trace reader streams ([`TraceReader`]), so a trace of any
//! length can be read in constant memory.
//!
//! # Writing
//!
//! Outputs ([`TraceWriter`], and the plots of `plot`) are written to
//! `PATH.partial` and renamed to `PATH` when complete. What may sit at
//! `PATH` is the caller's choice ([`Existing`]); a directory, symbolic
//! link, FIFO, socket or device there is never replaced, nor written
//! through. A regular `PATH.partial` is the writer's own (left by an
//! earlier run that failed) and is replaced; anything else there is an
//! error.
//!
//! [`Controller::targets`]: crate::controllers::Controller::targets
//! [`SubstepRecord`]: crate::replay::SubstepRecord
//! [`Error::BadInput`]: crate::Error::BadInput

// The jobs, one a file: `input` reads lines and the actions file,
// `output` says what an output may replace and puts it in place, `writer`
// and `reader` write and read the trace format (its header is here), and
// `run` is a replay traced to a file.
mod input;
mod output;
mod reader;
mod run;
#[cfg(test)]
mod testing;
mod writer;

pub use input::{read_actions, read_actions_from};
pub use output::{check_output, partial_path, Existing};
pub(crate) use output::{create_partial, Partial};
pub use reader::{Trace, TraceReader, TraceRow};
pub use run::{run_traced, run_traced_with, TraceOptions, TraceRunError, TracedRun};
pub use writer::{PartialTrace, TraceWriter};

/// The trace header for a model with these sizes and target columns.
pub fn trace_header<S: AsRef<str>>(nq: usize, nv: usize, nu: usize, cmd_columns: &[S]) -> String {
    let mut h = String::from("policy_step,substep,time");
    for (name, n) in [("qpos", nq), ("qvel", nv), ("ctrl", nu)] {
        for i in 0..n {
            h.push_str(&format!(",{name}_{i}"));
        }
    }
    for column in cmd_columns {
        h.push(',');
        h.push_str(column.as_ref());
    }
    h
}

#[cfg(test)]
mod tests {
    use super::testing::{scratch, ASSETS};
    use super::*;
    use crate::config::ControllerConfig;
    use crate::replay::Replay;
    use crate::sim::MjSim;

    #[test]
    fn commanded_columns_follow_the_old_header() {
        assert_eq!(
            trace_header(1, 2, 1, &["cmd_qvel_1", "cmd_qvel_0"]),
            "policy_step,substep,time,qpos_0,qvel_0,qvel_1,ctrl_0,cmd_qvel_1,cmd_qvel_0"
        );
        assert!(
            trace_header(7, 7, 7, &["cmd_qvel_3"]).starts_with(&trace_header::<&str>(7, 7, 7, &[]))
        );
    }

    #[test]
    fn a_trace_reads_back_exactly_what_was_recorded() {
        let dir = scratch("roundtrip");
        let mut sim = MjSim::from_xml_path(format!("{ASSETS}/arm7.xml")).unwrap();
        sim.reset_to_keyframe("home").unwrap();
        let config = ControllerConfig::from_path(format!("{ASSETS}/configs/arm.json")).unwrap();
        let mut control = config.build_loop(&sim, None).unwrap();
        let path = dir.join("t.csv");
        let mut replay = Replay::new(&sim, &mut control).unwrap();
        let mut writer = TraceWriter::create(&path, &sim, replay.cmd_columns()).unwrap();
        let mut recorded = Vec::new();
        let actions = [[0.3, -0.1, 0.0, 0.2, 0.0, 0.0, 0.1]; 2];
        replay
            .run(&mut sim, actions, |r| {
                recorded.push((r.qvel.to_vec(), r.cmd.to_vec()));
                writer.record(r)
            })
            .unwrap();
        assert_eq!(writer.rows(), recorded.len());
        assert_eq!(writer.finish().unwrap(), path);
        assert!(!partial_path(&path).exists());
        let trace = Trace::read(&path).unwrap();
        assert_eq!(trace.cmd_dofs(), (0..7).collect::<Vec<_>>());
        assert_eq!(trace.cmd_column(4), Some(4));
        for (row, (qvel, cmd)) in trace.rows.iter().zip(&recorded) {
            assert_eq!((&row.qvel, &row.cmd), (qvel, cmd));
        }
    }
}
