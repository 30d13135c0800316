//! The fault catalogue: named tooth states, each healthy or a set of damaged teeth (a damage
//! shape on a tooth of the pinion or the gear).
//!
//! The shipped catalogue is `faults.toml` inside this crate ([`EMBEDDED_FAULTS`],
//! [`FaultCatalogue::embedded`]); the repository's `configs/faults.toml` is a byte-identical
//! copy for users to read and edit (a test keeps the two equal). A user's catalogue is loaded
//! at run time with [`FaultCatalogue::from_path`] or [`FaultCatalogue::from_toml_str`]; new
//! states and shapes need no rebuild.
//!
//! # File format
//!
//! An array of `[[state]]` tables, in catalogue order:
//!
//! ```toml
//! [[state]]
//! name = "CT1"                 # unique, case-insensitive
//! member = "gear"              # "pinion" or "gear" (default "gear")
//! tooth = 0                    # tooth index on that wheel, or a list: tooth = [0, 17] (default 0)
//! description = "chipped tooth, smallest chip"   # optional
//! damage = { kind = "chip", width_fraction = 0.1, height_fraction = 0.15 }
//!
//! [[state]]
//! name = "two-teeth"
//! damage = { kind = "plane_chip", angle_deg = 30.0, depth_mm = 1.2 }   # on gear tooth 0
//! # further damaged teeth, each with its own wheel, tooth (or list) and shape:
//! damaged = [
//!   { member = "pinion", tooth = 5, damage = { kind = "spall", axial_centre_fraction = 0.5,
//!     height_centre_fraction = 0.6, axial_size_fraction = 0.2, height_size_fraction = 0.1 } },
//! ]
//! ```
//!
//! A state without `damage` and without `damaged` is healthy. `member`, `tooth` and `damage`
//! together name the first damaged teeth (the same shape on every tooth of the list); each
//! entry of `damaged` (`member` default "gear", `tooth` default 0, `damage` required) adds more.
//! A tooth may appear only once per state. The shapes (`kind`):
//!
//! | kind | keys | removed (z' from the end face at slice 0, x above the root circle) |
//! |---|---|---|
//! | `chip` | `width_fraction` w, `height_fraction` h, in (0, 1] | z' < wW and x > H − hH(1 − z'/(wW)) |
//! | `tip_loss` | `height_fraction` t in (0, 1] | x > H − tH |
//! | `breakage` | `chip_width_fraction`, `chip_height_fraction`, `tip_loss_fraction`, in (0, 1] | chip ∪ tip loss |
//! | `missing` | none | the whole tooth |
//! | `plane_chip` | `angle_deg` θ in [0, 90], `depth_mm` d > 0 | z' cos θ + (H − x) sin θ < d ([`PlaneChip`](crate::PlaneChip)) |
//! | `rectangle` | `axial_start_fraction` < `axial_end_fraction`, `height_start_fraction` < `height_end_fraction`, in [0, 1] | the box, start inclusive, end exclusive ([`Rectangle`](crate::Rectangle)) |
//! | `spall` | `axial_centre_fraction`, `height_centre_fraction` in [0, 1]; `axial_size_fraction`, `height_size_fraction` in (0, 1] | an elliptical contact patch ([`Spall`](crate::Spall)) |
//!
//! Unknown keys are errors. Every error names the file and the key; problems found after
//! parsing are all listed, each with its key (`state[i].damage.angle_deg`,
//! `state[i].damaged[j].tooth`, …), the state's name and its line.
//!
//! # Content hash
//!
//! [`FaultCatalogue::content_hash`] (and per state [`FaultState::content_hash`]) hash a
//! canonical text of the parsed values ([`FaultCatalogue::to_canonical_toml`]): comments,
//! layout, key order and number spelling (`0.10` vs `0.1`) do not count, every value does.
//! Put them into cache keys so that an edited catalogue never reuses stale results.

use std::fmt::Write as _;
use std::path::Path;

use serde::Deserialize;

use crate::damage::{DamageMask, DamageShape, ToothDamage};
use crate::error::{GeomError, Problem, Result};
use crate::pair::GearPair;
use crate::params::Member;
use crate::slices::ToothGrid;

/// The catalogue shipped with this crate (`faults.toml`, copied to `configs/faults.toml`).
pub const EMBEDDED_FAULTS: &str = include_str!("../faults.toml");

/// Origin named in errors and by [`FaultCatalogue::origin`] for the embedded catalogue.
pub const EMBEDDED_ORIGIN: &str = "faults.toml (embedded in gear-geom)";

