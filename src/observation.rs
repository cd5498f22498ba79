//! Observations declared by name and computed from a sim into one row of
//! numbers: what a learner sees after each policy step.
//!
//! robosuite builds its observations from `Observable`s (`robot0_joint_pos`,
//! `robot0_eef_pos`, ...) registered by each robot and task; here a list of
//! short strings says what goes in the row, in order, and one
//! [`ObservationSpec`] resolves them against a model once, so that filling
//! a row later looks nothing up and allocates nothing. The Python
//! `VectorEnv` and the dataset writer use this one definition.
//!
//! | term | values | from |
//! |---|---|---|
//! | `qpos`, `qvel` | `nq`, `nv` | `data.qpos`, `data.qvel` |
//! | `joint_pos:NAME` | the joint's `qpos` (7 free, 4 ball, 1 else) | `data.qpos` |
//! | `joint_vel:NAME` | the joint's `qvel` (6 free, 3 ball, 1 else) | `data.qvel` |
//! | `site_pos:NAME`, `body_pos:NAME` | 3 | `data.site_xpos`, `data.xpos` |
//! | `site_quat:NAME`, `body_quat:NAME` | 4, `w x y z`, `w ≥ 0` | `data.site_xmat`, `data.xquat` |
//! | `sensor:NAME` | the sensor's dimension | `data.sensordata` |
//! | `contact_force:BODY_A:BODY_B` | 1 | the normal forces of the contacts between the two bodies' geoms, summed |
//! | `ctrl` | `nu` | `data.ctrl` |
//!
//! Quaternions are MuJoCo's `w x y z` (robosuite's observations turn
//! theirs into `x y z w`). Poses, sensors and contacts are as MuJoCo last
//! computed them: after a policy step, at the start of its last substep,
//! as in robosuite's observations, which read the sim right after it steps.
//!
//! ```
//! use mjcontrol::observation::ObservationSpec;
//! use mjcontrol::MjSim;
//!
//! let mut sim = MjSim::from_xml_path(mjcontrol::asset("arm7.xml"))?;
//! sim.reset_to_keyframe("home")?;
//! sim.forward()?;
//! let spec = ObservationSpec::new(sim.model(), &["joint_pos:joint1", "qvel", "site_pos:flange"])?;
//! assert_eq!(spec.dim(), 1 + 7 + 3);
//! let mut row = vec![0.0; spec.dim()];
//! spec.fill(&sim, &mut row)?;
//! assert_eq!(row[0], sim.qpos()[0]);
//! assert_eq!(spec.names()[1], "qvel[0]");
//! # Ok::<(), mjcontrol::Error>(())
//! ```
#![forbid(unsafe_code)]

use std::ops::Range;

use nalgebra::UnitQuaternion;

use crate::error::{ElementKind, Error, Result};
use crate::sim::{MjModel, MjSim};

/// The kinds of term an observation spec can name, for messages.
pub const KINDS: &[&str] = &[
    "qpos",
    "qvel",
    "ctrl",
    "joint_pos:NAME",
    "joint_vel:NAME",
    "site_pos:NAME",
    "site_quat:NAME",
    "body_pos:NAME",
    "body_quat:NAME",
    "sensor:NAME",
    "contact_force:BODY_A:BODY_B",
];

/// One term of an [`ObservationSpec`]: the text that declared it and the
/// columns of the row it fills.
#[derive(Debug, Clone, PartialEq)]
pub struct Term {
    text: String,
    columns: Range<usize>,
    source: Source,
}

impl Term {
    /// The term as declared, e.g. `site_pos:gripper0_grip_site`.
    pub fn text(&self) -> &str {
        &self.text
    }

    /// Its columns of the observation row.
    pub fn columns(&self) -> Range<usize> {
        self.columns.clone()
    }
}

