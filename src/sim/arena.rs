//! The arena: how much room `mj_makeData` gives each sim for contacts,
//! constraint rows and scratch (`<size nconmax njmax nstack>`).
//!
//! MuJoCo 2.2 sizes these buffers once, from the model, when it makes the
//! data (3.x grows them on demand). robosuite's scenes ask for
//! `njmax = nconmax = 5000`, and the dense `njmax × njmax` constraint
//! arrays then make every sim of its PandaOmron Lift a 291 MB buffer (plus
//! a 960 MB stack, reserved but not touched) for a task that uses 13
//! contacts and 57 constraint rows. [`MjModel::set_arena`] sizes them
//! before any data is made: a size you give ([`ArenaSize`]), or fitted to
//! what a warm-up used ([`ArenaSize::fitted`], from
//! [`MjSim::arena_used`]). The physics is the same, bit for bit, as long
//! as nothing is dropped; an arena that turns out too small is an error
//! at the step that needed more (dropped contacts or constraints are
//! [`Error::DroppedPhysics`], a full stack an [`Error::Mujoco`]), never a
//! silent change.
//!
//! [`MjModel::set_arena`]: super::MjModel::set_arena
//! [`MjSim::arena_used`]: super::MjSim::arena_used
//! [`Error::DroppedPhysics`]: crate::Error::DroppedPhysics
//! [`Error::Mujoco`]: crate::Error::Mujoco

use crate::error::{Error, Result};

/// The three sizes of a sim's arena, as `<size>` names them: constraint
/// rows (`njmax`), contacts (`nconmax`) and the scratch stack in `mjtNum`s
/// (`nstack`). robosuite has no counterpart: mujoco 3.x, which robosuite
/// runs on, allocates them on demand.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ArenaSize {
    /// Constraint rows (`njmax`).
    pub njmax: usize,
    /// Contacts (`nconmax`).
    pub nconmax: usize,
    /// Scratch stack, in `mjtNum`s (`nstack`).
    pub nstack: usize,
}

/// The headroom of a fitted arena over what the warm-up used: this many
/// times the use ([`ArenaSize::fitted`]).
pub const FIT_FACTOR: usize = 4;

/// The least a fitted arena gives, whatever the warm-up used: 200
/// constraint rows, 50 contacts, 1 Mi `mjtNum`s (8 MB) of stack. Small
/// next to robosuite's 5000 (a 200-row arena's dense arrays take about
/// 1.3 MB), large enough that a warm-up that touched nothing (a robot in
/// free space) does not give an arena the first contact overflows. The
/// stack is reserved, not touched, beyond what a step uses, so its floor
/// costs address space, not memory.
pub const FIT_FLOOR: ArenaSize = ArenaSize {
    njmax: 200,
    nconmax: 50,
    nstack: 1 << 20,
};

impl ArenaSize {
    /// The arena fitted to a warm-up's `used` ([`MjSim::arena_used`]):
    /// each size [`FIT_FACTOR`] times its use, at least [`FIT_FLOOR`], and
    /// never more than the model's own `own` (a fitted arena only ever
    /// shrinks).
    ///
    /// [`MjSim::arena_used`]: super::MjSim::arena_used
    pub fn fitted(used: ArenaSize, own: ArenaSize) -> ArenaSize {
        let fit = |used: usize, floor: usize, own: usize| {
            used.saturating_mul(FIT_FACTOR).max(floor).min(own)
        };
        ArenaSize {
            njmax: fit(used.njmax, FIT_FLOOR.njmax, own.njmax),
            nconmax: fit(used.nconmax, FIT_FLOOR.nconmax, own.nconmax),
            nstack: fit(used.nstack, FIT_FLOOR.nstack, own.nstack),
        }
    }

    /// Fails unless every size is at least 1 and fits MuJoCo's `int`.
    pub(crate) fn check(&self) -> Result<()> {
        for (name, value) in self.fields() {
            if value == 0 || i32::try_from(value).is_err() {
                return Err(Error::Arena {
                    reason: format!(
                        "{name} = {value}: give a whole number from 1 to {}",
                        i32::MAX
                    ),
                });
            }
        }
        Ok(())
    }

