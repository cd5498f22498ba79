//! Helpers shared by the integration tests.
#![allow(dead_code)]

use mjcontrol::controllers::Controller;
use mjcontrol::sim::MjSim;
use mjcontrol::ControlLoop;

/// The crate's shipped models and configs.
pub use mjcontrol::ASSETS;
/// The recordings of robosuite itself and other test inputs.
pub const DATA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data");
pub const ARM7: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/arm7.xml");

/// A fresh, empty directory for one test's files: `mjcontrol-<group>-<pid>-<name>`
/// in the temporary directory.
pub fn scratch_dir(group: &str, name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("mjcontrol-{group}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}
pub const ARM_JOINTS: [&str; 7] = [
    "joint1", "joint2", "joint3", "joint4", "joint5", "joint6", "joint7",
];

/// MuJoCo's stack is 200 numbers here: two free boxes in contact overflow
/// it, so a step fails with MuJoCo's error and poisons the sim.
pub const TINY_STACK: &str = r#"<mujoco><size nstack="200"/>
  <worldbody><geom type="plane" size="5 5 0.1"/>
    <body pos="0 0 1"><freejoint/><geom type="box" size="0.1 0.1 0.1"/></body>
    <body pos="0.05 0 1.5"><freejoint/><geom type="box" size="0.1 0.1 0.1"/></body>
  </worldbody></mujoco>"#;

/// The same stack, one box on an actuated slide (motor "lift", joint
/// "drop") and a free box falling onto it: the overflow comes once they
/// touch, after about 0.28 s, so an episode fails part-way.
pub const TINY_STACK_DROP: &str = r#"<mujoco><size nstack="200"/>
  <worldbody><geom type="plane" size="5 5 0.1"/>
    <body pos="0 0 0.5"><joint name="drop" type="slide" axis="0 0 1"/><geom type="box" size="0.1 0.1 0.1"/></body>
    <body pos="0.05 0 1.0"><freejoint/><geom type="box" size="0.1 0.1 0.1"/></body>
  </worldbody>
  <actuator><motor name="lift" joint="drop" ctrllimited="true" ctrlrange="-1 1"/></actuator></mujoco>"#;

/// arm7 at its `home` keyframe, with positions processed.
pub fn arm_at_home() -> MjSim {
    let mut sim = MjSim::from_xml_path(ARM7).expect("arm7 loads");
    sim.reset_to_keyframe("home").unwrap();
    sim.forward().unwrap();
    sim
}

/// One physics substep driven by `controller`, as docs/behaviour.md
/// section 6 without the goal: step1, compute, its output into ctrl,
/// step2. Returns the controller's output.
pub fn substep(sim: &mut MjSim, controller: &mut dyn Controller) -> Vec<f64> {
    sim.step1().unwrap();
    let mut out = vec![0.0; controller.actuators().len()];
    controller.compute(sim, &mut out).unwrap();
    let ids = controller.actuators().to_vec();
    sim.write_ctrl(&ids, &out).unwrap();
    sim.step2().unwrap();
    out
}

/// A loop of one part.
pub fn one_part(sim: &MjSim, name: &str, controller: impl Controller) -> ControlLoop {
    ControlLoop::builder()
        .part(name, controller)
        .build(sim)
        .unwrap()
}

/// The trace header the trace format's docs (`mjcontrol::trace`) describe,
/// written out here as the tests' own statement of the format.
pub fn trace_header<S: AsRef<str>>(nq: usize, nv: usize, nu: usize, cmd_columns: &[S]) -> String {
    let mut columns = vec!["policy_step".to_owned(), "substep".into(), "time".into()];
    for (name, n) in [("qpos", nq), ("qvel", nv), ("ctrl", nu)] {
        columns.extend((0..n).map(|i| format!("{name}_{i}")));
    }
    columns.extend(cmd_columns.iter().map(|c| c.as_ref().to_owned()));
    columns.join(",")
}

/// A config of one part, "right", of controller type `type_name` with
/// `settings`, driving arm7's joint1 (for [`Panicky`]).
pub fn joint1_config(
    type_name: &str,
    settings: impl mjcontrol::config::ControllerSettings,
) -> mjcontrol::config::ControllerConfig {
    let part = mjcontrol::config::PartConfig::new(
        "right",
        type_name,
        Some(mjcontrol::config::Drives::Joints(vec!["joint1".into()])),
        settings,
    )
    .unwrap();
    mjcontrol::config::ControllerConfig {
        parts: vec![part],
        composite: mjcontrol::config::Composite::Basic,
    }
}

/// `{"type": "PANICKY", "panic": false}` on joint1: one action value, a
/// zero torque; it panics in `set_goal` when the value is negative, and
/// in `compute` when `panic` is set.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Panicky {
    pub panic: bool,
}

struct PanickyController {
    joints: mjcontrol::controllers::JointSet,
    panic: bool,
}

impl mjcontrol::controllers::Controller for PanickyController {
    fn actuators(&self) -> &[usize] {
        self.joints.actuators()
    }
    fn control_dim(&self) -> usize {
        1
    }
    fn set_goal(&mut self, _: &MjSim, action: &[f64]) -> mjcontrol::Result<()> {
        assert!(action[0] >= 0.0, "a negative action");
        Ok(())
    }
    fn compute(&mut self, _: &MjSim, ctrl: &mut [f64]) -> mjcontrol::Result<()> {
        assert!(!self.panic, "told to panic");
        ctrl.fill(0.0);
        Ok(())
    }
    fn reset(&mut self, _: &MjSim) -> mjcontrol::Result<()> {
        Ok(())
    }
}

impl mjcontrol::config::ControllerSettings for Panicky {
    const TYPES: &'static [&'static str] = &["PANICKY"];
    const PARTS: &'static [&'static str] = &["right"];
    fn build(
        &self,
        sim: &MjSim,
        part: &mjcontrol::config::PartConfig,
    ) -> mjcontrol::Result<Box<dyn mjcontrol::controllers::Controller>> {
        Ok(Box::new(PanickyController {
            joints: part.joint_set(sim)?,
            panic: self.panic,
        }))
    }
}

