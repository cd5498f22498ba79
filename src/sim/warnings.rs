//! MuJoCo's physics warnings, collected after each step.

use std::fmt;

use mujoco_sys as sys;

/// The kinds of warnings MuJoCo raises (`mjtWarning`), plus the messages it
/// prints through `mju_warning` outside of `mjData`'s counters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum WarningKind {
    /// (Near) singular inertia matrix.
    Inertia,
    /// Too many contacts for the contact buffer.
    ContactFull,
    /// Too many constraints for the constraint buffer.
    ConstraintFull,
    /// Too many visual geoms.
    VisualGeomFull,
    /// NaN, Inf or huge value in qpos: MuJoCo reset the state.
    BadQpos,
    /// NaN, Inf or huge value in qvel: MuJoCo reset the state.
    BadQvel,
    /// NaN, Inf or huge value in qacc: MuJoCo reset the state.
    BadQacc,
    /// NaN, Inf or huge (> 1e10) value in ctrl: MuJoCo applied no actuator
    /// force in that step (ctrl itself is left as written).
    BadCtrl,
    /// Any other message MuJoCo printed as a warning.
    Message,
}

/// `mjData.warning` slot order (mjtWarning).
const DATA_KINDS: [WarningKind; sys::mjNWARNING as usize] = [
    WarningKind::Inertia,
    WarningKind::ContactFull,
    WarningKind::ConstraintFull,
    WarningKind::VisualGeomFull,
    WarningKind::BadQpos,
    WarningKind::BadQvel,
    WarningKind::BadQacc,
    WarningKind::BadCtrl,
];

impl WarningKind {
    /// Whether this warning means the simulation diverged.
    pub fn is_divergence(self) -> bool {
        matches!(
            self,
            WarningKind::BadQpos
                | WarningKind::BadQvel
                | WarningKind::BadQacc
                | WarningKind::BadCtrl
        )
    }

    /// Whether MuJoCo dropped contacts or constraints because a buffer of
    /// fixed size (`<size nconmax njmax>`) was full: the physics that ran
    /// is not the model's.
    pub fn is_dropped_physics(self) -> bool {
        self.size_attribute().is_some()
    }

    /// The `<size>` attribute whose buffer was full: `nconmax` for
    /// contacts, `njmax` for constraints.
    pub fn size_attribute(self) -> Option<&'static str> {
        match self {
            WarningKind::ContactFull => Some("nconmax"),
            WarningKind::ConstraintFull => Some("njmax"),
            _ => None,
        }
    }

    fn describe(self, info: i32) -> String {
        match self {
            WarningKind::Inertia => format!("(near) singular inertia matrix at dof {info}"),
            WarningKind::ContactFull => format!("contact buffer full ({info} contacts), contacts were dropped; raise nconmax in the model's <size> or the arena (MjModel::set_arena)"),
            WarningKind::ConstraintFull => format!("constraint buffer full ({info} rows), constraints were dropped; raise njmax in the model's <size> or the arena (MjModel::set_arena)"),
            WarningKind::VisualGeomFull => format!("visual geom buffer full ({info})"),
            WarningKind::BadQpos => format!("NaN, Inf or huge value in qpos at dof {info}; MuJoCo reset the state"),
            WarningKind::BadQvel => format!("NaN, Inf or huge value in qvel at dof {info}; MuJoCo reset the state"),
            WarningKind::BadQacc => format!("NaN, Inf or huge value in qacc at dof {info}; MuJoCo reset the state"),
            WarningKind::BadCtrl => format!("NaN, Inf or huge value in ctrl at actuator {info}; MuJoCo applied no actuator force in this step"),
            WarningKind::Message => "MuJoCo warning".to_owned(),
        }
    }
}

/// One kind of warning seen since the log was last cleared.
#[derive(Debug, Clone, PartialEq)]
pub struct Warning {
    /// What MuJoCo warned about.
    pub kind: WarningKind,
    /// How many times it was raised.
    pub count: u64,
    /// MuJoCo's info of the last occurrence (a dof, actuator or size).
    pub last_info: i32,
    /// Simulation time of the first occurrence.
    pub first_time: f64,
    /// Simulation time of the last occurrence.
    pub last_time: f64,
    /// A readable description of the last occurrence.
    pub text: String,
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} ({} times, t = {} .. {})",
            self.text, self.count, self.first_time, self.last_time
        )
    }
}

#[derive(Debug, Clone, Copy, Default)]
struct Tally {
    count: u64,
    last_info: i32,
    first_time: f64,
    last_time: f64,
}

impl Tally {
    fn add(&mut self, n: u64, info: i32, time: f64) {
        if self.count == 0 {
            self.first_time = time;
        }
        self.count += n;
        self.last_info = info;
        self.last_time = time;
    }
}

/// Fixed-size tallies per kind, so that recording costs no allocation on the
/// step path; only printed messages keep a string (the last one).
#[derive(Debug, Default)]
pub(crate) struct WarningLog {
    data: [Tally; DATA_KINDS.len()],
    printed: Tally,
    printed_text: String,
}

impl WarningLog {
    /// Reads and zeroes the warning counters of `mjData`; returns the first
    /// divergence among them as (kind, info), else the first dropped
    /// contact or constraint unless `allow_dropped`.
    pub(crate) fn collect(
        &mut self,
        stats: &mut [sys::mjWarningStat; DATA_KINDS.len()],
        printed: Option<(usize, String)>,
        time: f64,
        allow_dropped: bool,
    ) -> Option<(WarningKind, i32)> {
        let mut divergence = None;
        let mut dropped = None;
        let mut any_data = false;
        for (i, stat) in stats.iter_mut().enumerate() {
            if stat.number > 0 {
                any_data = true;
                self.data[i].add(stat.number as u64, stat.lastinfo, time);
                let kind = DATA_KINDS[i];
                if kind.is_divergence() && divergence.is_none() {
                    divergence = Some((kind, stat.lastinfo));
                }
                if kind.is_dropped_physics() && !allow_dropped && dropped.is_none() {
                    dropped = Some((kind, stat.lastinfo));
                }
                // Zeroed so that the next occurrence is seen as new even
                // after MuJoCo's own reset re-counts it from zero.
                stat.number = 0;
            }
        }
        // MuJoCo prints each data warning too; those are already tallied.
        if let (false, Some((n, text))) = (any_data, printed) {
            self.printed.add(n as u64, 0, time);
            self.printed_text = text;
        }
        divergence.or(dropped)
    }

    pub(crate) fn describe(kind: WarningKind, info: i32) -> String {
        kind.describe(info)
    }

    pub(crate) fn list(&self) -> Vec<Warning> {
        let mut out: Vec<Warning> = DATA_KINDS
            .iter()
            .zip(&self.data)
            .filter(|(_, t)| t.count > 0)
            .map(|(&kind, t)| Warning {
                kind,
                count: t.count,
                last_info: t.last_info,
                first_time: t.first_time,
                last_time: t.last_time,
                text: kind.describe(t.last_info),
            })
            .collect();
        if self.printed.count > 0 {
            out.push(Warning {
                kind: WarningKind::Message,
                count: self.printed.count,
                last_info: 0,
                first_time: self.printed.first_time,
                last_time: self.printed.last_time,
                text: self.printed_text.clone(),
            });
        }
        out
    }

    pub(crate) fn clear(&mut self) {
        *self = WarningLog::default();
    }
}