    fn fields(&self) -> [(&'static str, usize); 3] {
        [
            ("njmax", self.njmax),
            ("nconmax", self.nconmax),
            ("nstack", self.nstack),
        ]
    }
}

impl std::fmt::Display for ArenaSize {
    /// `njmax=500,nconmax=200,nstack=200000`, the form [`FromStr`] reads.
    ///
    /// [`FromStr`]: std::str::FromStr
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "njmax={},nconmax={},nstack={}",
            self.njmax, self.nconmax, self.nstack
        )
    }
}

/// Where a sim's arena comes from: the model's own `<size>`, a size given,
/// or fitted to a warm-up. What `--arena` on the command line reads:
/// `model`, `fit`, or `njmax=N,nconmax=N,nstack=N` (any of the three; the
/// others stay the model's).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Arena {
    /// The model's own sizes, as its file says (the default: faithful to
    /// the file).
    #[default]
    Model,
    /// These sizes; `None` keeps the model's own.
    Size {
        /// Constraint rows, or the model's.
        njmax: Option<usize>,
        /// Contacts, or the model's.
        nconmax: Option<usize>,
        /// Stack `mjtNum`s, or the model's.
        nstack: Option<usize>,
    },
    /// Fitted ([`ArenaSize::fitted`]) to what a warm-up on the model's own
    /// arena used.
    Fit,
}

impl Arena {
    /// The sizes this gives a model whose own are `own` (`None` for
    /// [`Arena::Fit`], which needs a warm-up).
    pub fn size(&self, own: ArenaSize) -> Option<ArenaSize> {
        match *self {
            Arena::Model => Some(own),
            Arena::Size {
                njmax,
                nconmax,
                nstack,
            } => Some(ArenaSize {
                njmax: njmax.unwrap_or(own.njmax),
                nconmax: nconmax.unwrap_or(own.nconmax),
                nstack: nstack.unwrap_or(own.nstack),
            }),
            Arena::Fit => None,
        }
    }
}

impl std::str::FromStr for Arena {
    type Err = Error;
    /// `model`, `fit`, or `njmax=N,nconmax=N,nstack=N` (any of them, in
    /// any order).
    fn from_str(text: &str) -> Result<Arena> {
        let bad = |why: String| Error::Arena {
            reason: format!(
                "{text:?}: {why}; give model, fit, or sizes such as \
                 njmax=500,nconmax=200,nstack=1000000 (any of njmax, nconmax, nstack)"
            ),
        };
        match text.trim() {
            "model" => return Ok(Arena::Model),
            "fit" => return Ok(Arena::Fit),
            _ => {}
        }
        let (mut njmax, mut nconmax, mut nstack) = (None, None, None);
        for item in text.split(',') {
            let Some((key, value)) = item.split_once('=') else {
                return Err(bad(format!("{:?} is not NAME=NUMBER", item.trim())));
            };
            let value: usize = match value.trim().parse() {
                Ok(v) if v > 0 && i32::try_from(v).is_ok() => v,
                _ => {
                    return Err(bad(format!(
                        "{}: {:?} is not a whole number from 1 to {}",
                        key.trim(),
                        value.trim(),
                        i32::MAX
                    )))
                }
            };
            let slot = match key.trim() {
                "njmax" => &mut njmax,
                "nconmax" => &mut nconmax,
                "nstack" => &mut nstack,
                other => return Err(bad(format!("no size named {other:?}"))),
            };
            if slot.replace(value).is_some() {
                return Err(bad(format!("{} is given twice", key.trim())));
            }
        }
        Ok(Arena::Size {
            njmax,
            nconmax,
            nstack,
        })
    }
}

