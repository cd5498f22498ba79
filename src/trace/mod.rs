//! The trace a replay writes: its CSV format, writer and reader.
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
//! The reader streams ([`TraceReader`]), so a trace of any length can be
//! read in constant memory; what it takes, and how the writer puts its
//! file in place, is the same for every input and output of the crate
//! (see [`files`](crate::files)).
//!
//! [`Controller::targets`]: crate::controllers::Controller::targets
//! [`SubstepRecord`]: crate::replay::SubstepRecord
#![forbid(unsafe_code)]

// `writer` and `reader` write and read the format; its header is here.
mod reader;
mod writer;

pub use reader::{Trace, TraceReader, TraceRow};
pub use writer::TraceWriter;

/// The trace header for a model with these sizes and target columns.
pub(crate) fn trace_header<S: AsRef<str>>(
    nq: usize,
    nv: usize,
    nu: usize,
    cmd_columns: &[S],
) -> String {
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
    use super::*;
    use crate::config::ControllerConfig;
    use crate::files::partial_path;
    use crate::replay::Replay;
    use crate::sim::MjSim;
    use crate::testing::{scratch, ASSETS};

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
        let mut writer = TraceWriter::create(
            &path,
            &sim,
            replay.cmd_columns(),
            crate::files::Existing::ReplaceFile,
        )
        .unwrap();
        let mut recorded = Vec::new();
        let actions = [[0.3, -0.1, 0.0, 0.2, 0.0, 0.0, 0.1]; 2];
        replay
            .run(
                &mut sim,
                actions,
                crate::sink::OnSubstep(|r: &crate::replay::SubstepRecord| {
                    recorded.push((r.qvel.to_vec(), r.cmd.to_vec()));
                    writer.record(r)
                }),
            )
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