/// Where a term's values come from, resolved to addresses.
#[derive(Debug, Clone, PartialEq)]
enum Source {
    Qpos(Range<usize>),
    Qvel(Range<usize>),
    Ctrl,
    SitePos(usize),
    SiteQuat(usize),
    BodyPos(usize),
    BodyQuat(usize),
    Sensor(Range<usize>),
    ContactForce(usize, usize),
}

impl Source {
    fn width(&self, model: &MjModel) -> usize {
        match self {
            Source::Qpos(r) | Source::Qvel(r) | Source::Sensor(r) => r.len(),
            Source::Ctrl => model.nu(),
            Source::SitePos(_) | Source::BodyPos(_) => 3,
            Source::SiteQuat(_) | Source::BodyQuat(_) => 4,
            Source::ContactForce(..) => 1,
        }
    }
}

/// What goes in an observation row, resolved against one model: a list of
/// [terms](self) in order. robosuite: the environment's observables,
/// concatenated.
#[derive(Debug, Clone, PartialEq)]
pub struct ObservationSpec {
    terms: Vec<Term>,
    dim: usize,
    /// The id of the model it was resolved against, so that a spec is
    /// never filled from another model's sim.
    model_id: u64,
}

impl ObservationSpec {
    /// Resolves `terms` (see the [module docs](self) for the forms)
    /// against `model`.
    ///
    /// Errors: a term of no known form ([`Error::Config`], listing the
    /// forms), a name the model does not have ([`Error::NotFound`], listing
    /// the names it has), a term given twice.
    pub fn new<S: AsRef<str>>(model: &MjModel, terms: &[S]) -> Result<ObservationSpec> {
        let mut resolved = Vec::with_capacity(terms.len());
        let mut dim = 0;
        for text in terms {
            let text = text.as_ref();
            if resolved.iter().any(|t: &Term| t.text == text) {
                return Err(bad_term(text, "it is given twice".to_owned()));
            }
            let source = resolve(model, text)?;
            let width = source.width(model);
            resolved.push(Term {
                text: text.to_owned(),
                columns: dim..dim + width,
                source,
            });
            dim += width;
        }
        Ok(ObservationSpec {
            terms: resolved,
            dim,
            model_id: model.id(),
        })
    }

    /// The number of values in a row.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// The terms, in row order.
    pub fn terms(&self) -> &[Term] {
        &self.terms
    }

    /// A name per column: the term's text, with `[k]` for its k-th value
    /// when it has more than one (`site_pos:ee[2]`).
    pub fn names(&self) -> Vec<String> {
        let mut names = Vec::with_capacity(self.dim);
        for term in &self.terms {
            if term.columns.len() == 1 {
                names.push(term.text.clone());
            } else {
                names.extend((0..term.columns.len()).map(|k| format!("{}[{k}]", term.text)));
            }
        }
        names
    }

    /// Writes the observation of `sim` into `row` (`dim` values). Allocates
    /// nothing.
    ///
    /// Errors: `row` of another length ([`Error::WrongLength`]), a sim of
    /// another model ([`Error::ModelMismatch`]), a
    /// [poisoned](MjSim::poisoned) sim.
    pub fn fill(&self, sim: &MjSim, row: &mut [f64]) -> Result<()> {
        if row.len() != self.dim {
            return Err(Error::WrongLength {
                what: "the observation row".to_owned(),
                expected: self.dim,
                got: row.len(),
            });
        }
        sim.model().check_id(self.model_id)?;
        for term in &self.terms {
            let out = &mut row[term.columns.clone()];
            match &term.source {
                Source::Qpos(r) => out.copy_from_slice(&sim.qpos()[r.clone()]),
                Source::Qvel(r) => out.copy_from_slice(&sim.qvel()[r.clone()]),
                Source::Ctrl => out.copy_from_slice(sim.ctrl()),
                Source::Sensor(r) => out.copy_from_slice(&sim.sensordata()[r.clone()]),
                Source::SitePos(id) => out.copy_from_slice(sim.site_xpos(*id)?.coords.as_slice()),
                Source::BodyPos(id) => out.copy_from_slice(sim.body_xpos(*id)?.coords.as_slice()),
                Source::SiteQuat(id) => write_quat(
                    &UnitQuaternion::from_rotation_matrix(&sim.site_xmat(*id)?),
                    out,
                ),
                Source::BodyQuat(id) => write_quat(&sim.body_xquat(*id)?, out),
                Source::ContactForce(a, b) => out[0] = contact_normal_force(sim, *a, *b)?,
            }
        }
        Ok(())
    }
}