/// `xml` with a last `<size>` giving these sizes (`None`: not given),
/// before the `</mujoco>` that ends it: MuJoCo reads every `<size>`, a
/// later one's attribute overriding an earlier one's, so these win over
/// the text's own. `None` when the text has no `</mujoco>`.
pub(crate) fn with_last_size(
    xml: &str,
    njmax: Option<usize>,
    nconmax: Option<usize>,
    nstack: Option<usize>,
) -> Option<String> {
    let end = xml.rfind("</mujoco>")?;
    let mut size = String::from("<size");
    for (name, value) in [("njmax", njmax), ("nconmax", nconmax), ("nstack", nstack)] {
        if let Some(value) = value {
            size += &format!(" {name}=\"{value}\"");
        }
    }
    size += "/>\n";
    Some(format!("{}{size}{}", &xml[..end], &xml[end..]))
}

/// The arena sizes a model's `<size>` elements declare (every one read,
/// a later one's attribute overriding an earlier one's, as MuJoCo reads
/// them); `None` for one not given. `Err` for a value that is not a whole
/// number (MuJoCo's to refuse).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub(crate) struct DeclaredArena {
    pub njmax: Option<i64>,
    pub nconmax: Option<i64>,
    pub nstack: Option<i64>,
}

impl DeclaredArena {
    pub(crate) fn of(doc: &crate::mjcf::Doc) -> std::result::Result<DeclaredArena, ()> {
        let mut declared = DeclaredArena::default();
        for elem in doc.elems.iter().filter(|e| e.name == "size") {
            for (name, slot) in [
                ("njmax", &mut declared.njmax),
                ("nconmax", &mut declared.nconmax),
                ("nstack", &mut declared.nstack),
            ] {
                if let Some(value) = elem.attr(name) {
                    *slot = Some(value.trim().parse().map_err(|_| ())?);
                }
            }
        }
        Ok(declared)
    }

    /// The rows and contacts MuJoCo 2.2.2's compiler gives a model that
    /// declares these: `njmax` 500 and `nconmax` 100 when not given (or
    /// given as -1).
    pub(crate) fn rows_and_contacts(&self) -> (i64, i64) {
        let or = |v: Option<i64>, default| v.filter(|&v| v >= 0).unwrap_or(default);
        (or(self.njmax, 500), or(self.nconmax, 100))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arenas_parse_and_bad_ones_say_what_is_valid() {
        assert_eq!("model".parse::<Arena>().unwrap(), Arena::Model);
        assert_eq!("fit".parse::<Arena>().unwrap(), Arena::Fit);
        assert_eq!(
            "nconmax=200, njmax=500".parse::<Arena>().unwrap(),
            Arena::Size {
                njmax: Some(500),
                nconmax: Some(200),
                nstack: None
            }
        );
        for bad in [
            "",
            "big",
            "njmax=0",
            "njmax=-1",
            "njmax=5,njmax=6",
            "nefc=5",
        ] {
            let error = bad.parse::<Arena>().unwrap_err().to_string();
            assert!(error.contains("give model, fit, or sizes"), "{error}");
        }
    }

    #[test]
    fn a_fitted_arena_is_four_times_the_use_above_the_floor_below_the_model() {
        let own = ArenaSize {
            njmax: 5000,
            nconmax: 5000,
            nstack: 120_000_000,
        };
        let quiet = ArenaSize {
            njmax: 40,
            nconmax: 10,
            nstack: 1748,
        };
        assert_eq!(ArenaSize::fitted(quiet, own), FIT_FLOOR);
        let used = ArenaSize {
            njmax: 57,
            nconmax: 13,
            nstack: 1748,
        };
        let fitted = ArenaSize::fitted(used, own);
        assert_eq!((fitted.njmax, fitted.nconmax), (228, 52));
        assert_eq!(fitted.nstack, FIT_FLOOR.nstack);
        let busy = ArenaSize {
            njmax: 300,
            nconmax: 40,
            nstack: 1_000_000,
        };
        let fitted = ArenaSize::fitted(busy, own);
        assert_eq!((fitted.njmax, fitted.nconmax), (1200, 160));
        assert_eq!(fitted.nstack, 4_000_000);
        let small = ArenaSize {
            njmax: 100,
            nconmax: 20,
            nstack: 5000,
        };
        assert_eq!(ArenaSize::fitted(busy, small), small);
    }
}
