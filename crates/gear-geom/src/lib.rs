//! # gear-geom
//!
//! Involute helical (and spur, β = 0) gear-pair geometry for gearlab.
//!
//! This crate owns: the gear-pair parameters (ISO 21771 normal-plane conventions) and their
//! checking, the derived geometry (radii, base helix angle, working centre distance, contact
//! ratios, involute and trochoid profiles, tooth thickness along the height), the multi-slice
//! discretisation of the face width, the tooth-height grid on which damage masks live, and the
//! tooth-damage shapes and fault catalogue (healthy, CT1–CT4, BT1–BT6, MT).
//!
//! Units: configs use the units in their key names (mm, degrees); everything in code is SI
//! (metres, radians).
//!
//! ```
//! use gear_geom::{FaultCatalogue, GearPairParams, Member};
//! let pair = GearPairParams::paper_rig().check().unwrap();
//! let eps = pair.contact_ratio();
//! assert!((eps.total - 2.63).abs() < 0.03);
//! let grid = pair.tooth_grid(Member::Gear, 50, 40).unwrap();
//! let cat = FaultCatalogue::embedded().unwrap();
//! let mt = cat.get("MT").unwrap().mask(&grid);
//! assert!(mt.is_all_removed());
//! ```

pub mod catalogue;
pub mod damage;
pub mod error;
pub mod pair;
pub mod params;
pub mod slices;
pub mod wheel;

pub use catalogue::{DamagedTooth, EMBEDDED_FAULTS, FaultCatalogue, FaultState};
pub use damage::{
    Breakage, Chip, DamageMask, DamageShape, Missing, PlaneChip, Rectangle, Spall, TipLoss,
    ToothDamage,
};
pub use error::{GeomError, Problem, Result};
pub use pair::{ContactRatio, GearPair, inverse_involute};
pub use params::{GearPairParams, Member};
pub use slices::{Slices, ToothGrid};
pub use wheel::{Wheel, involute};

/// Version of this crate (recorded in run logs and fitted models).
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
