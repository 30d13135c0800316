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
//! ## Fault catalogues
//!
//! The shipped catalogue (`faults.toml` in this crate, [`EMBEDDED_FAULTS`]) is loaded with
//! [`FaultCatalogue::embedded`]; a user's file with [`FaultCatalogue::from_path`] or
//! [`FaultCatalogue::from_toml_str`], checked on load with every problem listed. A state damages
//! any teeth of the pinion and/or the gear ([`FaultState::damaged_teeth`]) with the shapes of
//! [`DamageShape`]: the paper's `chip`, `tip_loss`, `breakage` and `missing`, and `plane_chip`
//! ([`PlaneChip`]: a cut at a given angle to the end face and depth, with the depth for a given
//! removed volume from [`PlaneChip::for_volume_fraction`]), `rectangle` ([`Rectangle`]) and
//! `spall` ([`Spall`]: a contact patch). The TOML schema of every shape is in the
//! [`catalogue`] module docs (and the repository's `docs/faults.md`);
//! [`FaultCatalogue::content_hash`] and [`FaultState::content_hash`] identify a catalogue's
//! content for caches.
//!
//! ```
//! use gear_geom::{FaultCatalogue, GearPairParams, Member, ToothDamage};
//! let text = r#"
//! [[state]]
//! name = "CHIP30"
//! damage = { kind = "plane_chip", angle_deg = 30.0, depth_mm = 1.908471 }
//!
//! [[state]]
//! name = "two-teeth"
//! member = "pinion"
//! tooth = [0, 9]
//! damage = { kind = "spall", axial_centre_fraction = 0.5, height_centre_fraction = 0.6, axial_size_fraction = 0.2, height_size_fraction = 0.1 }
//! "#;
//! let cat = FaultCatalogue::from_toml_str("my-faults.toml", text).unwrap();
//! let pair = GearPairParams::paper_rig().check().unwrap();
//! cat.check_pair(&pair).unwrap();
//! assert_eq!(cat.get("two-teeth").unwrap().damaged_teeth().len(), 2);
//! let grid = pair.tooth_grid(Member::Gear, 60, 100).unwrap();
//! let chip = cat.get("CHIP30").unwrap().damage().unwrap();
//! let v = chip.mask(&grid).removed_fraction(&grid, pair.gear());
//! assert!((v - 0.0147).abs() < 0.0005); // CT2's volume, on this grid
//! ```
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