/// `w x y z` with `w ≥ 0` (`q` and `-q` are one rotation; the sign is fixed
/// so that a row does not flip between them).
fn write_quat(q: &UnitQuaternion<f64>, out: &mut [f64]) {
    let sign = if q.w < 0.0 { -1.0 } else { 1.0 };
    out.copy_from_slice(&[sign * q.w, sign * q.i, sign * q.j, sign * q.k]);
}

/// The normal forces of the contacts between a geom of body `a` and a geom
/// of body `b` (either order), summed.
fn contact_normal_force(sim: &MjSim, a: usize, b: usize) -> Result<f64> {
    let model = sim.model();
    let mut total = 0.0;
    for contact in sim.contacts()? {
        let (b1, b2) = (
            model.geom_body(contact.geom1())?,
            model.geom_body(contact.geom2())?,
        );
        if (b1, b2) == (a, b) || (b1, b2) == (b, a) {
            total += contact.force()[0];
        }
    }
    Ok(total)
}

fn bad_term(text: &str, reason: String) -> Error {
    Error::Config {
        field: format!("observation {text:?}"),
        reason,
    }
}

fn resolve(model: &MjModel, text: &str) -> Result<Source> {
    let (kind, rest) = text.split_once(':').unwrap_or((text, ""));
    let named = |what: &str| -> Result<&str> {
        if rest.is_empty() {
            Err(bad_term(
                text,
                format!("{kind} needs a {what} name: {kind}:NAME"),
            ))
        } else {
            Ok(rest)
        }
    };
    let whole = |source: Source| {
        if rest.is_empty() {
            Ok(source)
        } else {
            Err(bad_term(
                text,
                format!("{kind} takes no name; write {kind}"),
            ))
        }
    };
    match kind {
        "qpos" => whole(Source::Qpos(0..model.nq())),
        "qvel" => whole(Source::Qvel(0..model.nv())),
        "ctrl" => whole(Source::Ctrl),
        "joint_pos" | "joint_vel" => {
            let id = model.joint_id(named("joint")?)?;
            let ty = model.joint_type(id)?;
            Ok(if kind == "joint_pos" {
                let adr = model.joint_qpos_addr(id)?;
                Source::Qpos(adr..adr + ty.nq())
            } else {
                let adr = model.joint_dof_addr(id)?;
                Source::Qvel(adr..adr + ty.nv())
            })
        }
        "site_pos" => Ok(Source::SitePos(model.site_id(named("site")?)?)),
        "site_quat" => Ok(Source::SiteQuat(model.site_id(named("site")?)?)),
        "body_pos" => Ok(Source::BodyPos(model.body_id(named("body")?)?)),
        "body_quat" => Ok(Source::BodyQuat(model.body_id(named("body")?)?)),
        "sensor" => Ok(Source::Sensor(
            model.sensor_span(model.sensor_id(named("sensor")?)?)?,
        )),
        "contact_force" => {
            let Some((a, b)) = rest.split_once(':') else {
                return Err(bad_term(
                    text,
                    "contact_force needs two bodies: contact_force:BODY_A:BODY_B".to_owned(),
                ));
            };
            Ok(Source::ContactForce(
                model.id_of(ElementKind::Body, a)?,
                model.id_of(ElementKind::Body, b)?,
            ))
        }
        _ => Err(bad_term(
            text,
            format!("unknown kind {kind:?}; the forms are: {}", KINDS.join(", ")),
        )),
    }
}