/// A golden CSV in `tests/data` that a script under `scripts/golden`
/// wrote from robosuite itself: a header of column names, then rows of
/// numbers.
pub struct GoldenTable {
    columns: std::collections::HashMap<String, usize>,
    pub rows: Vec<Vec<f64>>,
}

impl GoldenTable {
    /// `tests/data/{file}`, whole.
    pub fn read(file: &str) -> GoldenTable {
        let path = format!("{DATA}/{file}");
        let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
        let mut lines = text.lines();
        let columns = (lines.next().unwrap().split(','))
            .enumerate()
            .map(|(i, name)| (name.to_owned(), i))
            .collect();
        let rows = lines
            .map(|line| line.split(',').map(|f| f.parse().unwrap()).collect())
            .collect();
        GoldenTable { columns, rows }
    }

    pub fn has(&self, column: &str) -> bool {
        self.columns.contains_key(column)
    }

    /// The index of `column`.
    pub fn column(&self, column: &str) -> usize {
        *self
            .columns
            .get(column)
            .unwrap_or_else(|| panic!("no column {column:?}"))
    }

    pub fn value(&self, row: usize, column: &str) -> f64 {
        self.rows[row][self.column(column)]
    }

    /// How many `prefix_0`, `prefix_1`, ... columns there are.
    pub fn count(&self, prefix: &str) -> usize {
        (0..)
            .take_while(|i| self.has(&format!("{prefix}_{i}")))
            .count()
    }

    /// `prefix_0 .. prefix_{n-1}` of a row (side by side in the file).
    pub fn block(&self, row: usize, prefix: &str, n: usize) -> &[f64] {
        let start = self.column(&format!("{prefix}_0"));
        assert_eq!(
            self.columns.get(&format!("{prefix}_{}", n - 1)),
            Some(&(start + n - 1)),
            "{prefix}"
        );
        &self.rows[row][start..start + n]
    }

    /// Every `prefix_i` of a row.
    pub fn all(&self, row: usize, prefix: &str) -> &[f64] {
        self.block(row, prefix, self.count(prefix))
    }
}