fn d_member() -> Member {
    Member::Gear
}

/// A tooth index or a list of them (`tooth = 3` or `tooth = [3, 7]`).
#[derive(Debug, Clone, PartialEq, Eq)]
struct ToothSel(Vec<u32>);

impl Default for ToothSel {
    fn default() -> Self {
        Self(vec![0])
    }
}

impl<'de> Deserialize<'de> for ToothSel {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = ToothSel;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a tooth index (integer ≥ 0) or a list of tooth indices")
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> std::result::Result<ToothSel, E> {
                u32::try_from(v)
                    .map(|t| ToothSel(vec![t]))
                    .map_err(|_| E::custom(format!("tooth index must be in 0..2^32, got {v}")))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> std::result::Result<ToothSel, E> {
                u32::try_from(v)
                    .map(|t| ToothSel(vec![t]))
                    .map_err(|_| E::custom(format!("tooth index must be in 0..2^32, got {v}")))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> std::result::Result<ToothSel, A::Error> {
                let mut out = Vec::new();
                while let Some(t) = seq.next_element::<u32>()? {
                    out.push(t);
                }
                Ok(ToothSel(out))
            }
        }
        d.deserialize_any(V)
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct CatalogueFile {
    state: Vec<StateSpec>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct StateSpec {
    name: toml::Spanned<String>,
    #[serde(default = "d_member")]
    member: Member,
    #[serde(default)]
    tooth: Option<toml::Spanned<ToothSel>>,
    #[serde(default)]
    description: Option<String>,
    #[serde(default)]
    damage: Option<toml::Spanned<DamageShape>>,
    #[serde(default)]
    damaged: Option<toml::Spanned<Vec<toml::Spanned<DamagedSpec>>>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct DamagedSpec {
    #[serde(default = "d_member")]
    member: Member,
    #[serde(default)]
    tooth: ToothSel,
    damage: toml::Spanned<DamageShape>,
}

/// One damaged tooth of a state: `damage` on tooth `tooth` of `member`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DamagedTooth {
    /// The wheel carrying the tooth.
    pub member: Member,
    /// Index of the tooth on that wheel.
    pub tooth: u32,
    /// The damage shape.
    pub damage: DamageShape,
}

impl DamagedTooth {
    /// `damage` on tooth `tooth` of `member`.
    pub fn new(member: Member, tooth: u32, damage: DamageShape) -> Self {
        Self {
            member,
            tooth,
            damage,
        }
    }
    /// The mask of this tooth on `grid` (a grid of `member`'s tooth).
    pub fn mask(&self, grid: &ToothGrid) -> DamageMask {
        self.damage.mask(grid)
    }
}

/// One state of the catalogue: healthy, or damage on one or more teeth of either wheel.
///
/// `member`, `tooth` and [`damage`](Self::damage) describe the first damaged tooth (for a
/// healthy state: the file's `member` and `tooth`, unused); [`damaged_teeth`](Self::damaged_teeth)
/// lists them all, the first one first.
#[derive(Debug, Clone, PartialEq)]
pub struct FaultState {
    /// Name, e.g. `"healthy"`, `"CT1"`, `"BT6"`, `"MT"`.
    pub name: String,
    /// The wheel carrying the (first) damaged tooth.
    pub member: Member,
    /// Index of the (first) damaged tooth on that wheel.
    pub tooth: u32,
    /// Free-text description (may be empty).
    pub description: String,
    damage: Option<DamageShape>,
    /// The damaged teeth after the first.
    more: Vec<DamagedTooth>,
}

/// TOML basic string of `s` (quotes, backslashes and control characters escaped).
fn toml_string(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\t' => out.push_str("\\t"),
            '\r' => out.push_str("\\r"),
            c if c.is_control() => {
                let _ = write!(out, "\\u{:04X}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// The inline table of a shape: `{ kind = "chip", width_fraction = 0.1, … }` (numbers in
/// Rust's shortest round-trip form).
fn shape_toml(d: &DamageShape) -> String {
    let mut s = format!("{{ kind = {}", toml_string(d.kind()));
    for (k, v) in d.parameters() {
        let _ = write!(s, ", {k} = {v:?}");
    }
    s.push_str(" }");
    s
}

/// FNV-1a, 64 bit.
fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

impl FaultState {
    /// A state with `damage` (`None`: healthy) on tooth `tooth` of `member`.
    pub fn new(
        name: impl Into<String>,
        member: Member,
        tooth: u32,
        damage: Option<DamageShape>,
    ) -> Self {
        Self {
            name: name.into(),
            member,
            tooth,
            description: String::new(),
            damage,
            more: Vec::new(),
        }
    }
    /// A state damaging every tooth of `teeth` (healthy when empty). The teeth are not checked
    /// for duplicates here; [`FaultCatalogue::from_toml_str`] refuses them in a file.
    pub fn with_teeth(name: impl Into<String>, teeth: Vec<DamagedTooth>) -> Self {
        let mut it = teeth.into_iter();
        match it.next() {
            None => Self::new(name, Member::Gear, 0, None),
            Some(first) => Self {
                more: it.collect(),
                ..Self::new(name, first.member, first.tooth, Some(first.damage))
            },
        }
    }
    /// The state with its description set.
    pub fn with_description(mut self, description: impl Into<String>) -> Self {
        self.description = description.into();
        self
    }
    /// True for the state without damage.
    pub fn is_healthy(&self) -> bool {
        self.damage.is_none()
    }
    /// The damage shape of the first damaged tooth, `None` for healthy.
    pub fn damage(&self) -> Option<&DamageShape> {
        self.damage.as_ref()
    }
    /// Every damaged tooth, the first one (`member`, `tooth`, [`damage`](Self::damage)) first;
    /// empty for healthy.
    pub fn damaged_teeth(&self) -> Vec<DamagedTooth> {
        self.damage
            .iter()
            .map(|d| DamagedTooth::new(self.member, self.tooth, *d))
            .chain(self.more.iter().copied())
            .collect()
    }
    /// The mask of the first damaged tooth on `grid` (all present for healthy). For a state
    /// with several damaged teeth use [`damaged_teeth`](Self::damaged_teeth).
    pub fn mask(&self, grid: &ToothGrid) -> DamageMask {
        match &self.damage {
            Some(d) => d.mask(grid),
            None => DamageMask::intact(grid),
        }
    }
    /// The state as a canonical `[[state]]` table (re-readable by
    /// [`FaultCatalogue::from_toml_str`]); with `description` false the description is left
    /// out.
    fn canonical(&self, description: bool) -> String {
        let mut s = format!("[[state]]\nname = {}\n", toml_string(&self.name));
        let _ = writeln!(
            s,
            "member = {}\ntooth = {}",
            toml_string(self.member.as_str()),
            self.tooth
        );
        if description && !self.description.is_empty() {
            let _ = writeln!(s, "description = {}", toml_string(&self.description));
        }
        if let Some(d) = &self.damage {
            let _ = writeln!(s, "damage = {}", shape_toml(d));
        }
        if !self.more.is_empty() {
            s.push_str("damaged = [\n");
            for t in &self.more {
                let _ = writeln!(
                    s,
                    "  {{ member = {}, tooth = {}, damage = {} }},",
                    toml_string(t.member.as_str()),
                    t.tooth,
                    shape_toml(&t.damage)
                );
            }
            s.push_str("]\n");
        }
        s
    }
    /// The state as a canonical `[[state]]` table, description included.
    pub fn to_canonical_toml(&self) -> String {
        self.canonical(true)
    }
    /// FNV-1a 64 of the canonical text without the description: name, damaged teeth and their
    /// shapes, i.e. everything that changes a simulated record of this state.
    pub fn content_hash(&self) -> u64 {
        fnv1a(self.canonical(false).as_bytes())
    }
}

/// The fault catalogue: states in file order (healthy, CT1–CT4, BT1–BT6, MT for the shipped
/// one).
#[derive(Debug, Clone, PartialEq)]
pub struct FaultCatalogue {
    origin: String,
    states: Vec<FaultState>,
}

/// 1-based line of byte `offset` in `text`.
fn line_of(text: &str, offset: usize) -> usize {
    text.get(..offset)
        .map_or(0, |s| s.bytes().filter(|b| *b == b'\n').count())
        + 1
}

/// `state[k] "NAME"` of the `[[state]]` table holding byte `offset` of `text`, by a scan of the
/// lines (for parse errors, where no parsed value exists).
fn state_at(text: &str, offset: usize) -> Option<String> {
    let head = text.get(..offset)?;
    let k = head
        .lines()
        .filter(|l| l.trim_start().starts_with("[[state]]"))
        .count()
        .checked_sub(1)?;
    let start = head.rfind("[[state]]")?;
    let name = text.get(start..)?.lines().skip(1).find_map(|l| {
        if l.trim_start().starts_with("[[") {
            return Some(None);
        }
        let (key, value) = l.split_once('=')?;
        (key.trim() == "name").then(|| {
            let v = value.trim();
            v.strip_prefix('"')
                .and_then(|v| v.split('"').next())
                .map(str::to_string)
        })
    });
    Some(match name.flatten() {
        Some(n) => format!("state[{k}] {n:?}"),
        None => format!("state[{k}]"),
    })
}

impl FaultCatalogue {
    /// The catalogue shipped with gear-geom ([`EMBEDDED_FAULTS`]).
    pub fn embedded() -> Result<Self> {
        Self::from_toml_str(EMBEDDED_ORIGIN, EMBEDDED_FAULTS)
    }

    /// Reads the catalogue from `path` (the same as [`from_path`](Self::from_path)).
    pub fn load(path: &Path) -> Result<Self> {
        Self::from_path(path)
    }

    /// Reads the catalogue from the file `path`; errors name the file.
    pub fn from_path(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| GeomError::Io {
            path: path.display().to_string(),
            source,
        })?;
        Self::from_toml_str(&path.display().to_string(), &text)
    }

    /// Parses a catalogue from `text`; `origin` (a file name) is named in errors. A syntax or
    /// schema error gives [`GeomError::Parse`] (with the state, key, line and column when
    /// known); a parsed file with bad values gives [`GeomError::Catalogue`] listing every
    /// problem.
    pub fn from_toml_str(origin: &str, text: &str) -> Result<Self> {
        let file: CatalogueFile = toml::from_str(text).map_err(|e| {
            let at = e
                .span()
                .and_then(|s| state_at(text, s.start))
                .map(|s| format!("{s}: "))
                .unwrap_or_default();
            GeomError::Parse {
                origin: origin.to_string(),
                message: format!("{at}{}", e.to_string().trim_end()),
            }
        })?;
        let mut problems = Vec::new();
        let mut states = Vec::with_capacity(file.state.len());
        if file.state.is_empty() {
            problems.push(Problem::new("state", "the catalogue has no states"));
        }
        for (k, s) in file.state.into_iter().enumerate() {
            let line = line_of(text, s.name.span().start);
            let name = s.name.into_inner();
            let mut bad = |key: String, line: usize, what: String| {
                problems.push(Problem::new(
                    format!("state[{k}].{key}"),
                    format!("state {name:?}, line {line}: {what}"),
                ));
            };
            if name.trim().is_empty() {
                bad("name".into(), line, "must not be empty".into());
            } else if name.trim() != name {
                // "healthy " is not the healthy state, and names become file names
                bad(
                    "name".into(),
                    line,
                    format!("leading or trailing white space: write {:?}", name.trim()),
                );
            }
            if states
                .iter()
                .any(|o: &FaultState| o.name.trim().eq_ignore_ascii_case(name.trim()))
            {
                bad(
                    "name".into(),
                    line,
                    format!("duplicate state name {name:?}"),
                );
            }
            // (key prefix, member, teeth, teeth's line, shape, shape's line)
            let mut entries = Vec::new();
            let (top_teeth, top_line) = match &s.tooth {
                Some(t) => (t.get_ref().0.clone(), line_of(text, t.span().start)),
                None => (vec![0], line),
            };
            match s.damage {
                Some(d) => entries.push((
                    String::new(),
                    s.member,
                    top_teeth.clone(),
                    top_line,
                    line_of(text, d.span().start),
                    d.into_inner(),
                )),
                None if top_teeth.len() != 1 => bad(
                    "tooth".into(),
                    top_line,
                    "a list of teeth needs `damage` (a state without damage is healthy)".into(),
                ),
                None => {}
            }
            // `damaged = []` names a fault and damages nothing: the state would be healthy
            // under a fault's name (as `tooth = []`, refused below).
            let damaged = match s.damaged {
                Some(d) if d.get_ref().is_empty() => {
                    bad(
                        "damaged".into(),
                        line_of(text, d.span().start),
                        "the list of damaged teeth is empty (leave `damaged` out for a healthy \
                         state)"
                            .into(),
                    );
                    Vec::new()
                }
                Some(d) => d.into_inner(),
                None => Vec::new(),
            };
            for (i, e) in damaged.into_iter().enumerate() {
                let eline = line_of(text, e.span().start);
                let e = e.into_inner();
                let dline = line_of(text, e.damage.span().start);
                entries.push((
                    format!("damaged[{i}]."),
                    e.member,
                    e.tooth.0,
                    eline,
                    dline,
                    e.damage.into_inner(),
                ));
            }
            let mut teeth: Vec<DamagedTooth> = Vec::new();
            for (prefix, member, list, tline, dline, shape) in entries {
                for (key, what) in shape.check() {
                    bad(format!("{prefix}damage.{key}"), dline, what);
                }
                if list.is_empty() {
                    bad(
                        format!("{prefix}tooth"),
                        tline,
                        "the list of teeth is empty".into(),
                    );
                }
                for t in list {
                    if teeth.iter().any(|o| o.member == member && o.tooth == t) {
                        bad(
                            format!("{prefix}tooth"),
                            tline,
                            format!("tooth {t} of the {member} is damaged twice"),
                        );
                    } else {
                        teeth.push(DamagedTooth::new(member, t, shape));
                    }
                }
            }
            let mut st = if teeth.is_empty() {
                FaultState::new(
                    name,
                    s.member,
                    top_teeth.first().copied().unwrap_or(0),
                    None,
                )
            } else {
                FaultState::with_teeth(name, teeth)
            };
            st.description = s.description.unwrap_or_default();
            states.push(st);
        }
        if !problems.is_empty() {
            return Err(GeomError::Catalogue {
                origin: origin.to_string(),
                problems,
            });
        }
        Ok(Self {
            origin: origin.to_string(),
            states,
        })
    }

    /// A catalogue of `states` (checked like a file: at least one state, unique names, valid
    /// shapes, no tooth twice in a state), with `origin` named in errors.
    pub fn from_states(origin: &str, states: Vec<FaultState>) -> Result<Self> {
        let cat = Self {
            origin: origin.to_string(),
            states,
        };
        // The canonical text holds every value, so checking it is checking the states.
        Self::from_toml_str(origin, &cat.to_canonical_toml())?;
        Ok(cat)
    }

    /// Checks the catalogue against a gear pair: every damaged tooth index must exist on its
    /// wheel. Errors list every offending tooth (`state[i].tooth`).
    pub fn check_pair(&self, pair: &GearPair) -> Result<()> {
        let mut problems = Vec::new();
        for (k, s) in self.states.iter().enumerate() {
            // A healthy state's `member`/`tooth` are checked too: they came from the file.
            let named = s.is_healthy().then_some((s.member, s.tooth));
            let all = s.damaged_teeth().into_iter().map(|t| (t.member, t.tooth));
            for (member, tooth) in named.into_iter().chain(all) {
                let teeth = pair.wheel(member).teeth;
                if tooth >= teeth {
                    problems.push(Problem::new(
                        format!("state[{k}].tooth"),
                        format!(
                            "state {:?}: tooth {tooth} does not exist on the {member} ({teeth} teeth)",
                            s.name,
                        ),
                    ));
                }
            }
        }
        if problems.is_empty() {
            Ok(())
        } else {
            Err(GeomError::Catalogue {
                origin: self.origin.clone(),
                problems,
            })
        }
    }

    /// Where the catalogue came from.
    pub fn origin(&self) -> &str {
        &self.origin
    }
    /// The state named `name` (case-insensitive).
    pub fn get(&self, name: &str) -> Option<&FaultState> {
        self.states
            .iter()
            .find(|s| s.name.eq_ignore_ascii_case(name))
    }
    /// All states in catalogue order.
    pub fn states(&self) -> &[FaultState] {
        &self.states
    }
    /// Number of states.
    pub fn len(&self) -> usize {
        self.states.len()
    }
    /// True when there are no states (never, for a loaded catalogue).
    pub fn is_empty(&self) -> bool {
        self.states.is_empty()
    }
    /// The catalogue as canonical TOML: every state's [`FaultState::to_canonical_toml`] in
    /// order, separated by blank lines. Parsing it gives back an equal catalogue.
    pub fn to_canonical_toml(&self) -> String {
        self.states
            .iter()
            .map(FaultState::to_canonical_toml)
            .collect::<Vec<_>>()
            .join("\n")
    }
    /// FNV-1a 64 of [`to_canonical_toml`](Self::to_canonical_toml): the whole catalogue's
    /// content (states, their order and descriptions), independent of comments and layout.
    pub fn content_hash(&self) -> u64 {
        fnv1a(self.to_canonical_toml().as_bytes())
    }
}
